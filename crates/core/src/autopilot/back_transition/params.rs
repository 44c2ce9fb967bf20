//! Parameters of the back-transition: the `[controller.back_transition]`
//! table, its defaults (designed for the V-Skye) and their validation.

use crate::problem::{Problems, Validate};
use serde::{Deserialize, Serialize};

/// Parameters of the back-transition (defaults designed for the V-Skye).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackTransitionParams {
    /// Decelerate with the thrust already reversed, the collective held at
    /// this pulling |u4| (a brake: thrust toward the tail). 0 = decelerate
    /// on the fixed-wing airspeed loop instead (throttle at its floor, drag
    /// only) and reverse the thrust at the brake.
    pub decelerate_pull_throttle: f64,
    /// With a pulling deceleration and a finite rotor reversal time, the
    /// attitude is held (PD, no integrators to wind up while the rotors
    /// give no thrust) for the reversal time plus this (s) before the
    /// fixed-wing loops take over.
    pub reverse_settle_s: f64,
    /// Airspeed reference of the fixed-wing loops while decelerating, as a
    /// multiple of the level-flight stall speed (only used when
    /// `decelerate_pull_throttle` is 0).
    pub decelerate_to_stall_ratio: f64,
    /// Brake (pitch the nose down toward the hover) once the airspeed is at
    /// or below this multiple of the stall speed.
    pub brake_at_stall_ratio: f64,
    /// Brake anyway after decelerating this long (s).
    pub max_decelerate_s: f64,
    /// Top rate of the pitch reference (deg/s) and its approach rate (1/s
    /// × the remaining angle), as in the forward transition.
    pub pitch_rate_deg_s: f64,
    /// The pitch reference's approach rate (1/s × the remaining angle).
    pub pitch_approach_per_s: f64,
    /// Horizontal ground velocity → tilt of the thrust from straight up
    /// (vertical Euler θ_v along the bearing, ψ_v across it): a PI, gain
    /// (rad per m/s), integral time (s, 0 = none; it holds the tilt a steady
    /// wind needs) and limit (deg).
    pub velocity_gain_rad_per_m_s: f64,
    /// Integral time of the velocity PI (s, 0 = none).
    pub velocity_ti_s: f64,
    /// Limit of the velocity PI's tilt (deg).
    pub max_brake_tilt_deg: f64,
    /// Attitude loops while reversing and braking (per body axis, on the
    /// allocated plant θ̈ = a): closed-loop ω (rad/s).
    pub attitude_omega_rad_s: f64,
    /// Damping ζ of the attitude loops.
    pub attitude_zeta: f64,
    /// Altitude hold by the collective while braking: ω (rad/s).
    pub altitude_omega_rad_s: f64,
    /// Damping ζ of the altitude hold.
    pub altitude_zeta: f64,
    /// Least pulling collective |u4| while braking.
    pub min_pull_throttle: f64,
    /// Most pulling collective |u4| while braking; also the pull with the
    /// nose at or above the horizon.
    pub max_pull_throttle: f64,
    /// Completion criterion (see the module doc): the nose within this of
    /// straight down (deg).
    pub max_tilt_deg: f64,
    /// Completion: horizontal ground speed at most this (m/s).
    pub max_ground_speed_m_s: f64,
    /// Completion: |vertical speed| at most this (m/s).
    pub max_vertical_speed_m_s: f64,
    /// Completion: |ω_B| at most this (rad/s).
    pub max_rate_rad_s: f64,
    /// Completion: all of the criterion held this long (s).
    pub hold_s: f64,
}

impl Default for BackTransitionParams {
    fn default() -> Self {
        Self {
            decelerate_pull_throttle: 0.2,
            reverse_settle_s: 0.2,
            decelerate_to_stall_ratio: 1.05,
            brake_at_stall_ratio: 1.1,
            max_decelerate_s: 10.0,
            pitch_rate_deg_s: 120.0,
            pitch_approach_per_s: 8.0,
            velocity_gain_rad_per_m_s: 0.25,
            velocity_ti_s: 2.0,
            max_brake_tilt_deg: 30.0,
            attitude_omega_rad_s: 10.0,
            attitude_zeta: 0.8,
            altitude_omega_rad_s: 2.0,
            altitude_zeta: 0.9,
            min_pull_throttle: 0.1,
            max_pull_throttle: 0.95,
            max_tilt_deg: 10.0,
            max_ground_speed_m_s: 0.3,
            max_vertical_speed_m_s: 0.1,
            max_rate_rad_s: 0.3,
            hold_s: 0.3,
        }
    }
}

impl Validate for BackTransitionParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[decelerate_to_stall_ratio, brake_at_stall_ratio, max_decelerate_s,
                pitch_rate_deg_s, pitch_approach_per_s, velocity_gain_rad_per_m_s,
                max_brake_tilt_deg, attitude_omega_rad_s, attitude_zeta, altitude_omega_rad_s,
                altitude_zeta, max_tilt_deg, max_ground_speed_m_s, max_vertical_speed_m_s,
                max_rate_rad_s],
            non_negative[reverse_settle_s, velocity_ti_s, hold_s],
        );
        crate::require!(
            out,
            path,
            self.decelerate_pull_throttle,
            |v| v.is_finite() && (0.0..=1.0).contains(&v),
            "must be in [0, 1], got {v}"
        );
        crate::require!(
            out,
            path,
            self.decelerate_to_stall_ratio,
            |v| v >= 1.0,
            "must be ≥ 1 (no stalled flight), got {v}"
        );
        let decelerate = self.decelerate_to_stall_ratio;
        crate::require!(
            out,
            path,
            self.brake_at_stall_ratio,
            |v| v >= decelerate,
            "({v}) must be ≥ decelerate_to_stall_ratio ({decelerate})"
        );
        crate::require!(
            out,
            path,
            self.max_brake_tilt_deg,
            |v| v < 60.0,
            "must be < 60, got {v}"
        );
        crate::require!(
            out,
            path,
            self.max_tilt_deg,
            |v| v < 45.0,
            "must be < 45, got {v}"
        );
        let max = self.max_pull_throttle;
        crate::require!(
            out,
            path,
            self.min_pull_throttle,
            |v| v > 0.0 && v < max,
            "must be in (0, max_pull_throttle = {max}), got {v}"
        );
        crate::require!(
            out,
            path,
            self.max_pull_throttle,
            |v| v <= 1.0,
            "must be ≤ 1, got {v}"
        );
    }
}
