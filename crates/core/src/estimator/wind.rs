//! The wind the autopilot can estimate from its own sensors (issue 20),
//! never from the plant's truth.
//!
//! - **Wing-borne: the wind triangle.** With a valid pitot at or above
//!   `min_airspeed_m_s` and the air-relative synthetic α of
//!   `estimator::flow`, the air velocity in body axes is (u, 0, u tan α)
//!   (u the pitot's reading along X_B; sideslip taken as 0: the V-Skye has
//!   no fin and no side-force sensor — a finless aircraft crabs, so this
//!   reads about two thirds of a crosswind; the sideslip from the
//!   accelerometer's lateral drag, tried, read the crosswind within
//!   0.3 m/s but its noise, fed back through the pitot's validity, dove 6
//!   of 16 windy cycles), and the wind is the estimated
//!   (GNSS-aided) ground velocity less it, turned by the estimated
//!   attitude, low-passed (`triangle_tau_s`).
//! - **In hover: the aerodynamic force, inverted.** The accelerometer's
//!   mean specific force of the period times the mass, less the rotor
//!   force of the command sent (the airframe's k_T), is the air's force
//!   on the airframe (the AeroForceObserver of the wind laws, on the
//!   measurement instead of a differentiated velocity), low-passed
//!   (`force_tau_s`). The horizontal air velocity whose model force
//!   (`aerodynamics::AeroCoeffs`, the airframe model the autopilot
//!   carries) matches its horizontal part is found by damped Gauss-Newton
//!   steps, warm-started at the last estimate; the wind is the ground
//!   velocity less it, low-passed (`hover_tau_s`). Edge-on (span into the
//!   wind, where the side-in weathervane holds the aircraft) the force is
//!   the plate's 3 % drag only and a small yaw changes it forty-fold: the
//!   damping keeps the estimate where it was along directions the force
//!   cannot tell apart.
//! - Neither (on the ground, in the transition's pitch-over with the pitot
//!   not yet valid, the thrust axis more than `max_hover_tilt_deg` from
//!   vertical): the estimate is held. The vertical wind is taken as 0.

use crate::aerodynamics::AeroCoeffs;
use crate::params::Airframe;
use crate::problem::{Problems, Validate};
use crate::rotors::{Actuators, RotorLoads};
use nalgebra::{Matrix2, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// `[estimator.wind]`: the wind estimate (used when the wind laws are on).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindEstimateParams {
    /// Low-pass time constant of the wind triangle (s): 2, long against a
    /// turn's attitude errors, short against a 150 s leg.
    pub triangle_tau_s: f64,
    /// The triangle needs at least this pitot airspeed (m/s): 10, the
    /// wing-borne range of the synthetic α.
    pub min_airspeed_m_s: f64,
    /// Low-pass time constant of the measured aerodynamic force (s).
    pub force_tau_s: f64,
    /// Low-pass time constant of the hover wind velocity (s).
    pub hover_tau_s: f64,
    /// The hover inversion runs with the thrust axis within this of
    /// vertical (deg).
    pub max_hover_tilt_deg: f64,
    /// The hover inversion runs above this height (m): lower, the ground
    /// reaction and the rotors' wash off it are not in the model.
    pub min_hover_height_m: f64,
}

impl Default for WindEstimateParams {
    fn default() -> Self {
        Self {
            triangle_tau_s: 2.0,
            min_airspeed_m_s: 10.0,
            force_tau_s: 0.5,
            hover_tau_s: 2.0,
            max_hover_tilt_deg: 60.0,
            min_hover_height_m: 1.0,
        }
    }
}

impl Validate for WindEstimateParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[triangle_tau_s, force_tau_s, hover_tau_s, max_hover_tilt_deg],
            non_negative[min_airspeed_m_s, min_hover_height_m]);
    }
}

/// Where this step's wind estimate came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WindSource {
    /// Nothing yet (or only held since).
    None,
    /// The wind triangle (wing-borne).
    Triangle,
    /// The aerodynamic force inverted (hover).
    Force,
    /// Held from an earlier step.
    Held,
}

/// The wind estimator's state.
#[derive(Debug, Clone)]
pub struct WindEstimator {
    p: WindEstimateParams,
    af: Airframe,
    coeffs: AeroCoeffs,
    /// Low-passed aerodynamic force (N, NED), once primed.
    force_ned: Option<Vector3<f64>>,
    wind_ned: Option<Vector3<f64>>,
    /// What the last step used.
    pub source: WindSource,
}

/// What the wind estimator reads each control step (all estimated or
/// commanded, nothing true).
#[derive(Debug, Clone, Copy)]
pub struct WindInputs<'a> {
    /// The estimator's output of the step.
    pub est: &'a super::Estimate,
    /// The air-relative angle of attack (rad), when the flow filter has one.
    pub alpha_air_rad: Option<f64>,
    /// The contact switch.
    pub on_ground: bool,
    /// The actuator command flown over the period just ended.
    pub cmd: &'a Actuators,
}

impl WindEstimator {
    /// An estimator for airframe `af` (the autopilot's model of it).
    pub fn new(p: &WindEstimateParams, af: &Airframe) -> Self {
        Self {
            p: p.clone(),
            af: af.clone(),
            coeffs: AeroCoeffs::new(af),
            force_ned: None,
            wind_ned: None,
            source: WindSource::None,
        }
    }

    /// The estimate (m/s, NED, the air's velocity), once there is one.
    pub fn wind_ned(&self) -> Option<Vector3<f64>> {
        self.wind_ned
    }

    /// One control step of period `dt_s`.
    pub fn update(&mut self, dt_s: f64, i: &WindInputs) -> Option<Vector3<f64>> {
        let e = i.est;
        let lp = |tau: f64| dt_s / (tau + dt_s);
        let wing_borne = e.airspeed_valid && e.airspeed_m_s >= self.p.min_airspeed_m_s;
        // Hover is nose down (the thrust along −X_B points up).
        let nose_down = (e.q * Vector3::x()).z;
        let tilt_ok = nose_down >= self.p.max_hover_tilt_deg.to_radians().cos();
        let airborne = !i.on_ground && -e.p_ned.z >= self.p.min_hover_height_m;
        self.source = match (wing_borne, i.alpha_air_rad) {
            (true, Some(alpha)) => {
                let u = e.airspeed_m_s;
                let v_air = e.q * Vector3::new(u, 0.0, u * alpha.tan());
                let raw = horizontal(&(e.v_ned - v_air));
                self.blend(raw, lp(self.p.triangle_tau_s));
                self.force_ned = None;
                WindSource::Triangle
            }
            _ if airborne && tilt_ok => {
                let m = self.af.mass_kg;
                let thrust = RotorLoads::new(&self.af, i.cmd).force_body;
                let raw = e.q * (m * e.f_body - thrust);
                let f = match self.force_ned {
                    Some(f) => f + lp(self.p.force_tau_s) * (raw - f),
                    None => raw,
                };
                self.force_ned = Some(f);
                let guess = e.v_ned.xy() - self.wind_ned.unwrap_or_else(Vector3::zeros).xy();
                let air = self.air_velocity_for(&f, e, guess);
                let raw = Vector3::new(e.v_ned.x - air.x, e.v_ned.y - air.y, 0.0);
                self.blend(raw, lp(self.p.hover_tau_s));
                WindSource::Force
            }
            _ => {
                self.force_ned = None;
                if self.wind_ned.is_some() {
                    WindSource::Held
                } else {
                    WindSource::None
                }
            }
        };
        self.wind_ned
    }

    fn blend(&mut self, raw: Vector3<f64>, k: f64) {
        self.wind_ned = Some(match self.wind_ned {
            Some(w) => w + k * (raw - w),
            None => raw,
        });
    }

    /// The model's horizontal aerodynamic force (N, NED) at horizontal air
    /// velocity `a` (m/s, NED) and the estimate's vertical speed.
    fn model_force(&self, a: &Vector2<f64>, e: &super::Estimate) -> Vector2<f64> {
        let v_air_body =
            e.q.inverse_transform_vector(&Vector3::new(a.x, a.y, e.v_ned.z));
        let f_body: Vector3<f64> = self
            .coeffs
            .loads([v_air_body.x, v_air_body.y, v_air_body.z])
            .force_body
            .into();
        (e.q * f_body).xy()
    }

    /// The horizontal air velocity (m/s, NED) whose model force is the
    /// horizontal part of `f_ned`: damped Gauss-Newton from `guess` and
    /// from the two drag-only readings of the force (broadside, C_D 1.23,
    /// and edge-on, C_D 0.03, along the force: the air moves over the
    /// airframe along −a), the one whose force fits best. Edge-on the
    /// force is flat in the speed, so a start from the broadside reading
    /// alone stalled at 1.2 m/s of an 8 m/s wind.
    fn air_velocity_for(
        &self,
        f_ned: &Vector3<f64>,
        e: &super::Estimate,
        guess: Vector2<f64>,
    ) -> Vector2<f64> {
        let target = f_ned.xy();
        let half_rho_s = 0.5 * self.af.air_density * self.af.wing_area_m2;
        let along = |cd: f64| -target.normalize() * (target.norm() / (half_rho_s * cd)).sqrt();
        let fit = |a: &Vector2<f64>| (self.model_force(a, e) - target).norm();
        let mut best = self.refine(&target, e, guess);
        let mut best_fit = fit(&best);
        for start in [along(1.23), along(self.af.cd0)] {
            if !start.iter().all(|x| x.is_finite()) {
                continue;
            }
            let a = self.refine(&target, e, start);
            let f = fit(&a);
            // A clearly better fit only: where both fit, stay near the last.
            if f < 0.5 * best_fit {
                best = a;
                best_fit = f;
            }
        }
        best
    }

    /// Five damped Gauss-Newton steps from `a` toward the model force
    /// `target` (N, horizontal NED), each bounded to 2 m/s.
    fn refine(
        &self,
        target: &Vector2<f64>,
        e: &super::Estimate,
        mut a: Vector2<f64>,
    ) -> Vector2<f64> {
        const H: f64 = 0.05;
        // Damping (N²/(m/s)²): 5 % of the Jacobian's square broadside at
        // 2 m/s, so steps along directions the force hardly sees stay short.
        let lambda = {
            let j = 2.0 * (0.5 * self.af.air_density * self.af.wing_area_m2 * 1.23) * 2.0;
            0.05 * j * j
        };
        for _ in 0..5 {
            let r = self.model_force(&a, e) - target;
            let dx = Vector2::new(H, 0.0);
            let dy = Vector2::new(0.0, H);
            let jx = (self.model_force(&(a + dx), e) - self.model_force(&(a - dx), e)) / (2.0 * H);
            let jy = (self.model_force(&(a + dy), e) - self.model_force(&(a - dy), e)) / (2.0 * H);
            let j = Matrix2::from_columns(&[jx, jy]);
            let n = j.transpose() * j + Matrix2::identity() * lambda;
            let Some(inv) = n.try_inverse() else { break };
            let mut step = -(inv * (j.transpose() * r));
            let len = step.norm();
            if len > 2.0 {
                step *= 2.0 / len;
            }
            a += step;
        }
        a
    }
}

/// `v` with its vertical part dropped.
fn horizontal(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, v.y, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aerodynamics::aero_from_air_velocity;
    use crate::estimator::Estimate;
    use crate::frames::{quat_from_vertical, VerticalEuler};
    use nalgebra::UnitQuaternion;

    fn estimate(q: UnitQuaternion<f64>, v_ned: Vector3<f64>, f_body: Vector3<f64>) -> Estimate {
        Estimate {
            t_s: 0.0,
            valid: true,
            q,
            w_body: Vector3::zeros(),
            p_ned: Vector3::new(0.0, 0.0, -30.0),
            v_ned,
            airspeed_m_s: 0.0,
            airspeed_valid: false,
            f_body,
            gyro_bias_body: Vector3::zeros(),
            accel_bias_ned: Vector3::zeros(),
            gnss_aided: true,
            height_agl_m: None,
        }
    }

    #[test]
    fn the_triangle_recovers_a_crosswind() {
        // Flying east at 15 m/s air-relative, α 3°, in 8 m/s from the
        // north (air moving south): ground velocity = air + wind.
        let af = Airframe::default();
        let alpha = 3f64.to_radians();
        let q = UnitQuaternion::from_euler_angles(0.0, alpha, std::f64::consts::FRAC_PI_2);
        let wind = Vector3::new(-8.0, 0.0, 0.0);
        let u = 15.0 * alpha.cos();
        let v_air = q * Vector3::new(u, 0.0, u * alpha.tan());
        let mut e = estimate(q, v_air + wind, Vector3::zeros());
        e.airspeed_m_s = u;
        e.airspeed_valid = true;
        let mut w = WindEstimator::new(&WindEstimateParams::default(), &af);
        let cmd = Actuators::default();
        let i = WindInputs {
            est: &e,
            alpha_air_rad: Some(alpha),
            on_ground: false,
            cmd: &cmd,
        };
        let got = w.update(0.02, &i).unwrap();
        assert!((got - wind).norm() < 1e-9, "{got}");
        assert_eq!(w.source, WindSource::Triangle);
        // Without α (not wing-borne) and on the ground: held.
        let held = WindInputs {
            alpha_air_rad: None,
            on_ground: true,
            ..i
        };
        assert_eq!(w.update(0.02, &held), Some(got));
        assert_eq!(w.source, WindSource::Held);
    }

    #[test]
    fn the_hover_force_inverts_to_the_wind_from_every_side() {
        // A hovering aircraft at rest, leaned a little, in a horizontal
        // wind; the accelerometer reads (aero + thrust) / m exactly.
        let af = Airframe::default();
        let cmd = Actuators::default();
        let thrust = RotorLoads::new(&af, &cmd).force_body;
        // (from, speed, tolerance as a share of the speed): broadside and
        // quartering 5 %; near edge-on (90°, 275°: the span in the wind) the
        // force is flat in the speed and 15 % is what the inversion gives.
        for (from_deg, speed, tol) in [
            (0.0f64, 6.0, 0.05),
            (30.0, 8.0, 0.05),
            (200.0, 4.0, 0.05),
            (90.0, 8.0, 0.15),
            (275.0, 8.0, 0.15),
        ] {
            let q = quat_from_vertical(VerticalEuler {
                phi_v: 0.0,
                theta_v: 0.1,
                psi_v: -0.05,
            });
            let (s, c) = from_deg.to_radians().sin_cos();
            let wind = Vector3::new(-speed * c, -speed * s, 0.0);
            let aero = aero_from_air_velocity(&af, &q.inverse_transform_vector(&-wind));
            let f_body = (aero.force_body + thrust) / af.mass_kg;
            let e = estimate(q, Vector3::zeros(), f_body);
            let mut w = WindEstimator::new(&WindEstimateParams::default(), &af);
            let i = WindInputs {
                est: &e,
                alpha_air_rad: None,
                on_ground: false,
                cmd: &cmd,
            };
            let mut got = Vector3::zeros();
            for _ in 0..1000 {
                got = w.update(0.02, &i).unwrap();
            }
            assert_eq!(w.source, WindSource::Force);
            assert!(
                (got - wind).norm() < tol * speed,
                "from {from_deg}°: {got} against {wind}"
            );
        }
    }

    #[test]
    fn bad_values_are_located() {
        crate::sensors::test_support::assert_problems_located(
            |p: &WindEstimateParams| p.problems("estimator.wind"),
            |p| {
                p.triangle_tau_s = 0.0;
                p.min_airspeed_m_s = -1.0;
            },
            &[
                "estimator.wind.triangle_tau_s",
                "estimator.wind.min_airspeed_m_s",
            ],
        );
    }
}
