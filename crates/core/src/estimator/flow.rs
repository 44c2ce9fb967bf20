//! The air-relative angle of attack on sensors: a synthetic α from the
//! measured normal specific force and the pitot airspeed.
//!
//! The autopilot knows its airframe model: mass, the lift and drag curves
//! (`aerodynamics::AeroCoeffs`, the plant's own) and the rotor forces at
//! the actuator command it sent (`rotors::RotorLoads`). In flight the
//! accelerometer's body-z reading is f_z = (Z_aero(α, V) + Z_rotor) / m
//! (no gravity: it is a specific force), and the nose pitot reads the
//! air-velocity component along X_B, u = V cos α (sideslip neglected). So
//! Z_aero = m f_z − Z_rotor(command) is known, and the α at which the
//! model's Z force at airspeed u / cos α equals it is the angle of attack
//! of the air the aircraft is in — wind, gusts and downdrafts included,
//! which the ground velocity cannot show. Below the stall |Z_aero| grows
//! monotonically with |α| at fixed u, so the root is unique and found by
//! bisection on [−α_s, α_s].
//!
//! Assumptions: the model is the aircraft (mass, wing area, lift slope,
//! stall angle, thrust constant: an error in the lift slope scales α, a
//! mass error offsets it by ≈ Δm·f_z / (q̄ S C_Lα)); the actuators do what
//! was commanded (ideal actuators, the default airframe; a lag makes the
//! rotor term the command's, not the actual one); the flow is attached
//! and quasi-steady; sideslip small (it enters only through the drag
//! term). Sensitivity at cruise (15 m/s): one degree of α is ≈ 3.9 m/s² of
//! f_z, so accelerometer noise and bias (70 µg/√Hz, 5 mg) are hundredths
//! of a degree and a 1 Pa pitot error a few hundredths.
//!
//! Where it fails, and falls back to the flow angles of the ground
//! velocity (no wind: today's behaviour): pitot not valid or below
//! `min_airspeed_m_s` (hover, the transition's start, slow flight — the
//! lift is then too small to invert), and past the stall, where the lift
//! falls again and the same force has two angles: a force beyond the
//! model's pre-stall range reads "at or past the stall", and the estimate
//! is then the larger of α_s and the ground velocity's α (the high-α
//! pitch-over of the transition and back-transition, where that is right
//! in still air; in a gust it is not). A post-stall α whose force is
//! within the pre-stall range is read as the pre-stall root: wrong. The sideslip stays the ground-velocity one
//! (the side force, drag only, is too weak to invert).

use crate::aerodynamics::AeroCoeffs;
use crate::params::Airframe;
use crate::problem::{Problems, Validate};
use crate::rotors::{Actuators, RotorLoads};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// `[estimator.flow]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlowParams {
    /// Use the synthetic angle of attack (default true; false: flow angles
    /// from the ground velocity, as before it existed).
    pub synthetic_alpha: bool,
    /// Below this pitot airspeed (m/s) the synthetic α is not used: 8,
    /// about 0.85 of the default airframe's 9.5 m/s stall speed in level
    /// flight (below it the wing cannot carry the weight and the rotors
    /// carry the aircraft).
    pub min_airspeed_m_s: f64,
    /// Time constant of the first-order smoothing of the synthetic α (s):
    /// 0.04, two control periods (0: none).
    pub tau_s: f64,
}

impl Default for FlowParams {
    fn default() -> Self {
        Self {
            synthetic_alpha: true,
            min_airspeed_m_s: 8.0,
            tau_s: 0.04,
        }
    }
}

impl Validate for FlowParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; non_negative[min_airspeed_m_s, tau_s]);
    }
}

/// The flow angles the controllers fly on (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flow {
    /// Angle of attack (rad).
    pub alpha_rad: f64,
    /// Sideslip (rad), from the ground velocity (no wind estimate).
    pub sideslip_rad: f64,
    /// α is the synthetic, air-relative one (false: from the ground
    /// velocity).
    pub air_relative: bool,
}

/// Angle of attack and sideslip of a velocity in body axes (the ground
/// velocity's, when there is no air data): zero below 0.1 m/s.
pub fn ground_flow_angles(v_body: &Vector3<f64>) -> (f64, f64) {
    let speed = v_body.norm();
    if speed > 0.1 {
        (
            v_body.z.atan2(v_body.x),
            (v_body.y / speed).clamp(-1.0, 1.0).asin(),
        )
    } else {
        (0.0, 0.0)
    }
}

/// Iterations of the inversion at most (it converges in ~6-10).
const MAX_ITERATIONS: usize = 60;
/// The inversion stops when an iteration moves α by less than this (rad).
const ALPHA_TOL_RAD: f64 = 1e-13;

/// The synthetic-α estimator (see the module documentation).
#[derive(Debug, Clone)]
pub struct FlowFilter {
    p: FlowParams,
    af: Airframe,
    aero: AeroCoeffs,
    alpha_stall_rad: f64,
    /// The smoothed synthetic α while valid.
    alpha: Option<f64>,
}

impl FlowFilter {
    /// `p` must validate; `af` is the autopilot's airframe model.
    pub fn new(p: &FlowParams, af: &Airframe) -> Self {
        Self {
            p: p.clone(),
            af: af.clone(),
            aero: AeroCoeffs::new(af),
            alpha_stall_rad: af.alpha_stall_deg.to_radians(),
            alpha: None,
        }
    }

    /// The α (rad) at which the model's aerodynamic body-z force at pitot
    /// airspeed `u_m_s` (air velocity along X_B) is `z_aero_n` (N), clamped
    /// to the pre-stall range ±α_s.
    pub fn alpha_from_force(&self, z_aero_n: f64, u_m_s: f64) -> f64 {
        let z = |a: f64| self.aero.loads([u_m_s, 0.0, u_m_s * a.tan()]).force_body[2];
        // Z decreases with α (lift up, −Z_B, grows) below the stall.
        let (mut lo, mut hi) = (-self.alpha_stall_rad, self.alpha_stall_rad);
        let (mut f_lo, mut f_hi) = (z(lo) - z_aero_n, z(hi) - z_aero_n);
        if f_lo <= 0.0 {
            return lo;
        }
        if f_hi >= 0.0 {
            return hi;
        }
        // Regula falsi with the Illinois rule: the force is smooth and
        // monotone over the bracket, so it converges in a handful of model
        // evaluations where bisection to the same precision needs 40.
        let mut kept = 0i8;
        let mut prev = f64::NAN;
        for _ in 0..MAX_ITERATIONS {
            let a = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            let f = z(a) - z_aero_n;
            if f == 0.0 || (a - prev).abs() < ALPHA_TOL_RAD {
                return a;
            }
            prev = a;
            if f > 0.0 {
                (lo, f_lo) = (a, f);
                if kept == 1 {
                    f_hi *= 0.5;
                }
                kept = 1;
            } else {
                (hi, f_hi) = (a, f);
                if kept == -1 {
                    f_lo *= 0.5;
                }
                kept = -1;
            }
        }
        prev
    }

    /// The synthetic α (rad) from the mean measured specific force
    /// `f_body` (m/s²), the pitot airspeed and the actuator command flown
    /// over the period.
    pub fn synthetic_alpha(&self, f_body: &Vector3<f64>, u_m_s: f64, cmd: &Actuators) -> f64 {
        let z_rotor = RotorLoads::new(&self.af, cmd).force_body.z;
        self.alpha_from_force(self.af.mass_kg * f_body.z - z_rotor, u_m_s)
    }

    /// The flow angles for a control step of `dt_s`: the synthetic α where
    /// it is meaningful (pitot valid and ≥ `min_airspeed_m_s`), else the
    /// ground velocity's; the sideslip is always the ground velocity's.
    ///
    /// `wind_ned`: the autopilot's wind estimate (m/s, NED), if it has one;
    /// the fallback flow angles are then those of the ground velocity less
    /// it (in a crosswind the ground velocity's α read 20° on a wing at 1°,
    /// and the stall guard dived).
    pub fn update(
        &mut self,
        dt_s: f64,
        e: &super::Estimate,
        on_ground: bool,
        cmd: &Actuators,
        wind_ned: Option<&Vector3<f64>>,
    ) -> Flow {
        let v_body = match wind_ned {
            Some(w) => e.q.inverse_transform_vector(&(e.v_ned - w)),
            None => e.v_body(),
        };
        let (alpha_ground, sideslip_rad) = ground_flow_angles(&v_body);
        let usable = self.p.synthetic_alpha
            && !on_ground
            && e.airspeed_valid
            && e.airspeed_m_s >= self.p.min_airspeed_m_s;
        if !usable {
            self.alpha = None;
            return Flow {
                alpha_rad: alpha_ground,
                sideslip_rad,
                air_relative: false,
            };
        }
        let mut a = self.synthetic_alpha(&e.f_body, e.airspeed_m_s, cmd);
        // Saturated: at or past the stall, where the force cannot say how
        // far. The ground velocity's α if it is further (the transition's
        // and back-transition's high-α flight), else the stall angle.
        let s = self.alpha_stall_rad;
        let beyond = alpha_ground.clamp(-FRAC_PI_2, FRAC_PI_2);
        if a >= s {
            a = a.max(beyond);
        } else if a <= -s {
            a = a.min(beyond);
        }
        let alpha = match self.alpha {
            Some(prev) if self.p.tau_s > 0.0 => prev + (a - prev) * (dt_s / (self.p.tau_s + dt_s)),
            _ => a,
        };
        self.alpha = Some(alpha);
        Flow {
            alpha_rad: alpha,
            sideslip_rad,
            air_relative: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aerodynamics::aero_from_air_velocity;

    #[test]
    fn the_force_is_inverted_over_the_pre_stall_range_and_clamped_beyond() {
        let af = Airframe::default();
        let f = FlowFilter::new(&FlowParams::default(), &af);
        for u in [8.0, 12.0, 16.0, 25.0] {
            for deg in [-9.5, -4.0, -0.5, 0.0, 1.0, 2.67, 6.0, 9.9] {
                let a: f64 = f64::to_radians(deg);
                let v = Vector3::new(u, 0.0, u * a.tan());
                let z = aero_from_air_velocity(&af, &v).force_body.z;
                let got = f.alpha_from_force(z, u);
                assert!(
                    (got - a).abs() < 1e-9,
                    "u {u} α {deg}°: {}",
                    got.to_degrees()
                );
            }
        }
        let s = af.alpha_stall_deg.to_radians();
        assert_eq!(f.alpha_from_force(-100.0, 15.0), s);
        assert_eq!(f.alpha_from_force(100.0, 15.0), -s);
    }

    #[test]
    fn the_rotor_force_of_the_command_is_taken_out() {
        // Tilted rotors add a body-z force the accelerometer reads too.
        let af = Airframe::default();
        let f = FlowFilter::new(&FlowParams::default(), &af);
        let cmd = Actuators {
            delta_r: 0.3,
            delta_l: 0.25,
            lambda_r: 0.2,
            lambda_l: -0.1,
        };
        let (u, a) = (14.0, 3.0_f64.to_radians());
        let v = Vector3::new(u, 0.0, u * a.tan());
        let force =
            aero_from_air_velocity(&af, &v).force_body + RotorLoads::new(&af, &cmd).force_body;
        let got = f.synthetic_alpha(&(force / af.mass_kg), u, &cmd);
        assert!((got - a).abs() < 1e-9, "{}", got.to_degrees());
    }

    #[test]
    fn it_falls_back_to_the_ground_velocity_where_not_meaningful() {
        let af = Airframe::default();
        let q = crate::frames::q_nose_down();
        let mut e = super::super::Estimate {
            t_s: 0.0,
            valid: true,
            q,
            w_body: Vector3::zeros(),
            p_ned: Vector3::zeros(),
            v_ned: Vector3::new(3.0, 0.0, 1.0),
            airspeed_m_s: 6.0,
            airspeed_valid: true,
            f_body: Vector3::new(0.0, 0.0, -9.81),
            gyro_bias_body: Vector3::zeros(),
            accel_bias_ned: Vector3::zeros(),
            gnss_aided: false,
            height_agl_m: None,
        };
        let ground = ground_flow_angles(&e.v_body());
        let cmd = Actuators::default();
        let mut f = FlowFilter::new(&FlowParams::default(), &af);
        // Too slow for the wing, then the pitot not valid, then disabled.
        let slow = f.update(0.02, &e, false, &cmd, None);
        assert!(!slow.air_relative);
        assert_eq!((slow.alpha_rad, slow.sideslip_rad), ground);
        e.airspeed_m_s = 15.0;
        assert!(f.update(0.02, &e, false, &cmd, None).air_relative);
        assert!(
            !f.update(0.02, &e, true, &cmd, None).air_relative,
            "on the ground"
        );
        e.airspeed_valid = false;
        assert!(!f.update(0.02, &e, false, &cmd, None).air_relative);
        e.airspeed_valid = true;
        let off = FlowParams {
            synthetic_alpha: false,
            ..FlowParams::default()
        };
        let mut f = FlowFilter::new(&off, &af);
        assert!(!f.update(0.02, &e, false, &cmd, None).air_relative);
    }

    #[test]
    fn past_the_stall_it_reads_at_least_the_stall_angle() {
        // A normal force the wing cannot give pre-stall at this airspeed:
        // the larger of α_s and the ground velocity's α, with no smoothing.
        let af = Airframe::default();
        let p = FlowParams {
            tau_s: 0.0,
            ..FlowParams::default()
        };
        let s = af.alpha_stall_deg.to_radians();
        let e_at = |alpha_ground_deg: f64| {
            let a = f64::to_radians(alpha_ground_deg);
            super::super::Estimate {
                t_s: 0.0,
                valid: true,
                q: nalgebra::UnitQuaternion::identity(),
                w_body: Vector3::zeros(),
                p_ned: Vector3::zeros(),
                v_ned: 12.0 * Vector3::new(a.cos(), 0.0, a.sin()),
                airspeed_m_s: 12.0,
                airspeed_valid: true,
                f_body: Vector3::new(0.0, 0.0, -60.0),
                gyro_bias_body: Vector3::zeros(),
                accel_bias_ned: Vector3::zeros(),
                gnss_aided: false,
                height_agl_m: None,
            }
        };
        let cmd = Actuators::default();
        let mut f = FlowFilter::new(&p, &af);
        let low = f.update(0.02, &e_at(2.0), false, &cmd, None);
        assert!(low.air_relative && (low.alpha_rad - s).abs() < 1e-12);
        let high = f.update(0.02, &e_at(25.0), false, &cmd, None);
        assert!((high.alpha_rad - 25f64.to_radians()).abs() < 1e-9);
    }
}
