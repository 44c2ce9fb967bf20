//! Wind-aware hover: what the controller can know about the wind, and the
//! laws that follow from it (`[controller.wind]`, off by default so the
//! calm-air missions fly bit for bit as before).
//!
//! - **Aero-force observer.** The controller knows the thrust it commands
//!   (the airframe's k_T and the mixer) and measures the attitude and the
//!   velocity; what is left of `m·dv/dt − m·g − R·T` is the aerodynamic
//!   force, i.e. the wind acting on the airframe. Low-passed (τ), it is
//!   the wind's push without reading the mission's wind.
//! - **Lean that follows the wind.** The hover lean is the estimated push
//!   cancelled (tan ε = F_h / (m g − F_up), per heading-frame axis) plus
//!   the position loops' own ±10° around it, bounded by what the rotors can
//!   hold ([`WindParams::max_lean_deg`], checked against the thrust left for
//!   the weight).
//! - **Side-in weathervane** (ArduPilot `Q_WVANE_ENABLE = 3`, mirrored for
//!   the V-Skye, `tailsitter-wind-notes.md` §4c): the heading turns so the
//!   wind meets the wing edge-on, by nulling the belly-direction lean θ_v
//!   the wind asks for: heading rate = −K·θ_v,wind·sign(ψ_v,wind), which
//!   turns the shorter way to whichever wing tip is nearer the wind. Wind
//!   along the heading is the unstable point of this law (the belly or the
//!   back in the wind), edge-on the stable one: a yaw off edge-on puts α on
//!   the belly side and the side force leans the aircraft back toward it.

use crate::control::{mix, Virtual};
use crate::params::Airframe;
use crate::problem::{Problems, Validate};
use crate::rotors::RotorLoads;
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Wind-aware control parameters (`[controller.wind]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindParams {
    /// Master switch of every law here; off = the calm-air controllers.
    pub enabled: bool,
    /// Weathervane the hover heading (side-in) unless a waypoint sets one.
    pub weathervane: bool,
    /// Time constant of the aero-force observer's low-pass (s).
    pub observer_tau_s: f64,
    /// Heading rate per radian of belly-direction lean (1/s).
    pub weathervane_gain_per_s: f64,
    /// Cap on the weathervane heading rate (deg/s).
    pub weathervane_max_rate_deg_s: f64,
    /// Belly-direction lean below which the weathervane does nothing (deg).
    pub weathervane_dead_zone_deg: f64,
    /// No weathervaning below this height (m): on the ground the observer
    /// sees the ground's reaction, not the wind.
    pub weathervane_min_height_m: f64,
    /// Largest hover lean (deg) the wind feed-forward and the position loops
    /// may ask for together.
    pub max_lean_deg: f64,
    /// Fraction of the full thrust the lean may use for the weight; the rest
    /// stays for the altitude and attitude loops (bounds `max_lean_deg`).
    pub thrust_margin: f64,
    /// Below this height (m) the lean is capped at `touchdown_max_lean_deg`,
    /// inside the airframe's crash tilt: a touch-down in a gust then
    /// drifts rather than tips.
    pub touchdown_height_m: f64,
    /// The lean cap near the ground (deg).
    pub touchdown_max_lean_deg: f64,
    /// Flying on an estimated height without a rangefinder reading
    /// (sensors: baro and GNSS, errors of ~0.5-1 m near the ground), the
    /// cap starts this much higher (m): at 0.5 m of estimated height the
    /// aircraft could already be on the ground, and 4 of 16 windy cycles
    /// tipped over there.
    pub estimated_height_margin_m: f64,
    /// Back-transition backstop: after braking this long (s) at no more
    /// than `back_transition_backstop_speed_m_s`, hand over to the VTOL
    /// cascade anyway.
    pub back_transition_max_brake_s: f64,
    /// The backstop's ground-speed bound (m/s).
    pub back_transition_backstop_speed_m_s: f64,
    /// Transition backstop (PitchUp): after the fixed-wing loops have flown this
    /// long (s) without the level window holding, the transition is done
    /// at the first step wing-borne (valid airspeed at or above the
    /// hand-over speed) with |θ|, |φ| within the level limits. Moderate
    /// turbulence can deny the 0.5 s window for the whole 30 s phase
    /// limit; the same loops fly on after, so only the label changes.
    pub transition_max_wingborne_s: f64,
    /// Behind actuator lags the rotor-borne attitude loops of the
    /// back-transition's brake and the transition's rotation (`[controller.
    /// back_transition]` and `[controller.transition] attitude_omega_rad_s`,
    /// a PD on the allocated double integrator) are slowed to at most this over
    /// the design airframe's servo + motor time constants (rad): each lag τ
    /// costs the loop ω_c·τ of phase at its crossover ω_c ≈ 1.7 ω. At
    /// 0.4 the nominal robust-cycle airframe (30 + 40 ms) brakes at
    /// ω 5.7 rad/s instead of 10, where the slow servos and motors of the
    /// dispersed aircraft made the nose-down pitch tumble (13 of 200 runs
    /// lost in the brake, docs/control.md). The real aircraft's lags may
    /// be half as long again as the design's: the cap is set for those
    /// (measured 0.525 → 195, 0.45 → 197, 0.4 → 198, 0.35 → 198 of 200).
    /// Ideal actuators: no cap.
    pub rotor_hold_omega_lag_rad: f64,
    /// The observer's time constant (s) when the design airframe has
    /// actuator lags (`servo_tau_s` or `motor_tau_s` > 0), if longer than
    /// `observer_tau_s`. The observer takes the commanded thrust as
    /// delivered; behind the lags the thrust it assumes leads the real one,
    /// and the difference (the loops' own transients, large in gusts) is
    /// read as aerodynamic force and fed back as lean: at 0.5 s that second
    /// path swung the leaned hover of slow-servo aircraft in 7-8 m/s from
    /// one lean limit to the other. Measured on the robust campaign
    /// (docs/control.md): 1 s and 2 s both 195 of 200 against 191.
    pub observer_tau_lagged_s: f64,
}

impl Default for WindParams {
    fn default() -> Self {
        Self {
            enabled: true,
            weathervane: true,
            observer_tau_s: 0.5,
            weathervane_gain_per_s: 3.0,
            weathervane_max_rate_deg_s: 60.0,
            weathervane_dead_zone_deg: 1.0,
            weathervane_min_height_m: 1.0,
            max_lean_deg: 60.0,
            thrust_margin: 0.7,
            touchdown_height_m: 0.5,
            touchdown_max_lean_deg: 20.0,
            estimated_height_margin_m: 0.5,
            back_transition_max_brake_s: 10.0,
            back_transition_backstop_speed_m_s: 6.0,
            transition_max_wingborne_s: 5.0,
            rotor_hold_omega_lag_rad: 0.4,
            observer_tau_lagged_s: 2.0,
        }
    }
}

impl Validate for WindParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[observer_tau_s, weathervane_max_rate_deg_s, max_lean_deg, thrust_margin,
                back_transition_max_brake_s, back_transition_backstop_speed_m_s,
                transition_max_wingborne_s, rotor_hold_omega_lag_rad, observer_tau_lagged_s],
            non_negative[weathervane_gain_per_s, weathervane_dead_zone_deg,
                weathervane_min_height_m, touchdown_height_m, estimated_height_margin_m],
        );
        crate::require!(
            out,
            path,
            self.max_lean_deg,
            |v| v < 80.0,
            "must be < 80 (the vertical Euler angles are singular at 90), got {v}"
        );
        crate::require!(
            out,
            path,
            self.thrust_margin,
            |v| v <= 1.0,
            "must be ≤ 1, got {v}"
        );
    }
}

impl WindParams {
    /// The largest lean (rad): `max_lean_deg`, or less if the rotors'
    /// `thrust_margin` share of full thrust cannot hold the weight there
    /// (cos ε ≥ m g / (margin · 2 k_T)).
    pub fn lean_limit(&self, af: &Airframe) -> f64 {
        let w = af.mass_kg * af.gravity_m_s2;
        let t = self.thrust_margin * 2.0 * af.k_thrust_n;
        let by_thrust = if t > w { (w / t).acos() } else { 0.0 };
        self.max_lean_deg.to_radians().min(by_thrust)
    }
}

/// Estimates the aerodynamic force (N, NED) from the commanded thrust, the
/// measured attitude and the measured velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroForceObserver {
    af: Airframe,
    tau: f64,
    ts: f64,
    /// Velocity (m/s, NED), attitude and body thrust (N) of the last step.
    last: Option<(Vector3<f64>, UnitQuaternion<f64>, Vector3<f64>)>,
    estimate: Vector3<f64>,
}

impl AeroForceObserver {
    /// An observer for airframe `af`, time constant `tau` (s), control period `ts` (s).
    pub fn new(af: &Airframe, tau: f64, ts: f64) -> Self {
        Self {
            af: af.clone(),
            tau,
            ts,
            last: None,
            estimate: Vector3::zeros(),
        }
    }

    /// Forgets the last sample (the next one only primes the difference).
    pub fn restart(&mut self) {
        self.last = None;
    }

    /// Starts the estimate at `f_ned` (N), e.g. from the wind an earlier
    /// controller knew.
    pub fn preload(&mut self, f_ned: Vector3<f64>) {
        self.estimate = f_ned;
    }

    /// The aerodynamic force estimate (N, NED).
    pub fn estimate(&self) -> Vector3<f64> {
        self.estimate
    }

    /// One control step: `v_ned` and `q` measured now, `u` the virtual
    /// inputs that will be held until the next step; `f_body` the
    /// accelerometer's mean specific force over the period just ended (on
    /// sensors: the measurement, instead of the estimated velocity's
    /// difference, which the GNSS corrections step).
    pub fn update(
        &mut self,
        v_ned: &Vector3<f64>,
        q: &UnitQuaternion<f64>,
        u: &Virtual,
        f_body: Option<&Vector3<f64>>,
    ) -> Vector3<f64> {
        let af = &self.af;
        if let Some((v0, q0, t_body)) = self.last {
            let m = af.mass_kg;
            // Attitude over the period: the mean of its ends' rotations.
            let thrust = 0.5 * (q0 * t_body + q * t_body);
            let raw = match f_body {
                Some(f) => m * (0.5 * (q0 * f + q * f)) - thrust,
                None => {
                    let accel = (v_ned - v0) / self.ts;
                    m * accel - Vector3::new(0.0, 0.0, m * af.gravity_m_s2) - thrust
                }
            };
            let k = self.ts / (self.tau + self.ts);
            self.estimate += k * (raw - self.estimate);
        }
        let t_body = RotorLoads::new(af, &mix(u).clamped(af)).force_body;
        self.last = Some((*v_ned, *q, t_body));
        self.estimate
    }
}

/// The lean (θ_v, ψ_v, rad) that cancels the horizontal aero force `f_ned`
/// at heading `heading`, with the thrust carrying what the air does not of
/// the weight: +θ_v tilts the thrust toward −x_h, +ψ_v toward −y_h.
pub fn lean_for_force(af: &Airframe, f_ned: &Vector3<f64>, heading: f64) -> (f64, f64) {
    let (s, c) = heading.sin_cos();
    let fx = c * f_ned.x + s * f_ned.y;
    let fy = -s * f_ned.x + c * f_ned.y;
    let up = (af.mass_kg * af.gravity_m_s2 + f_ned.z).max(0.1 * af.mass_kg * af.gravity_m_s2);
    (fx.atan2(up), fy.atan2(up))
}

/// Side-in weathervane rate (rad/s) from the wind lean (θ_v, ψ_v): null the
/// belly-direction part, turning toward the nearer wing tip.
pub fn weathervane_rate(p: &WindParams, theta_v: f64, psi_v: f64) -> f64 {
    let lean = theta_v.hypot(psi_v);
    let dz = p.weathervane_dead_zone_deg.to_radians();
    if lean <= dz {
        return 0.0;
    }
    // Fade in over one more dead zone so the rate has no step at its edge.
    let fade = ((lean - dz) / dz.max(1e-6)).min(1.0);
    let side = if psi_v < 0.0 { -1.0 } else { 1.0 };
    let cap = p.weathervane_max_rate_deg_s.to_radians();
    (-p.weathervane_gain_per_s * theta_v * side * fade).clamp(-cap, cap)
}

/// The wind-aware part of the VTOL cascade's memory.
#[derive(Debug, Clone, PartialEq)]
pub struct WindHover {
    /// The wind laws' settings.
    pub params: WindParams,
    af: Airframe,
    /// The aerodynamic force observer.
    pub observer: AeroForceObserver,
    /// Weathervaning now (per phase), and the heading reference it holds.
    pub weathervane: bool,
    /// The weathervane's heading reference (rad), once it holds one.
    pub heading_ref: Option<f64>,
    /// Largest lean the rotors can hold (rad).
    pub lean_limit: f64,
}

impl WindHover {
    /// The wind laws `params` for airframe `af` at control period `ts`.
    pub fn new(params: &WindParams, af: &Airframe, ts: f64) -> Self {
        let tau = if af.servo_tau_s > 0.0 || af.motor_tau_s > 0.0 {
            params.observer_tau_s.max(params.observer_tau_lagged_s)
        } else {
            params.observer_tau_s
        };
        Self {
            params: params.clone(),
            af: af.clone(),
            observer: AeroForceObserver::new(af, tau, ts),
            weathervane: false,
            heading_ref: None,
            lean_limit: params.lean_limit(af),
        }
    }

    /// The wind's lean at heading `heading` (rad), from the observer.
    pub fn wind_lean(&self, heading: f64) -> (f64, f64) {
        lean_for_force(&self.af, &self.observer.estimate(), heading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::{quat_from_vertical, VerticalEuler};
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn observer_recovers_a_constant_force_from_exact_kinematics() {
        // v advances by (F + m g + R·T) / m per period with the command held:
        // what is left after the thrust and gravity is F.
        let af = Airframe::default();
        let ts = 0.02;
        let mut obs = AeroForceObserver::new(&af, 0.5, ts);
        let q = quat_from_vertical(VerticalEuler {
            phi_v: 0.7,
            theta_v: 0.2,
            psi_v: -0.1,
        });
        let u = Virtual {
            u1: 0.01,
            u2: 0.05,
            u3: -0.02,
            u4: -0.4,
        };
        let f = Vector3::new(-2.0, 1.5, 0.3);
        let thrust = q * RotorLoads::new(&af, &mix(&u).clamped(&af)).force_body;
        let m = af.mass_kg;
        let mut v = Vector3::new(0.5, -0.2, 0.1);
        for _ in 0..500 {
            obs.update(&v, &q, &u, None);
            v += ts * (f + Vector3::new(0.0, 0.0, m * af.gravity_m_s2) + thrust) / m;
        }
        // 10 s = 20 τ: the low-pass has converged.
        assert!((obs.estimate() - f).norm() < 1e-6, "{:?}", obs.estimate());
    }

    #[test]
    fn lean_for_force_cancels_the_push_in_the_heading_frame() {
        let af = Airframe::default();
        let w = af.mass_kg * af.gravity_m_s2;
        let push = w * 10f64.to_radians().tan();
        // Heading north, push north (+x_h): thrust tilted toward −x_h, +θ_v.
        let (th, ps) = lean_for_force(&af, &Vector3::new(push, 0.0, 0.0), 0.0);
        assert!((th - 10f64.to_radians()).abs() < 1e-12 && ps.abs() < 1e-12);
        // Heading east, push north: north is −y_h, so −ψ_v.
        let (th, ps) = lean_for_force(&af, &Vector3::new(push, 0.0, 0.0), FRAC_PI_2);
        assert!(th.abs() < 1e-12 && (ps + 10f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn weathervane_turns_the_short_way_to_the_nearer_wing_tip() {
        let p = WindParams::default();
        // Wind from just right of the heading (the aircraft leans ahead,
        // θ_v < 0, and to the right, ψ_v < 0): turn left, bringing the right
        // tip into the wind (the shorter way, 80° against 100°).
        assert!(weathervane_rate(&p, -0.3, -0.05) < 0.0);
        assert!(weathervane_rate(&p, -0.3, 0.05) > 0.0);
        // From behind (θ_v > 0): the other way round.
        assert!(weathervane_rate(&p, 0.3, -0.05) > 0.0);
        // Edge-on (no belly-direction lean) and inside the dead zone: hold.
        assert_eq!(weathervane_rate(&p, 0.0, 0.2), 0.0);
        assert_eq!(weathervane_rate(&p, 0.01, 0.005), 0.0);
        // Capped.
        let cap = p.weathervane_max_rate_deg_s.to_radians();
        assert_eq!(weathervane_rate(&p, -1.2, -0.1), -cap);
    }

    #[test]
    fn lean_limit_keeps_thrust_for_the_weight() {
        let af = Airframe::default();
        let p = WindParams::default();
        // cos ε = m g / (0.7 · 2 k_T) = 7.342 / 13.72.
        let expect = (af.mass_kg * af.gravity_m_s2 / (0.7 * 2.0 * af.k_thrust_n)).acos();
        assert!((p.lean_limit(&af) - expect).abs() < 1e-12);
        assert!((expect.to_degrees() - 57.6).abs() < 0.1);
        let low = WindParams {
            max_lean_deg: 30.0,
            ..p.clone()
        };
        assert!((low.lean_limit(&af) - 30f64.to_radians()).abs() < 1e-12);
        assert!(WindParams {
            thrust_margin: 1.5,
            ..p.clone()
        }
        .check("wind")
        .is_err());
        assert!(WindParams {
            max_lean_deg: 85.0,
            ..p
        }
        .check("wind")
        .is_err());
    }
}
