//! What the simulation thread publishes each control step: one `Sample`
//! plus the events that happened during it. Sinks (CSV, Rerun, metrics)
//! only read these.

use crate::dynamics::State;
use crate::frames::{Euler, VerticalEuler};
use crate::rotors::Actuators;
use nalgebra::Vector3;
use serde::Serialize;
use std::fmt;

/// Flight mode of the state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Resting on the ground before take-off or after landing.
    Ground,
    Takeoff,
    Vtol,
    Transition,
    FixedWing,
    BackTransition,
    Landing,
    /// Open-loop actuator run: no controller.
    OpenLoop,
    Crashed,
}

impl Mode {
    /// Plain-word name, as in the CSV `mode` column.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Ground => "ground",
            Mode::Takeoff => "takeoff",
            Mode::Vtol => "vtol",
            Mode::Transition => "transition",
            Mode::FixedWing => "fixed_wing",
            Mode::BackTransition => "back_transition",
            Mode::Landing => "landing",
            Mode::OpenLoop => "open_loop",
            Mode::Crashed => "crashed",
        }
    }

    pub const ALL: [Mode; 9] = [
        Mode::Ground,
        Mode::Takeoff,
        Mode::Vtol,
        Mode::Transition,
        Mode::FixedWing,
        Mode::BackTransition,
        Mode::Landing,
        Mode::OpenLoop,
        Mode::Crashed,
    ];
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which controller flies a step, and whether the rotors or the wing carry
/// the aircraft: the sinks show a loop's plots only while its controller
/// flies (the vertical Euler angles are singular in wing-borne flight, the
/// 3-2-1 roll and yaw in the nose-down hover).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Flying {
    /// No controller: open loop, crashed, or the run has ended.
    Nothing,
    /// The VTOL cascade: on the ground, take-off, hover, waypoints, landing.
    Vtol,
    /// The transition's nose-up rotation on the rotors (still pulling).
    TransitionRotorBorne,
    /// The transition once the rotors push, and its fixed-wing loops.
    TransitionWingBorne,
    FixedWing,
    /// The back-transition's reversal and deceleration on the wing.
    BackTransitionWingBorne,
    /// The back-transition's brake toward the hover, on the rotors.
    BackTransitionRotorBorne,
}

impl Flying {
    /// The rotors carry the aircraft: the VTOL cascade's variables
    /// (position, vertical Euler angles, heading rate) are the ones flown.
    pub fn rotor_borne(self) -> bool {
        matches!(
            self,
            Flying::Vtol | Flying::TransitionRotorBorne | Flying::BackTransitionRotorBorne
        )
    }

    /// The wing carries the aircraft: the 3-2-1 attitude is the one flown.
    pub fn wing_borne(self) -> bool {
        matches!(
            self,
            Flying::FixedWing | Flying::TransitionWingBorne | Flying::BackTransitionWingBorne
        )
    }
}

/// The active references. Entries a mode does not control are `None`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct References {
    /// Position reference (m, NED); in fixed wing x/y are the waypoint being
    /// flown to and z the altitude reference.
    pub p_ned: Vector3<f64>,
    /// Vertical-speed reference (m/s, NED down +).
    pub vz: Option<f64>,
    /// Hover heading φ_v reference (rad).
    pub heading: Option<f64>,
    pub theta_v: Option<f64>,
    pub psi_v: Option<f64>,
    /// Heading-rate reference p (rad/s).
    pub rate_p: Option<f64>,
    pub roll: Option<f64>,
    pub pitch: Option<f64>,
    pub yaw: Option<f64>,
    /// Bearing to the target (rad), fixed wing.
    pub bearing: Option<f64>,
    pub airspeed: Option<f64>,
}

/// One control step's snapshot, taken at the start of the step (the
/// command shown is the one applied from `t` to `t + Ts`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Control step index; `t = step · Ts` exactly.
    pub step: u64,
    /// Simulated time (s).
    pub t: f64,
    pub state: State,
    pub v_ned: Vector3<f64>,
    pub euler: Euler,
    pub vertical: VerticalEuler,
    pub airspeed: f64,
    pub alpha: f64,
    pub beta: f64,
    pub lift_n: f64,
    pub drag_n: f64,
    /// Actuator command from the controller (or open-loop table).
    pub cmd: Actuators,
    /// Actuator positions actually reached (differ with lags/reversal).
    pub actual: Actuators,
    /// Rotor thrust vectors (N, body axes): right, left.
    pub thrust_r_body: Vector3<f64>,
    pub thrust_l_body: Vector3<f64>,
    /// Signed thrust along each rotor axis (N, < 0 toward the tail): right, left.
    pub thrust_axial_n: [f64; 2],
    pub refs: References,
    pub mode: Mode,
    /// Which controller flies this step.
    pub flying: Flying,
    /// Index of the mission phase being flown.
    pub phase: usize,
    pub on_ground: bool,
    /// Load factor: aerodynamic + rotor force over weight.
    pub load_factor: f64,
    /// What the sensors read and the estimator made of it this step
    /// (`None` with sensors off).
    pub sensed: Option<Box<Sensed>>,
    /// The air at the aircraft, held from `t` to `t + Ts` (m/s, NED): its
    /// total is what the air data above are computed with.
    pub wind: crate::atmosphere::WindSample,
}

/// One control step of the sensors and the estimator: the estimate the
/// controllers flew on and the raw readings of the period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// The estimator is aligned (false on the ground before the first
    /// levelling period; the other fields are then its initial values).
    pub valid: bool,
    /// Estimated attitude, body → NED.
    pub q: nalgebra::UnitQuaternion<f64>,
    pub p_ned: Vector3<f64>,
    pub v_ned: Vector3<f64>,
    /// Airspeed the controllers read (m/s), and whether the pitot gave it.
    pub airspeed_m_s: f64,
    pub airspeed_valid: bool,
    /// Angle of attack the controllers read (rad): the synthetic α where
    /// it is air-relative (`estimator::flow`), else the ground velocity's.
    pub alpha_rad: f64,
    pub gyro_bias_body: Vector3<f64>,
    pub accel_bias_ned: Vector3<f64>,
    pub gnss_aided: bool,
    /// Mean gyro and accelerometer readings of the period (body; `None`:
    /// no IMU sample delivered in it).
    pub gyro_rad_s: Option<Vector3<f64>>,
    pub accel_m_s2: Option<Vector3<f64>>,
    /// Barometric altitude (m), the latest of the period.
    pub baro_altitude_m: Option<f64>,
    /// A GNSS fix delivered in the period: position (NED, m) and the time
    /// it was measured (s; delivered `latency` later).
    pub gnss_p_ned: Option<Vector3<f64>>,
    pub gnss_t_meas_s: Option<f64>,
    /// Pitot: dynamic pressure (Pa) and the airspeed it gives (m/s).
    pub pitot_dp_pa: Option<f64>,
    pub pitot_airspeed_m_s: Option<f64>,
}

/// Something that happened, with the simulated time it happened at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    pub t: f64,
    /// How much it matters (the event log's colour and filter).
    pub level: Level,
    #[serde(flatten)]
    pub kind: EventKind,
}

/// Severity of an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// Routine detail (setpoint changes).
    Debug,
    Info,
    /// Something did not go as planned: a time-out, the duration cap, an
    /// ignored command, a manoeuvre that cannot be flown.
    Warning,
    /// The flight is lost (a crash).
    Critical,
}

impl EventKind {
    /// The level of this kind of event when nothing says otherwise.
    pub fn default_level(&self) -> Level {
        match self {
            EventKind::Crash { .. } => Level::Critical,
            EventKind::SetpointChange { .. } => Level::Debug,
            _ => Level::Info,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum EventKind {
    ModeChange {
        from: Mode,
        to: Mode,
        reason: String,
    },
    PhaseStart {
        index: usize,
        name: String,
    },
    WaypointReached {
        phase: usize,
        index: usize,
        miss_distance_m: f64,
    },
    SetpointChange {
        description: String,
    },
    LiftOff,
    Touchdown {
        speed_m_s: f64,
        tilt_deg: f64,
    },
    Crash {
        reason: String,
    },
    Info {
        message: String,
    },
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EventKind::ModeChange { from, to, reason } => write!(f, "mode {from} → {to}: {reason}"),
            EventKind::PhaseStart { index, name } => write!(f, "phase {index} ({name}) starts"),
            EventKind::WaypointReached {
                phase,
                index,
                miss_distance_m,
            } => {
                write!(
                    f,
                    "waypoint {index} of phase {phase} reached (miss {miss_distance_m:.2} m)"
                )
            }
            EventKind::SetpointChange { description } => write!(f, "setpoint: {description}"),
            EventKind::LiftOff => f.write_str("lift-off"),
            EventKind::Touchdown {
                speed_m_s,
                tilt_deg,
            } => {
                write!(
                    f,
                    "touchdown at {speed_m_s:.2} m/s, nose {tilt_deg:.1}° from vertical"
                )
            }
            EventKind::Crash { reason } => write!(f, "CRASH: {reason}"),
            EventKind::Info { message } => f.write_str(message),
        }
    }
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{:8.2} s] {}", self.t, self.kind)
    }
}
