//! Mission files: the TOML schema, its validation, and the resolved plan
//! the simulation flies.
//!
//! A mission is either a sequence of closed-loop `[[phases]]` or an
//! open-loop `[[actuators]]` table (model validation, no controller). The
//! field-by-field reference is `missions/README.md`. Every error names the
//! file, line and column, the field and the reason (`located`); the
//! overrides of gains and airframe are checked in `overrides`; the initial
//! condition is resolved in `initial`, the phases in `phases`, the scripted
//! inputs in `inputs`.

use crate::autopilot::back_transition::BackTransitionParams;
use crate::autopilot::gains::{GainsError, FIXED_WING_PATH, VTOL_PATH};
use crate::autopilot::transition::TransitionParams;
use crate::dynamics::State;
use crate::frames::{q_nose_down, quat_from_euler, quat_from_vertical, Euler, VerticalEuler};
use crate::params::{Airframe, Timing};
use crate::problem::Validate;
use crate::rotors::Actuators;
use crate::setpoint::SetpointCommand;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::path::Path;

mod error;
mod faults;
mod initial;
mod inputs;
mod located;
mod overrides;
mod phases;
mod sensing;
mod spec;
mod wind;

pub use crate::autopilot::gains::{GainSet, Gains};
pub use crate::params::suggest;
pub use error::MissionError;
pub use faults::FaultSpec;
use initial::*;
use inputs::*;
use located::*;
pub use located::{field_at, line_col, locate};
use overrides::*;
pub use overrides::{manoeuvre_params, merge_airframe, ManoeuvreParams};
use phases::*;
use sensing::*;
pub use spec::*;

/// `[wind]`: mean wind, shear, turbulence and gusts (`atmosphere`).
pub use crate::atmosphere::WindSpec;

/// A checked input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedInput {
    /// Flight time at which it applies (s).
    pub t: f64,
    /// The live setpoint change, as the keyboard would send it.
    pub command: SetpointCommand,
}

/// A VTOL waypoint, checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Position (m, NED).
    pub p_ned: Vector3<f64>,
    /// Reached when closer than this (m).
    pub acceptance_radius_m: f64,
    /// Time to stay within the radius before moving on (s), VTOL.
    pub hold_s: f64,
    /// Hover heading while flying to it (rad from north), VTOL.
    pub heading: Option<f64>,
    /// Airspeed on the leg to it (m/s), fixed wing.
    pub airspeed_m_s: Option<f64>,
}

/// A checked phase.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Vertical climb from the ground or hover.
    Takeoff {
        /// Target altitude (m above ground).
        altitude_m: f64,
        /// Vertical speed (m/s).
        climb_rate_m_s: f64,
    },
    /// Timed setpoints for the active loops.
    Setpoints {
        /// Phase length (s).
        duration_s: f64,
        /// The setpoints, in time order.
        steps: Vec<SetpointStep>,
    },
    /// Hover flight through waypoints.
    Vtol {
        /// The waypoints, in order.
        waypoints: Vec<Waypoint>,
        /// Speed of the moving reference along a leg (m/s).
        speed_m_s: f64,
    },
    /// Hover to wing-borne flight.
    Transition {
        /// How the nose comes up.
        strategy: TransitionStrategy,
        /// Fly toward this point (m, NED); along the heading when `None`.
        toward_ned: Option<Vector3<f64>>,
        /// Airspeed to reach (m/s).
        airspeed_m_s: f64,
        /// Pitch at which thrust is reversed (deg, as written; `pitch_up`).
        reverse_at_pitch_deg: f64,
    },
    /// Wing-borne flight through waypoints.
    FixedWing {
        /// The waypoints, in order.
        waypoints: Vec<Waypoint>,
        /// Cruise airspeed (m/s); a waypoint's own airspeed wins on its leg.
        airspeed_m_s: f64,
    },
    /// Wing-borne back to hover (`BackTransitionParams`).
    BackTransition,
    /// Vertical descent to touchdown.
    Land {
        /// Descent speed (m/s).
        climb_rate_m_s: f64,
    },
}

/// A checked phase with its display name and time limit.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPhase {
    /// Display name: the file's `name`, else the kind and the phase's index.
    pub name: String,
    /// Its kind, for logs and reports.
    pub kind: PhaseKind,
    /// The checked phase.
    pub phase: Phase,
    /// Give up on this phase after this long (s).
    pub timeout_s: Option<f64>,
    /// The phase's `weathervane` key, if given.
    pub weathervane: Option<bool>,
}

/// The resolved initial condition.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialCondition {
    /// The 6-DoF state at t = 0.
    pub state: State,
    /// Starts resting on the ground (contact active).
    pub on_ground: bool,
    /// Actuator positions at t = 0 (hover or trim throttle).
    pub actuators: Actuators,
    /// Starts in trimmed level flight: the fixed-wing loops fly from t = 0.
    pub kind_level: bool,
}

/// A mission ready to fly.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// The file's `name`.
    pub name: String,
    /// The file's `description`.
    pub description: String,
    /// Path of the mission file, for reports.
    pub source: String,
    /// Flight time cap (s); `None` caps at `sim::DEFAULT_CAP_S`.
    pub duration_s: Option<f64>,
    /// Seeds every random process: same mission, same seed, same flight.
    pub seed: u64,
    /// The aircraft flown: the airframe with `[airframe]` applied.
    pub airframe: Airframe,
    /// The autopilot's model of it: `airframe` with
    /// `[controller.design_airframe]` laid over (equal to `airframe` when
    /// the mission has none). The gains, trims, allocator, synthetic α,
    /// wind observer and landing are computed on this one; the plant flies
    /// `airframe`.
    pub design_airframe: Airframe,
    /// The gain set with `[controller.vtol]` and `[controller.fixed_wing]`
    /// applied.
    pub gains: Gains,
    /// The transition parameters with `[controller.transition]` applied (a
    /// `transition` phase's own strategy and reversal pitch win over them).
    pub transition: TransitionParams,
    /// The back-transition parameters with `[controller.back_transition]`.
    pub back_transition: BackTransitionParams,
    /// The wind-aware laws with `[controller.wind]` applied.
    pub wind_control: crate::autopilot::wind_laws::WindParams,
    /// Fault detection and failsafes with `[controller.failsafe]` applied.
    pub failsafe: crate::autopilot::failsafe::FailsafeParams,
    /// The landing parameters with `[controller.landing]` applied.
    pub landing: crate::autopilot::landing::LandingParams,
    /// Physics and control periods (s).
    pub timing: Timing,
    /// Mean wind (m/s, NED).
    pub wind_ned: Vector3<f64>,
    /// The whole `[wind]` (validated): turbulence, gusts, shear.
    pub wind: WindSpec,
    /// The resolved initial condition.
    pub initial: InitialCondition,
    /// Open-loop actuator schedule (`[[actuators]]`); empty for closed loop.
    pub open_loop: Vec<ActuatorEntry>,
    /// Closed-loop phases, in order; empty for open loop.
    pub phases: Vec<PlannedPhase>,
    /// Timed live setpoint changes, in time order.
    pub inputs: Vec<TimedInput>,
    /// The sensor set; the controllers fly on the estimator when enabled.
    pub sensors: crate::sensors::SensorsConfig,
    /// The estimator's options (used when sensors are on).
    pub estimator: crate::estimator::EstimatorParams,
    /// `[[faults]]`, checked, in file order (none: a perfect aircraft).
    pub faults: Vec<crate::faults::Fault>,
}

/// Default VTOL acceptance radius (m).
pub const VTOL_ACCEPTANCE_M: f64 = 1.0;
/// Default fixed-wing acceptance radius (m).
pub const FW_ACCEPTANCE_M: f64 = 30.0;
/// Default cruise airspeed (m/s), paper §5.1.2.
pub const CRUISE_M_S: f64 = 15.0;
/// Lowest fixed-wing waypoint, altitude setpoint and transition start (m).
pub const FW_MIN_ALTITUDE_M: f64 = 20.0;
/// Default descent rate of a `land` phase or command (m/s).
pub const LAND_RATE_M_S: f64 = 0.8;
/// Default climb rate of a `takeoff` phase (m/s).
pub const TAKEOFF_RATE_M_S: f64 = 1.5;
/// Default speed of the VTOL moving reference along a leg (m/s).
pub const VTOL_LEG_SPEED_M_S: f64 = 3.0;

/// What the command line lays over a mission file.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadOptions<'a> {
    /// `--airframe`: sits between the built-in defaults and the mission's
    /// `[airframe]`.
    pub airframe_base: Option<&'a toml::Table>,
    /// `--gains`: replaces the mission's `[controller] gains`.
    pub gains: Option<GainSet>,
}

impl Mission {
    /// Reads and checks a mission file.
    pub fn load(path: &Path) -> Result<Mission, MissionError> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// Reads and checks a mission file with the command line's options.
    pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<Mission, MissionError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path)
            .map_err(|e| MissionError::in_file(&file, format!("cannot read: {e}")))?;
        let src = String::from_utf8(bytes).map_err(|e| {
            let text = String::from_utf8_lossy(e.as_bytes());
            let at = e.utf8_error().valid_up_to();
            MissionError::at_offset(&file, &text, Some(at), "is not valid UTF-8")
        })?;
        Self::from_toml_with(&src, &file, opts)
    }

    /// Parses and checks mission text. `airframe_base` (from `--airframe`)
    /// sits between the built-in defaults and the mission's `[airframe]`.
    pub fn from_toml(
        src: &str,
        file: &str,
        airframe_base: Option<&toml::Table>,
    ) -> Result<Mission, MissionError> {
        Self::from_toml_with(
            src,
            file,
            &LoadOptions {
                airframe_base,
                gains: None,
            },
        )
    }

    /// Parses and checks mission text with the command line's options.
    pub fn from_toml_with(
        src: &str,
        file: &str,
        opts: &LoadOptions,
    ) -> Result<Mission, MissionError> {
        let spec: MissionSpec = toml::from_str(src).map_err(|e| {
            let at = e.span().map(|s| s.start);
            MissionError {
                field: at.and_then(|a| field_at(src, a)),
                ..MissionError::at_offset(file, src, at, explain_serde(e.message()))
            }
        })?;
        let ctx = Ctx { file, src };
        Self::check(spec, &ctx, opts)
    }

    fn check(spec: MissionSpec, ctx: &Ctx, opts: &LoadOptions) -> Result<Mission, MissionError> {
        if let Some(over) = &spec.airframe {
            check_airframe_keys(ctx, "airframe", over)?;
        }
        let airframe = merge_airframe(opts.airframe_base, spec.airframe.as_ref())
            .map_err(|p| ctx.problem(p))?;
        airframe.check("airframe").map_err(|p| ctx.problem(p))?;
        let design_airframe = design_airframe(ctx, &spec, opts, &airframe)?;
        spec.timing.substeps().map_err(|p| ctx.problem(p))?;
        let duration_s = match spec.duration {
            Some(d) => Some(positive(ctx, "duration", d)?),
            None => None,
        };
        let wind_ned = finite3(ctx, "wind.velocity_ned", spec.wind.velocity_ned)?;
        wind::check(ctx, &spec.wind)?;
        let initial = resolve_initial(ctx, &spec.initial, &airframe)?;

        if !spec.actuators.is_empty() && !spec.phases.is_empty() {
            return Err(ctx.err(
                "actuators",
                "an open-loop mission cannot also have [[phases]]",
            ));
        }
        check_open_loop(ctx, &spec.actuators, &airframe)?;
        if !spec.actuators.is_empty() && duration_s.is_none() {
            return Err(ctx.err(
                "duration",
                "an open-loop mission needs a top-level `duration` (s)",
            ));
        }
        if spec.actuators.is_empty() && spec.phases.is_empty() {
            return Err(ctx.err(
                "phases",
                "the mission has no [[phases]] (and no open-loop [[actuators]])",
            ));
        }
        if !spec.actuators.is_empty() && !spec.inputs.is_empty() {
            return Err(ctx.err(
                "inputs",
                "an open-loop mission takes no [[inputs]] (no controller runs)",
            ));
        }
        // A phase's reversal pitch defaults to `[controller.transition]`'s.
        let transition = match &spec.controller.transition {
            Some(over) => manoeuvre_params(over).map_err(|p| ctx.problem(p))?,
            None => TransitionParams::default(),
        };
        let phases = check_phases(
            ctx,
            &spec.phases,
            &airframe,
            &transition,
            initial.kind_level,
        )?;
        let inputs = check_inputs(ctx, &spec.inputs, spec.timing.control_period_s, duration_s)?;
        let (gains, back_transition) =
            check_controller(ctx, &spec.controller, &design_airframe, opts.gains)?;
        check_sensing(ctx, &spec.sensors, &spec.estimator)?;
        let faults = faults::check(
            ctx,
            &spec.faults,
            spec.sensors.enabled && spec.actuators.is_empty(),
        )?;
        let wind_control = match &spec.controller.wind {
            Some(over) => manoeuvre_params(over).map_err(|p| ctx.problem(p))?,
            None => Default::default(),
        };
        let landing = match &spec.controller.landing {
            Some(over) => manoeuvre_params(over).map_err(|p| ctx.problem(p))?,
            None => Default::default(),
        };
        let failsafe = match &spec.controller.failsafe {
            Some(over) => manoeuvre_params(over).map_err(|p| ctx.problem(p))?,
            None => Default::default(),
        };
        Ok(Mission {
            failsafe,
            faults,
            wind_control,
            landing,
            inputs,
            sensors: spec.sensors,
            estimator: spec.estimator,
            name: spec.name,
            description: spec.description,
            source: ctx.file.to_string(),
            duration_s,
            seed: spec.seed,
            airframe,
            design_airframe,
            gains,
            transition,
            back_transition,
            timing: spec.timing,
            wind_ned,
            wind: spec.wind,
            initial,
            open_loop: spec.actuators,
            phases,
        })
    }
}

/// The `[controller]` gains and back-transition parameters, resolved.
fn check_controller(
    ctx: &Ctx,
    spec: &ControllerSpec,
    airframe: &Airframe,
    gain_set: Option<GainSet>,
) -> Result<(Gains, BackTransitionParams), MissionError> {
    // The designs run once (not at all for complete, pinned tables):
    // their loop names check the overrides, then the overrides are laid
    // over them.
    let designed = Gains::designed_or_pinned(
        airframe,
        gain_set.unwrap_or(spec.gains),
        spec.vtol.as_ref(),
        spec.fixed_wing.as_ref(),
    );
    if let Some(over) = &spec.vtol {
        let names = vtol_loop_names(&designed.vtol);
        check_gain_overrides(ctx, VTOL_PATH, over, Some(&names))?;
    }
    if let Some(over) = &spec.fixed_wing {
        let names = fixed_wing_names(designed.fixed_wing.as_ref().ok());
        check_gain_overrides(ctx, FIXED_WING_PATH, over, names.as_ref())?;
    }
    let back_transition = match &spec.back_transition {
        Some(over) => manoeuvre_params(over).map_err(|p| ctx.problem(p))?,
        None => Default::default(),
    };
    let gains = designed
        .overlaid(spec.vtol.as_ref(), spec.fixed_wing.as_ref())
        .map_err(|e| match e {
            GainsError::Invalid(p) => ctx.problem(p),
            other => ctx.err(VTOL_PATH, other.to_string()),
        })?;
    Ok((gains, back_transition))
}

/// The phases in order; which may follow which depends on whether the
/// aircraft is wing-borne by then.
fn check_phases(
    ctx: &Ctx,
    specs: &[PhaseSpec],
    airframe: &Airframe,
    transition: &TransitionParams,
    level_start: bool,
) -> Result<Vec<PlannedPhase>, MissionError> {
    let mut phases = Vec::new();
    // A level-flight start is already wing-borne.
    let mut fixed_wing_ok = level_start;
    for (i, p) in specs.iter().enumerate() {
        let planned = check_phase(ctx, i, p, airframe, transition, fixed_wing_ok)?;
        match planned.kind {
            PhaseKind::Transition => fixed_wing_ok = true,
            PhaseKind::BackTransition => fixed_wing_ok = false,
            _ => {}
        }
        phases.push(planned);
    }
    Ok(phases)
}

/// Open-loop actuator entries: increasing times, commands within range.
fn check_open_loop(
    ctx: &Ctx,
    entries: &[ActuatorEntry],
    airframe: &Airframe,
) -> Result<(), MissionError> {
    let mut prev_t = f64::NEG_INFINITY;
    for (i, a) in entries.iter().enumerate() {
        let f = |n: &str| format!("actuators[{i}].{n}");
        finite(ctx, &f("t"), a.t)?;
        if a.t < 0.0 || a.t <= prev_t {
            return Err(ctx.err(
                f("t"),
                format!(
                    "times must start at ≥ 0 and increase, got {} after {}",
                    a.t, prev_t
                ),
            ));
        }
        prev_t = a.t;
        for (n, v) in [("delta_r", a.delta_r), ("delta_l", a.delta_l)] {
            finite(ctx, &f(n), v)?;
            if v.abs() > 1.0 {
                return Err(ctx.err(f(n), format!("throttle must be within [-1, 1], got {v}")));
            }
        }
        for (n, v) in [("lambda_r", a.lambda_r), ("lambda_l", a.lambda_l)] {
            finite(ctx, &f(n), v)?;
            if v.abs() > airframe.tilt_limit_rad {
                return Err(ctx.err(
                    f(n),
                    format!(
                        "tilt must be within ±{} rad (servo range), got {v}",
                        airframe.tilt_limit_rad
                    ),
                ));
            }
        }
    }
    Ok(())
}
