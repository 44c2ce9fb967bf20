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
    /// Climbing vertically on the rotors to the take-off height.
    Takeoff,
    /// Rotor-borne flight: hover and waypoints on the VTOL cascade.
    Vtol,
    /// Rotating nose-up and accelerating from the hover onto the wing.
    Transition,
    /// Wing-borne flight on the fixed-wing loops.
    FixedWing,
    /// Slowing from the wing back to a rotor-borne hover.
    BackTransition,
    /// Descending vertically on the rotors to touchdown.
    Landing,
    /// Open-loop actuator run: no controller.
    OpenLoop,
    /// The flight is lost (a crash ends the run).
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

    /// Every mode, in declaration order (sinks iterate it for legends and counts).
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
    /// The fixed-wing loops (cruise, waypoints, turns).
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
    /// Vertical Euler θ_v reference (rad): thrust tilt toward -x of the heading frame.
    pub theta_v: Option<f64>,
    /// Vertical Euler ψ_v reference (rad): thrust tilt toward -y of the heading frame.
    pub psi_v: Option<f64>,
    /// Heading-rate reference p (rad/s).
    pub rate_p: Option<f64>,
    /// 3-2-1 roll reference φ (rad), fixed wing.
    pub roll: Option<f64>,
    /// 3-2-1 pitch reference θ (rad), fixed wing.
    pub pitch: Option<f64>,
    /// 3-2-1 yaw reference ψ (rad), fixed wing.
    pub yaw: Option<f64>,
    /// Bearing to the target (rad), fixed wing.
    pub bearing: Option<f64>,
    /// Airspeed reference (m/s), fixed wing.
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
    /// The true plant state (position, velocity, attitude, body rates).
    pub state: State,
    /// True velocity over the ground (m/s, NED).
    pub v_ned: Vector3<f64>,
    /// True attitude as 3-2-1 Euler angles (rad).
    pub euler: Euler,
    /// True attitude as the paper's vertical Euler angles (rad).
    pub vertical: VerticalEuler,
    /// True airspeed (m/s), relative to the air at the aircraft.
    pub airspeed: f64,
    /// True angle of attack (rad).
    pub alpha: f64,
    /// True sideslip angle (rad).
    pub beta: f64,
    /// Wing lift (N).
    pub lift_n: f64,
    /// Wing drag (N).
    pub drag_n: f64,
    /// Actuator command from the controller (or open-loop table).
    pub cmd: Actuators,
    /// Actuator positions actually reached (differ with lags/reversal).
    pub actual: Actuators,
    /// Rotor thrust vectors (N, body axes): right, left.
    pub thrust_r_body: Vector3<f64>,
    /// Left rotor's thrust vector (N, body axes).
    pub thrust_l_body: Vector3<f64>,
    /// Signed thrust along each rotor axis (N, < 0 toward the tail): right, left.
    pub thrust_axial_n: [f64; 2],
    /// The references the active controller flies to this step.
    pub refs: References,
    /// The state machine's flight mode.
    pub mode: Mode,
    /// Which controller flies this step.
    pub flying: Flying,
    /// Index of the mission phase being flown.
    pub phase: usize,
    /// The landing gear touches the ground.
    pub on_ground: bool,
    /// Load factor: aerodynamic + rotor force over weight.
    pub load_factor: f64,
    /// What the sensors read and the estimator made of it this step
    /// (`None` with sensors off).
    pub sensed: Option<Box<Sensed>>,
    /// The air at the aircraft, held from `t` to `t + Ts` (m/s, NED): its
    /// total is what the air data above are computed with.
    pub wind: crate::atmosphere::WindSample,
    /// The kinds of injected fault active this step (`[[faults]]`; empty
    /// without any).
    pub faults: crate::faults::FaultSet,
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
    /// Estimated position (m, NED).
    pub p_ned: Vector3<f64>,
    /// Estimated velocity over the ground (m/s, NED).
    pub v_ned: Vector3<f64>,
    /// Airspeed the controllers read (m/s), and whether the pitot gave it.
    pub airspeed_m_s: f64,
    /// The pitot gave that airspeed (false: it is a fallback, not a reading).
    pub airspeed_valid: bool,
    /// Angle of attack the controllers read (rad): the synthetic α where
    /// it is air-relative (`estimator::flow`), else the ground velocity's.
    pub alpha_rad: f64,
    /// Estimated gyro bias (rad/s, body).
    pub gyro_bias_body: Vector3<f64>,
    /// Estimated accelerometer bias (m/s², NED).
    pub accel_bias_ned: Vector3<f64>,
    /// GNSS fixes correct the navigation filter (false: dead reckoning).
    pub gnss_aided: bool,
    /// Mean gyro and accelerometer readings of the period (body; `None`:
    /// no IMU sample delivered in it).
    pub gyro_rad_s: Option<Vector3<f64>>,
    /// Mean accelerometer specific force of the period (m/s², body).
    pub accel_m_s2: Option<Vector3<f64>>,
    /// Barometric altitude (m), the latest of the period.
    pub baro_altitude_m: Option<f64>,
    /// A GNSS fix delivered in the period: position (NED, m) and the time
    /// it was measured (s; delivered `latency` later).
    pub gnss_p_ned: Option<Vector3<f64>>,
    /// When that fix was measured (s).
    pub gnss_t_meas_s: Option<f64>,
    /// Pitot: dynamic pressure (Pa) and the airspeed it gives (m/s).
    pub pitot_dp_pa: Option<f64>,
    /// The airspeed the pitot's dynamic pressure gives (m/s).
    pub pitot_airspeed_m_s: Option<f64>,
    /// The autopilot's wind estimate (m/s toward, NED); `None` while it
    /// has none (issue 20: wind triangle wing-borne, force observer in hover).
    pub wind_ned_est: Option<Vector3<f64>>,
    /// Downward rangefinder distance along the thrust axis (m); `None`: no
    /// rangefinder, or out of range this period.
    pub range_m: Option<f64>,
    /// The estimator's height above the ground from the rangefinder (m,
    /// tilt-corrected); `None` while it has no valid reading
    /// (`estimator::Estimate::height_agl_m`).
    pub height_agl_m: Option<f64>,
}

/// Something that happened, with the simulated time it happened at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Simulated time it happened at (s).
    pub t: f64,
    /// How much it matters (the event log's colour and filter).
    pub level: Level,
    #[serde(flatten)]
    /// What happened.
    pub kind: EventKind,
}

/// Severity of an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// Routine detail (setpoint changes).
    Debug,
    /// A notable step of the flight (mode and phase changes, waypoints).
    Info,
    /// Something did not go as planned: a time-out, the duration cap, an
    /// ignored command, a manoeuvre that cannot be flown.
    Warning,
    /// The flight is lost (a crash).
    Critical,
}

impl EventKind {
    /// The level of this kind of event when nothing says otherwise.
    pub(crate) fn default_level(&self) -> Level {
        match self {
            EventKind::Crash { .. } => Level::Critical,
            EventKind::Fault { cleared: false, .. } => Level::Warning,
            EventKind::FaultDetected { detection } if !detection.cleared => Level::Warning,
            EventKind::SetpointChange { .. } => Level::Debug,
            _ => Level::Info,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
/// What an [`Event`] reports; serialised with an `event` tag for the JSON log.
pub enum EventKind {
    /// The state machine changed flight mode.
    ModeChange {
        /// Mode left.
        from: Mode,
        /// Mode entered.
        to: Mode,
        /// Why (the condition that fired).
        reason: String,
    },
    /// A mission phase started.
    PhaseStart {
        /// Index of the phase in the mission.
        index: usize,
        /// The phase's name.
        name: String,
    },
    /// A waypoint of a phase was reached.
    WaypointReached {
        /// Index of the phase.
        phase: usize,
        /// Index of the waypoint within the phase.
        index: usize,
        /// Closest approach to the waypoint on the way to it (m).
        miss_distance_m: f64,
    },
    /// A setpoint changed (keyboard or mission).
    SetpointChange {
        /// What changed, in words.
        description: String,
    },
    /// The aircraft left the ground.
    LiftOff,
    /// The aircraft touched the ground.
    Touchdown {
        /// Speed at contact (m/s).
        speed_m_s: f64,
        /// Angle between the nose and straight down at contact (°; 0 nose down).
        tilt_deg: f64,
    },
    /// The flight is lost.
    Crash {
        /// Why (a hard landing, a ground strike, a numerical blow-up).
        reason: String,
    },
    /// An injected fault (`[[faults]]`) began or cleared: what the mission
    /// did to the aircraft, not anything the autopilot noticed.
    Fault {
        /// The fault: kind, side or sensor and axis, value.
        #[serde(flatten)]
        fault: crate::faults::FaultInfo,
        /// False when it begins, true when its `duration_s` is over.
        cleared: bool,
    },
    /// The autopilot noticed a fault from what it measures (or saw it
    /// clear), and the failsafe it took.
    FaultDetected {
        /// What, where, how large, the failsafe.
        #[serde(flatten)]
        detection: crate::detection::Detection,
    },
    /// A free-form notice.
    Info {
        /// The notice.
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
            EventKind::Fault { fault, cleared } => {
                let what = if *cleared { "cleared" } else { "injected" };
                write!(f, "fault {what}: {fault}")
            }
            EventKind::FaultDetected { detection } => write!(f, "fault detected: {detection}"),
            EventKind::Info { message } => f.write_str(message),
        }
    }
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{:8.2} s] {}", self.t, self.kind)
    }
}
