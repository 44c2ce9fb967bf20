//! The simulation: plant and controllers stepped together, the flight-mode
//! state machine and the performance bookkeeping; phase guidance is in
//! `guidance`, the run report in `report`.
//!
//! `Simulation::step` advances one control period (the PIDs run at Ts, the
//! plant integrates `Ts / dt` RK4 steps with the command held) and returns
//! the sample taken at the start of the period with the events of the
//! period. It does no I/O: threads and sinks live in the binary.

use crate::aerodynamics::AeroState;
use crate::autopilot::fixed_wing::FwRefs;
use crate::autopilot::supervisor::Supervisor;
use crate::autopilot::vtol::{VtolController, VtolRefs};
use crate::autopilot::Refs;
use crate::control::Estimate;
use crate::dynamics::Plant;
use crate::frames::{euler_from_quat, vertical_from_quat};
use crate::mission::{Mission, PhaseKind, PlannedPhase};
use crate::rotors::Actuators;
use crate::telemetry::{Event, EventKind, Flying, Level, Mode, References, Sample};
use nalgebra::Vector3;

mod air;
mod commands;
mod estimation_errors;
mod failsafe;
mod guidance;
mod handover;
mod phases;
mod report;
mod sensing;
mod tracking;

pub use crate::autopilot::gains::tuned_controller_toml;
pub use crate::mission::FW_MIN_ALTITUDE_M;
pub use crate::setpoint::SetpointCommand;
pub use estimation_errors::EstimationErrors;
use guidance::Guidance;
pub use guidance::{TRANSITION_TIMEOUT_S, VTOL_ACCEL_M_S2};
pub use report::Envelope;
use report::Records;
pub use report::TransitionReport;
pub use report::{Outcome, PhaseReport, Report, WaypointReport};

/// Flight-time cap (s) when a mission gives no `duration`.
pub const DEFAULT_CAP_S: f64 = 3600.0;

/// Highest fixed-wing airspeed setpoint (m/s).
pub const FW_MAX_AIRSPEED_M_S: f64 = 25.0;

/// Course within this of the new leg (deg) completes a fixed-wing turn.
pub const TURN_DONE_DEG: f64 = 5.0;

/// The simulation of one mission.
pub struct Simulation {
    /// The mission flown.
    pub mission: Mission,
    /// The mission's phases, which the simulation reads only from here:
    /// shared, so that guidance can hold one while it updates the
    /// simulation (no per-step copy).
    phases: std::sync::Arc<[PlannedPhase]>,
    /// The plant: the true aircraft.
    pub plant: Plant,
    air: air::Air,
    /// The active controller, its hand-overs and the decisions on the estimate.
    supervisor: Supervisor,
    /// The report's figures, gathered while the mission flies.
    records: Records,
    substeps: u32,
    ts: f64,
    dt: f64,
    step: u64,
    mode: Mode,
    phase: usize,
    phase_start_s: f64,
    guidance: Guidance,
    /// The references held: guidance's, or the user's setpoint.
    refs: Refs,
    pending: Vec<Event>,
    events: Vec<Event>,
    crash: Option<String>,
    outcome: Option<Outcome>,
    cap_s: f64,
    /// The user holds the setpoint; phase guidance is suspended.
    manual: bool,
    /// Landing on the user's command.
    landing: bool,
    /// Commands applied so far, with the control step they took effect at.
    applied: Vec<(u64, SetpointCommand)>,
    /// The last sample emitted shows the final state.
    final_emitted: bool,
    last_sample_t: f64,
    /// Scripted commands still to apply: (step, command).
    scripted: std::collections::VecDeque<(u64, SetpointCommand)>,
    /// Sensors and estimator, when the mission flies on them.
    sensing: Option<Box<sensing::Sensing>>,
    /// Wind laws: the hover is turning to this transition bearing (rad)
    /// before the transition starts.
    aligning: Option<f64>,
    /// The injected faults' bookkeeping and actuator effects (`None`
    /// without `[[faults]]`: nothing runs for them).
    faults: Option<Box<Faults>>,
    /// The actuator fault checks and the allocation's compensation
    /// (`[controller.failsafe] enabled`; `failsafe`).
    actuator_checks: Option<Box<crate::autopilot::failsafe::ActuatorMonitor>>,
}

/// A flight's injected faults: their start and end for the log, and the
/// actuator faults between the command and the plant.
struct Faults {
    log: crate::faults::FaultLog,
    actuators: crate::faults::ActuatorFaults,
}

/// One step's output.
#[derive(Debug, Clone)]
pub struct StepOutput {
    /// The sample at the start of the period.
    pub sample: Sample,
    /// The events of the period.
    pub events: Vec<Event>,
}

/// Why a checked mission cannot be flown by this build.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// `[timing]` gives no whole number of physics steps per control period.
    #[error("{0}")]
    Timing(crate::problem::Problem),
    /// A fixed-wing phase or a level start, and no fixed-wing gains (their
    /// design failed for this airframe).
    #[error("fixed-wing gains: {0}")]
    FixedWingGains(crate::autopilot::gains::GainsError),
}

impl Simulation {
    /// A simulation of `mission`, checked to be flyable by this build.
    pub fn new(mission: Mission) -> Result<Self, SimError> {
        let substeps = mission.timing.substeps().map_err(SimError::Timing)?;
        let ts = mission.timing.control_period_s;
        let dt = ts / substeps as f64;
        let gains = mission.gains.vtol.clone();
        let ic = mission.initial.clone();
        let fw_gains = mission.gains.fixed_wing.clone();
        let needs_fw = mission.initial.kind_level
            || mission
                .phases
                .iter()
                .any(|p| matches!(p.kind, PhaseKind::Transition | PhaseKind::FixedWing));
        if needs_fw {
            if let Err(e) = &fw_gains {
                return Err(SimError::FixedWingGains(e.clone()));
            }
        }
        let level_start = mission.initial.kind_level;
        let mut plant = Plant::new(
            mission.airframe.clone(),
            ic.state,
            ic.on_ground,
            ic.actuators,
        );
        plant.wind_ned = mission.wind_ned;
        let mode = if !mission.open_loop.is_empty() {
            Mode::OpenLoop
        } else if level_start {
            Mode::FixedWing
        } else if ic.on_ground {
            Mode::Ground
        } else {
            Mode::Vtol
        };
        let vtol = VtolController::new(&gains, ts)
            .with_wind(&mission.wind_control, &mission.design_airframe);
        let supervisor = Supervisor::new(vtol, fw_gains, ic.actuators);
        let heading = vertical_from_quat(&plant.state.attitude()).phi_v;
        let cap_s = mission.duration_s.unwrap_or(DEFAULT_CAP_S);
        let mut sim = Self {
            phases: mission.phases.clone().into(),
            air: air::Air::new(&mission),
            plant,
            supervisor,
            records: Records::default(),
            substeps,
            ts,
            dt,
            step: 0,
            mode,
            phase: 0,
            phase_start_s: 0.0,
            guidance: Guidance::default(),
            refs: Refs {
                vtol: VtolRefs {
                    p_ned: ic.state.p_ned,
                    vz_ff: 0.0,
                    v_ff_ned: Vector3::zeros(),
                    heading,
                    weathervane: false,
                },
                fw: FwRefs {
                    altitude_m: -ic.state.p_ned.z,
                    airspeed_m_s: crate::mission::CRUISE_M_S,
                    bearing_rad: euler_from_quat(&ic.state.attitude()).yaw,
                },
            },
            pending: Vec::new(),
            events: Vec::new(),
            crash: None,
            outcome: None,
            cap_s,
            manual: false,
            landing: false,
            aligning: None,
            final_emitted: false,
            last_sample_t: 0.0,
            applied: Vec::new(),
            scripted: Default::default(),
            sensing: None,
            faults: (!mission.faults.is_empty()).then(|| {
                Box::new(Faults {
                    log: crate::faults::FaultLog::new(&mission.faults),
                    actuators: crate::faults::ActuatorFaults::new(&mission.faults),
                })
            }),
            actuator_checks: failsafe::actuator_checks(&mission),
            mission,
        };
        if sim.mission.sensors.enabled && sim.mode != Mode::OpenLoop {
            sim.sensing = Some(Box::new(sensing::Sensing::new(&sim.mission, &sim.plant)));
        }
        for inp in &sim.mission.inputs {
            let step = (inp.t / ts).round() as u64;
            sim.scripted.push_back((step, inp.command));
        }
        if level_start {
            let aero = sim.plant.loads().aero;
            sim.refs.fw.airspeed_m_s = aero.airspeed;
            let m = sim.estimate(&sim.truth(&aero));
            sim.supervisor
                .start_level(&sim.mission.design_airframe, ts, &m)
                .map_err(SimError::FixedWingGains)?;
        }
        sim.records.waypoints = WaypointReport::planned(&sim.phases);
        sim.guidance.heading = heading;
        if sim.mode != Mode::OpenLoop {
            sim.start_phase(0);
        }
        Ok(sim)
    }

    /// Simulated time of the current step, counted in steps (not summed):
    /// `step / rate` when the control rate is a whole number of hertz, so
    /// times print as exact decimals.
    pub fn time(&self) -> f64 {
        let rate = 1.0 / self.ts;
        if (rate - rate.round()).abs() < 1e-9 {
            self.step as f64 / rate.round()
        } else {
            self.step as f64 * self.ts
        }
    }
    /// The flight mode now.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// How the run ended, once it has.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }
    /// The run is over and its last sample (e.g. the crash) was emitted.
    pub fn finished(&self) -> bool {
        self.final_emitted
    }
    /// The control period (s).
    pub fn control_period(&self) -> f64 {
        self.ts
    }
    /// The true state as perfect sensors would give it (with its air data
    /// `air`): what samples, metrics and the report use.
    fn truth(&self, air: &AeroState) -> Estimate {
        Estimate::from_truth(&self.plant.state, air, self.plant.on_ground)
    }

    /// What the controllers see: the one place an estimator stands in for
    /// the truth (sensors issue); without sensors, the truth itself.
    fn estimate(&self, truth: &Estimate) -> Estimate {
        self.flying_on().map_or(*truth, |s| s.ctl)
    }

    /// Control steps flown.
    pub fn steps(&self) -> u64 {
        self.step
    }

    fn emit(&mut self, kind: EventKind) {
        let level = kind.default_level();
        self.emit_at(level, kind);
    }

    fn emit_at(&mut self, level: Level, kind: EventKind) {
        let e = Event {
            t: self.time(),
            level,
            kind,
        };
        self.pending.push(e.clone());
        self.events.push(e);
    }

    fn set_mode(&mut self, to: Mode, reason: &str) {
        if to != self.mode {
            let from = self.mode;
            self.mode = to;
            self.emit(EventKind::ModeChange {
                from,
                to,
                reason: reason.to_string(),
            });
        }
    }

    /// Advances one control period.
    pub fn step(&mut self) -> StepOutput {
        while self.scripted.front().is_some_and(|(k, _)| *k <= self.step) {
            let (_, c) = self.scripted.pop_front().expect("checked");
            self.apply(c);
        }
        let t = self.time();
        let active_faults = self.fault_events(t);
        let wind = self.air.update(t, self.ts, &mut self.plant);
        let s = self.plant.state;
        let mut refs_out = References::default();
        let mut flying = Flying::Nothing;
        // The loads now (state and actuators as the step begins): logged
        // with the sample, and the air data the fixed-wing loops measure.
        let loads = self.plant.loads();
        let truth = self.truth(&loads.aero);
        let (q, vertical, euler, v_ned) = (truth.q, truth.vertical, truth.euler, truth.v_ned);
        let live = self.outcome.is_none() && !self.plant.crashed;
        if let (Some(sn), true) = (self.sensing.as_mut(), live) {
            sn.update(t, self.ts, &self.plant, &truth, self.mode);
        }
        // Not armed until the estimator has aligned (a ground start's
        // first levelling period).
        let aligned = self.flying_on().is_none_or(|s| s.sensed.valid);
        let cmd = if !live || !aligned {
            Actuators::default()
        } else if self.mode == Mode::OpenLoop {
            let entry = self
                .mission
                .open_loop
                .iter()
                .rev()
                .find(|e| e.t <= t + 1e-9);
            entry.map_or(Actuators::default(), |e| Actuators {
                delta_r: e.delta_r,
                delta_l: e.delta_l,
                lambda_r: e.lambda_r,
                lambda_l: e.lambda_l,
            })
        } else {
            let mut est = self.estimate(&truth);
            self.guide_or_hold(t, &mut est);
            self.control(t, &truth, &est, &mut refs_out, &mut flying)
        };
        let cmd = self.failsafes(cmd, &truth).clamped(&self.plant.af);
        if let Some(sn) = self.sensing.as_mut() {
            sn.commanded(&cmd);
        }
        let actual = self.plant.actuators.actual;
        let rotor = self.plant.rotor_loads();
        let (thrust_r_body, thrust_l_body) = (rotor.thrust_r_body, rotor.thrust_l_body);
        let weight = self.plant.af.mass_kg * self.plant.af.gravity_m_s2;
        let sample = Sample {
            step: self.step,
            t,
            state: s,
            v_ned,
            euler,
            vertical,
            airspeed: loads.aero.airspeed,
            alpha: loads.aero.alpha,
            beta: loads.aero.beta,
            lift_n: loads.aero.lift_n,
            drag_n: loads.aero.drag_n,
            cmd,
            actual,
            thrust_r_body,
            thrust_l_body,
            thrust_axial_n: rotor.thrust_axial_n,
            refs: refs_out,
            mode: self.mode,
            flying,
            phase: self.phase,
            on_ground: self.plant.on_ground,
            load_factor: (loads.force_body
                - q.inverse_transform_vector(&Vector3::new(0.0, 0.0, weight)))
            .norm()
                / weight,
            sensed: self.sensing.as_ref().map(|s| Box::new(s.sensed)),
            wind,
            faults: active_faults,
        };
        if self.outcome.is_none() && t >= self.cap_s - 1e-9 {
            if self.mode == Mode::OpenLoop {
                self.outcome = Some(Outcome::Completed);
            } else {
                self.close_phase(false);
                self.outcome = Some(Outcome::TimedOut);
                self.emit_at(
                    Level::Warning,
                    EventKind::Info {
                        message: format!("duration cap of {} s reached", self.cap_s),
                    },
                );
            }
        }
        self.last_sample_t = t;
        self.record_transition(&sample);
        self.records
            .envelope
            .add(&sample, self.plant.af.stall_speed_m_s());
        if self.outcome.is_some() {
            self.final_emitted = true;
        } else {
            // The controller's command as the faulty actuators deliver it.
            let plant_cmd = match self.faults.as_mut() {
                Some(f) if !f.actuators.is_empty() => {
                    f.actuators.apply(t, &cmd, &self.plant.actuators.actual)
                }
                _ => cmd,
            };
            self.integrate(&plant_cmd);
        }
        self.step += 1;
        StepOutput {
            sample,
            events: std::mem::take(&mut self.pending),
        }
    }

    fn integrate(&mut self, cmd: &Actuators) {
        let mut left = self.substeps;
        let t0 = self.time();
        while left > 0 {
            let (done, ev) = if self.sensing.is_some() {
                self.step_sensed(cmd, t0, left)
            } else {
                self.plant.step_many(cmd, self.dt, left)
            };
            left -= done;
            if let Some(ev) = ev {
                if self.ground_event(ev) {
                    return;
                }
            }
            if !self.plant.state.is_finite() {
                self.crash("the state became non-finite (numerical blow-up)".into());
                return;
            }
        }
    }

    /// The faults that began or cleared at `t_s` on the event log; the
    /// kinds active now.
    fn fault_events(&mut self, t_s: f64) -> crate::faults::FaultSet {
        let Some(f) = self.faults.as_mut() else {
            return Default::default();
        };
        let (changes, set) = f.log.update(t_s);
        for (fault, began) in changes {
            self.emit(EventKind::Fault {
                fault,
                cleared: !began,
            });
        }
        set
    }

    /// Runs to the end with no sink; returns every sample (for tests).
    pub fn run_collect(&mut self) -> Vec<Sample> {
        let mut out = Vec::new();
        while !self.finished() {
            out.push(self.step().sample);
        }
        out
    }
}
