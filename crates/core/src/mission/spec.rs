//! The mission file as written: the serde schema of every table, with
//! the defaults the file may leave out. `check` turns it into the
//! resolved plan ([`super::Mission`]); nothing here is checked yet.

use super::{GainSet, WindSpec};
use crate::params::Timing;
use serde::Deserialize;

/// `[controller]`: gain set and overrides.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The base gain set the overrides apply to.
    #[serde(default)]
    pub gains: GainSet,
    /// Overrides of individual VTOL loops, e.g. `[controller.vtol.theta_v]`.
    #[serde(default)]
    pub vtol: Option<toml::Table>,
    /// Overrides of individual fixed-wing loops.
    #[serde(default)]
    pub fixed_wing: Option<toml::Table>,
    /// Overrides of the transition parameters (`transition::TransitionParams`);
    /// a transition phase's own keys win over them.
    #[serde(default)]
    pub transition: Option<toml::Table>,
    /// Overrides of the back-transition parameters
    /// (`back_transition::BackTransitionParams`).
    #[serde(default)]
    pub back_transition: Option<toml::Table>,
    /// The wind-aware laws (`wind::WindParams`), off unless `enabled`.
    #[serde(default)]
    pub wind: Option<toml::Table>,
    /// Overrides of the landing parameters (`landing::LandingParams`).
    #[serde(default)]
    pub landing: Option<toml::Table>,
    /// The autopilot's model of the aircraft: airframe fields laid over the
    /// mission's `[airframe]` (absent: the autopilot knows the aircraft).
    #[serde(default)]
    pub design_airframe: Option<toml::Table>,
    /// Fault detection and failsafes (`failsafe::FailsafeParams`).
    #[serde(default)]
    pub failsafe: Option<toml::Table>,
}

/// Initial condition kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialKind {
    /// At rest on the ground, nose down, at `position_ned` (z = 0).
    Ground,
    /// Hovering nose down at `position_ned` with the hover throttle.
    Hover,
    /// Trimmed level flight at `airspeed_m_s` and `heading_deg`.
    Level,
    /// A full state: position, body velocity, attitude, body rates.
    State,
}

/// `[initial]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Defaults to `state` when any state field is given, else `ground`.
    pub kind: Option<InitialKind>,
    /// m, NED.
    pub position_ned: Option<[f64; 3]>,
    /// m/s, body axes.
    pub velocity_body: Option<[f64; 3]>,
    /// Scalar first, body → NED.
    pub quaternion: Option<[f64; 4]>,
    /// 3-2-1 Euler angles [roll, pitch, yaw] in degrees.
    pub euler_deg: Option<[f64; 3]>,
    /// rad/s, body axes.
    pub rates_body: Option<[f64; 3]>,
    /// Heading (deg from north) for `hover` and `level`.
    pub heading_deg: Option<f64>,
    /// Airspeed (m/s) for `level`.
    pub airspeed_m_s: Option<f64>,
}

/// One open-loop actuator entry: held from `t` until the next entry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorEntry {
    /// s.
    pub t: f64,
    /// Right rotor throttle δ_R ∈ [-1, 1] (negative: reversed thrust).
    pub delta_r: f64,
    /// Left rotor throttle δ_L ∈ [-1, 1].
    pub delta_l: f64,
    /// Right rotor tilt λ_R (rad).
    pub lambda_r: f64,
    /// Left rotor tilt λ_L (rad).
    pub lambda_l: f64,
}

/// Phase kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseKind {
    /// Vertical climb to an altitude.
    Takeoff,
    /// Timed setpoints for the active loops.
    Setpoints,
    /// Hover flight through waypoints.
    Vtol,
    /// Hover to wing-borne flight.
    Transition,
    /// Wing-borne flight through waypoints.
    FixedWing,
    /// Wing-borne back to hover.
    BackTransition,
    /// Vertical descent to touchdown.
    Land,
}

impl PhaseKind {
    /// The `kind` as written in the file (snake case).
    pub fn name(self) -> &'static str {
        match self {
            PhaseKind::Takeoff => "takeoff",
            PhaseKind::Setpoints => "setpoints",
            PhaseKind::Vtol => "vtol",
            PhaseKind::Transition => "transition",
            PhaseKind::FixedWing => "fixed_wing",
            PhaseKind::BackTransition => "back_transition",
            PhaseKind::Land => "land",
        }
    }
}

/// Transition strategies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TransitionStrategy {
    /// Switch straight to the fixed-wing loops at fixed-wing throttle.
    Paper,
    /// Rotate the nose up with the thrust still reversed, reverse near
    /// level (this project's default).
    #[default]
    PitchUp,
}

/// A timed setpoint: fields left out keep their previous value.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetpointStep {
    /// s from the phase start.
    pub t_s: f64,
    /// m, NED (VTOL).
    pub position_ned: Option<[f64; 3]>,
    /// Hover heading (deg from north).
    pub heading_deg: Option<f64>,
    /// m above the ground (fixed wing).
    pub altitude_m: Option<f64>,
    /// m/s (fixed wing).
    pub airspeed_m_s: Option<f64>,
    /// deg from north (fixed wing).
    pub bearing_deg: Option<f64>,
}

/// A waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    /// m, NED.
    pub position_ned: [f64; 3],
    /// Reached when closer than this (m).
    pub acceptance_radius_m: Option<f64>,
    /// Time to stay within the radius before moving on (s), VTOL.
    pub hold_s: Option<f64>,
    /// Hover heading while flying to it (deg from north), VTOL.
    pub heading_deg: Option<f64>,
    /// Airspeed on the leg to it (m/s), fixed wing.
    pub airspeed_m_s: Option<f64>,
}

/// `[[phases]]` as written; `Phase` is the checked form.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// What the phase does; decides which other keys apply.
    pub kind: PhaseKind,
    /// Display name; defaults to the kind and the phase's 0-based index (`vtol 2`).
    pub name: Option<String>,
    /// takeoff: target altitude (m above ground).
    pub altitude_m: Option<f64>,
    /// takeoff/land: vertical speed (m/s).
    pub climb_rate_m_s: Option<f64>,
    /// setpoints: phase length (s).
    pub duration_s: Option<f64>,
    /// Give up on this phase after this long (s).
    pub timeout_s: Option<f64>,
    /// takeoff/setpoints/vtol/land: weathervane the hover heading (with
    /// `[controller.wind] enabled`); default on unless the phase sets a heading.
    pub weathervane: Option<bool>,
    /// vtol: speed of the moving reference along a leg (m/s).
    pub speed_m_s: Option<f64>,
    /// setpoints: the timed setpoints.
    #[serde(default)]
    pub steps: Vec<SetpointStep>,
    /// vtol/fixed_wing: the waypoints, in order.
    #[serde(default)]
    pub waypoints: Vec<WaypointSpec>,
    /// transition: strategy.
    pub strategy: Option<TransitionStrategy>,
    /// transition: fly toward this point (m, NED).
    pub toward_ned: Option<[f64; 3]>,
    /// transition/fixed_wing: airspeed (m/s).
    pub airspeed_m_s: Option<f64>,
    /// transition (pitch_up): pitch at which thrust is reversed (deg).
    pub reverse_at_pitch_deg: Option<f64>,
}

/// The mission file as written.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// Display name.
    #[serde(default)]
    pub name: String,
    /// Free text, shown in reports.
    #[serde(default)]
    pub description: String,
    /// Flight time cap (s); required for open-loop runs.
    pub duration: Option<f64>,
    /// Seeds every random process (none are on by default): same mission,
    /// same seed, same flight.
    #[serde(default)]
    pub seed: u64,
    /// `[initial]`: where and how the flight starts.
    #[serde(default)]
    pub initial: InitialSpec,
    /// Airframe overrides: any field of `params::Airframe`.
    pub airframe: Option<toml::Table>,
    /// `[controller]`: gain set and overrides.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// `[timing]`: physics and control periods (s).
    #[serde(default)]
    pub timing: Timing,
    /// `[wind]`: mean wind, shear, turbulence and gusts.
    #[serde(default)]
    pub wind: WindSpec,
    /// `[[actuators]]`: an open-loop schedule (no controller).
    #[serde(default)]
    pub actuators: Vec<ActuatorEntry>,
    /// `[[phases]]`: the closed-loop flight plan.
    #[serde(default)]
    pub phases: Vec<PhaseSpec>,
    /// Timed live setpoint changes (written by `--record-script`).
    #[serde(default)]
    pub inputs: Vec<InputSpec>,
    /// `[sensors]`: fly on sensors and the estimator (off by default).
    #[serde(default)]
    pub sensors: crate::sensors::SensorsConfig,
    /// `[estimator]`: its options (used when sensors are on).
    #[serde(default)]
    pub estimator: crate::estimator::EstimatorParams,
    /// `[[faults]]`: injected sensor and actuator faults (none by default).
    #[serde(default)]
    pub faults: Vec<super::FaultSpec>,
}

/// One `[[inputs]]` entry: a live setpoint change at time `t` (s); the
/// other keys are the command (`SetpointCommand`, read in `check`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct InputSpec {
    /// Flight time (s).
    pub t: f64,
    /// The command's keys, unchecked.
    #[serde(flatten)]
    pub command: toml::Table,
}
