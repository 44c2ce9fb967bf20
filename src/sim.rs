//! The simulation: plant and controllers stepped together, the flight-mode
//! state machine, phase guidance and the performance bookkeeping.
//!
//! `Simulation::step` advances one control period (the PIDs run at Ts, the
//! plant integrates `Ts / dt` RK4 steps with the command held) and returns
//! the sample taken at the start of the period with the events of the
//! period. It does no I/O: threads and sinks live in the binary.

use crate::dynamics::{GroundEvent, Plant};
use crate::frames::{euler_from_quat, vertical_from_quat, wrap_pi};
use crate::metrics::{Quantity, Tracker, VariableMetrics};
use crate::mission::{GainSet, Mission, Phase, PhaseKind, Waypoint};
use crate::mixer::mix;
use crate::params::Airframe;
use crate::rotors::{thrust_vectors_body, Actuators};
use crate::telemetry::{Event, EventKind, Mode, References, Sample};
use crate::vtol::{VtolController, VtolGains, VtolMeasurement, VtolRefs};
use nalgebra::Vector3;
use serde::Serialize;

/// Flight-time cap (s) when a mission gives no `duration`.
pub const DEFAULT_CAP_S: f64 = 3600.0;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every phase done (every waypoint reached).
    Completed,
    Crashed,
    /// The duration cap or a phase timeout was reached first.
    TimedOut,
    /// Stopped by the user (Ctrl-C, quit key) before the end.
    Stopped,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Crashed => "crashed",
            Outcome::TimedOut => "timed_out",
            Outcome::Stopped => "stopped",
        }
    }
}

/// A live setpoint change (keyboard, or a recorded script's `[[inputs]]`).
/// Applied at a control-step boundary, so a recorded session replays
/// exactly. Any nudge hands the aircraft to the user: the mission's phase
/// guidance is suspended and the nudged setpoint is held.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "command", rename_all = "snake_case")]
pub enum SetpointCommand {
    /// Move the VTOL position setpoint (m).
    Move { north_m: f64, east_m: f64, up_m: f64 },
    /// Turn the hover heading (deg), or the bearing in fixed wing.
    Turn { delta_deg: f64 },
    /// Change the fixed-wing altitude setpoint (m).
    Altitude { delta_m: f64 },
    /// Change the fixed-wing airspeed setpoint (m/s).
    Airspeed { delta_m_s: f64 },
    /// Start the transition to fixed wing.
    Transition,
    /// Start the back-transition to hover.
    BackTransition,
    /// Descend and land where the aircraft is.
    Land,
}

impl SetpointCommand {
    pub fn describe(&self) -> String {
        match self {
            SetpointCommand::Move { north_m, east_m, up_m } => format!("move N {north_m:+} m, E {east_m:+} m, up {up_m:+} m"),
            SetpointCommand::Turn { delta_deg } => format!("turn {delta_deg:+}°"),
            SetpointCommand::Altitude { delta_m } => format!("altitude {delta_m:+} m"),
            SetpointCommand::Airspeed { delta_m_s } => format!("airspeed {delta_m_s:+} m/s"),
            SetpointCommand::Transition => "transition to fixed wing".into(),
            SetpointCommand::BackTransition => "back-transition to hover".into(),
            SetpointCommand::Land => "land".into(),
        }
    }
}

/// Trim (α, actuators) of level flight at `airspeed` m/s.
pub fn level_trim_for(_af: &Airframe, _airspeed: f64) -> Result<(f64, Actuators), String> {
    Err("level-flight initial conditions need the trim solver".into())
}

/// Resolves the VTOL gains of a mission: the named set, then overrides.
pub fn vtol_gains(m: &Mission) -> Result<VtolGains, String> {
    let base = match m.gains {
        GainSet::Tuned => VtolGains::tuned(&m.airframe),
        GainSet::Published => VtolGains::published(&m.airframe),
    };
    let gains = match &m.vtol_overrides {
        None => base,
        Some(over) => {
            let mut table = toml::Table::try_from(&base).map_err(|e| e.to_string())?;
            for (loop_name, v) in over {
                let Some(toml::Value::Table(dst)) = table.get_mut(loop_name) else {
                    let known: Vec<&str> = ["theta_v", "rate_p", "psi_v", "vz", "x", "y", "z", "heading"].to_vec();
                    return Err(format!(
                        "controller.vtol: unknown loop `{loop_name}`{}",
                        crate::mission::suggest(loop_name, &known)
                    ));
                };
                let toml::Value::Table(src) = v else {
                    return Err(format!("controller.vtol.{loop_name} must be a table of gains"));
                };
                for (k, val) in src {
                    let val = match val {
                        toml::Value::Integer(i) => toml::Value::Float(*i as f64),
                        o => o.clone(),
                    };
                    dst.insert(k.clone(), val);
                }
            }
            toml::Value::Table(table)
                .try_into::<VtolGains>()
                .map_err(|e| format!("controller.vtol: {}", e.message().trim()))?
        }
    };
    gains.validate()?;
    Ok(gains)
}

/// Figures of one flown phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseReport {
    pub name: String,
    pub kind: PhaseKind,
    pub start_s: f64,
    pub end_s: f64,
    pub completed: bool,
    pub variables: Vec<VariableMetrics>,
}

/// One waypoint's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaypointReport {
    pub phase: usize,
    pub index: usize,
    pub position_ned: [f64; 3],
    /// When it was reached (s), `None` if never.
    pub reached_s: Option<f64>,
    /// Closest approach (m).
    pub miss_distance_m: f64,
}

/// The run's report (`--report`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub mission: String,
    pub source: String,
    pub gains: &'static str,
    pub seed: u64,
    pub outcome: Outcome,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub control_steps: u64,
    pub phases: Vec<PhaseReport>,
    pub waypoints: Vec<WaypointReport>,
    pub touchdowns: Vec<f64>,
    pub crash: Option<String>,
    pub events: Vec<Event>,
}

/// Guidance memory of the phase being flown.
#[derive(Debug, Clone, Default)]
struct Guidance {
    /// Moving reference (m, NED).
    carrot: Vector3<f64>,
    waypoint: usize,
    inside_since: Option<f64>,
    closest: f64,
    heading: f64,
}

/// The simulation of one mission.
pub struct Simulation {
    pub mission: Mission,
    pub plant: Plant,
    vtol: VtolController,
    substeps: u32,
    ts: f64,
    dt: f64,
    step: u64,
    mode: Mode,
    phase: usize,
    phase_start_s: f64,
    guidance: Guidance,
    refs: VtolRefs,
    pending: Vec<Event>,
    events: Vec<Event>,
    trackers: Vec<Tracker>,
    phase_reports: Vec<PhaseReport>,
    waypoints: Vec<WaypointReport>,
    touchdowns: Vec<f64>,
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
}

/// One step's output.
#[derive(Debug, Clone)]
pub struct StepOutput {
    pub sample: Sample,
    pub events: Vec<Event>,
}

impl Simulation {
    pub fn new(mission: Mission) -> Result<Self, String> {
        let substeps = mission.timing.substeps()?;
        let ts = mission.timing.control_period_s;
        let dt = ts / substeps as f64;
        let gains = vtol_gains(&mission)?;
        let ic = mission.initial.clone();
        for p in &mission.phases {
            if matches!(p.kind, PhaseKind::Transition | PhaseKind::FixedWing | PhaseKind::BackTransition) {
                return Err(format!("phase `{}`: {} flight is not available in this build", p.name, p.kind.name()));
            }
        }
        let mut plant = Plant::new(mission.airframe.clone(), ic.state, ic.on_ground, ic.actuators);
        plant.wind_ned = mission.wind_ned;
        let mode = if !mission.open_loop.is_empty() {
            Mode::OpenLoop
        } else if ic.on_ground {
            Mode::Ground
        } else {
            Mode::Vtol
        };
        let mut vtol = VtolController::new(&gains, ts);
        vtol.preload_collective(0.5 * (ic.actuators.delta_r + ic.actuators.delta_l));
        let heading = vertical_from_quat(&plant.state.attitude()).phi_v;
        let cap_s = mission.duration_s.unwrap_or(DEFAULT_CAP_S);
        let mut sim = Self {
            plant,
            vtol,
            substeps,
            ts,
            dt,
            step: 0,
            mode,
            phase: 0,
            phase_start_s: 0.0,
            guidance: Guidance::default(),
            refs: VtolRefs { p_ned: ic.state.p_ned, vz_ff: 0.0, heading },
            pending: Vec::new(),
            events: Vec::new(),
            trackers: Vec::new(),
            phase_reports: Vec::new(),
            waypoints: Vec::new(),
            touchdowns: Vec::new(),
            crash: None,
            outcome: None,
            cap_s,
            manual: false,
            landing: false,
            final_emitted: false,
            last_sample_t: 0.0,
            applied: Vec::new(),
            scripted: Default::default(),
            mission,
        };
        for inp in &sim.mission.inputs {
            let step = (inp.t / ts).round() as u64;
            sim.scripted.push_back((step, inp.command));
        }
        for (pi, p) in sim.mission.phases.iter().enumerate() {
            if let Phase::Vtol { waypoints, .. } = &p.phase {
                for (i, w) in waypoints.iter().enumerate() {
                    sim.waypoints.push(WaypointReport {
                        phase: pi,
                        index: i,
                        position_ned: [w.p_ned.x, w.p_ned.y, w.p_ned.z],
                        reached_s: None,
                        miss_distance_m: f64::INFINITY,
                    });
                }
            }
        }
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
    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }
    /// The run is over and its last sample (e.g. the crash) was emitted.
    pub fn finished(&self) -> bool {
        self.final_emitted
    }
    pub fn control_period(&self) -> f64 {
        self.ts
    }
    pub fn steps(&self) -> u64 {
        self.step
    }

    fn emit(&mut self, kind: EventKind) {
        let e = Event { t: self.time(), kind };
        self.pending.push(e.clone());
        self.events.push(e);
    }

    fn set_mode(&mut self, to: Mode, reason: &str) {
        if to != self.mode {
            let from = self.mode;
            self.mode = to;
            self.emit(EventKind::ModeChange { from, to, reason: reason.to_string() });
        }
    }

    fn start_phase(&mut self, index: usize) {
        self.close_phase(true);
        self.phase = index;
        self.phase_start_s = self.time();
        let Some(p) = self.mission.phases.get(index) else {
            self.outcome = Some(Outcome::Completed);
            self.emit(EventKind::Info { message: "mission completed".into() });
            return;
        };
        let (name, kind) = (p.name.clone(), p.kind);
        self.emit(EventKind::PhaseStart { index, name });
        let pos = self.plant.state.p_ned;
        self.guidance = Guidance {
            carrot: self.refs.p_ned,
            waypoint: 0,
            inside_since: None,
            closest: f64::INFINITY,
            heading: self.guidance.heading,
        };
        if kind == PhaseKind::Takeoff {
            self.guidance.carrot = pos;
        }
        let ts = self.ts;
        self.trackers = vec![
            Tracker::new("x", Quantity::Position, ts),
            Tracker::new("y", Quantity::Position, ts),
            Tracker::new("altitude", Quantity::Position, ts),
            Tracker::regulation("theta_v", Quantity::Angle, ts),
            Tracker::regulation("psi_v", Quantity::Angle, ts),
            Tracker::new("heading", Quantity::Angle, ts),
        ];
        if !self.plant.on_ground && matches!(self.mode, Mode::Ground | Mode::Takeoff) && kind != PhaseKind::Takeoff {
            self.set_mode(Mode::Vtol, "take-off complete");
        }
    }

    fn close_phase(&mut self, completed: bool) {
        if self.trackers.is_empty() {
            return;
        }
        let Some(p) = self.mission.phases.get(self.phase) else { return };
        let units = ["m", "m", "m", "rad", "rad", "rad"];
        let variables = std::mem::take(&mut self.trackers).into_iter().zip(units).map(|(t, u)| t.finish(u)).collect();
        self.phase_reports.push(PhaseReport {
            name: p.name.clone(),
            kind: p.kind,
            start_s: self.phase_start_s,
            end_s: self.time(),
            completed,
            variables,
        });
    }

    /// Applies a live setpoint change from the next control step on.
    pub fn apply(&mut self, cmd: SetpointCommand) {
        if self.outcome.is_some() || self.mode == Mode::OpenLoop {
            return;
        }
        self.applied.push((self.step, cmd));
        if !self.manual {
            self.manual = true;
            self.emit(EventKind::Info { message: "user control: mission guidance suspended".into() });
        }
        match cmd {
            SetpointCommand::Move { north_m, east_m, up_m } => {
                self.refs.p_ned += Vector3::new(north_m, east_m, -up_m);
                self.refs.p_ned.z = self.refs.p_ned.z.min(0.0);
            }
            SetpointCommand::Turn { delta_deg } => {
                self.refs.heading = wrap_pi(self.refs.heading + delta_deg.to_radians());
                self.guidance.heading = self.refs.heading;
            }
            SetpointCommand::Altitude { delta_m } => {
                self.refs.p_ned.z = (self.refs.p_ned.z - delta_m).min(0.0);
            }
            SetpointCommand::Airspeed { .. } | SetpointCommand::Transition | SetpointCommand::BackTransition => {
                self.emit(EventKind::Info { message: format!("`{}` needs fixed-wing flight (not available)", cmd.describe()) });
            }
            SetpointCommand::Land => {
                self.guidance.carrot = self.refs.p_ned;
                self.phase_start_s = self.time();
                self.manual = false;
                self.landing = true;
                self.set_mode(Mode::Landing, "land command");
            }
        }
        let d = cmd.describe();
        self.emit(EventKind::SetpointChange { description: d });
    }

    /// Commands applied so far, with the time they took effect (s).
    pub fn applied_inputs(&self) -> Vec<(f64, SetpointCommand)> {
        self.applied.iter().map(|(k, c)| (*k as f64 * self.ts, *c)).collect()
    }

    /// Advances one control period.
    pub fn step(&mut self) -> StepOutput {
        while self.scripted.front().is_some_and(|(k, _)| *k <= self.step) {
            let (_, c) = self.scripted.pop_front().expect("checked");
            self.apply(c);
        }
        let t = self.time();
        let s = self.plant.state;
        let q = s.attitude();
        let vertical = vertical_from_quat(&q);
        let v_ned = q * s.v_body;
        let mut refs_out = References::default();
        let cmd = if self.outcome.is_some() || self.plant.crashed {
            Actuators::default()
        } else if self.mode == Mode::OpenLoop {
            let entry = self.mission.open_loop.iter().rev().find(|e| e.t <= t + 1e-9);
            entry.map_or(Actuators::default(), |e| Actuators {
                delta_r: e.delta_r,
                delta_l: e.delta_l,
                lambda_r: e.lambda_r,
                lambda_l: e.lambda_l,
            })
        } else {
            self.guide(t, &v_ned);
            let m = VtolMeasurement { p_ned: s.p_ned, v_ned, vertical, w_body: s.w_body };
            let out = self.vtol.update(&self.refs, &m);
            refs_out.p_ned = self.refs.p_ned;
            refs_out.vz = Some(out.vz_ref);
            refs_out.heading = Some(self.refs.heading);
            refs_out.theta_v = Some(out.theta_v_ref);
            refs_out.psi_v = Some(out.psi_v_ref);
            refs_out.rate_p = Some(out.p_ref);
            let errs = [
                (self.refs.p_ned.x, s.p_ned.x),
                (self.refs.p_ned.y, s.p_ned.y),
                (-self.refs.p_ned.z, -s.p_ned.z),
                (out.theta_v_ref, vertical.theta_v),
                (out.psi_v_ref, vertical.psi_v),
                (self.refs.heading, self.refs.heading - wrap_pi(self.refs.heading - vertical.phi_v)),
            ];
            for (tr, (r, y)) in self.trackers.iter_mut().zip(errs) {
                tr.add(t, r, y);
            }
            if self.mode == Mode::Ground && self.plant.on_ground {
                // Idle on the ground until a take-off phase spools up.
                if self.mission.phases.get(self.phase).map(|p| p.kind) == Some(PhaseKind::Takeoff) {
                    mix(&out.u)
                } else {
                    Actuators::default()
                }
            } else {
                mix(&out.u)
            }
        };
        let cmd = cmd.clamped(&self.plant.af);
        let loads = self.plant.loads();
        let actual = self.plant.actuators.actual;
        let (thrust_r_body, thrust_l_body) = thrust_vectors_body(&self.plant.af, &actual);
        let weight = self.plant.af.mass_kg * self.plant.af.gravity_m_s2;
        let sample = Sample {
            step: self.step,
            t,
            state: s,
            v_ned,
            euler: euler_from_quat(&q),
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
            refs: refs_out,
            mode: self.mode,
            phase: self.phase,
            on_ground: self.plant.on_ground,
            load_factor: (loads.force_body - q.inverse_transform_vector(&Vector3::new(0.0, 0.0, weight))).norm() / weight,
        };
        if self.outcome.is_none() && t >= self.cap_s - 1e-9 {
            if self.mode == Mode::OpenLoop {
                self.outcome = Some(Outcome::Completed);
            } else {
                self.close_phase(false);
                self.outcome = Some(Outcome::TimedOut);
                self.emit(EventKind::Info { message: format!("duration cap of {} s reached", self.cap_s) });
            }
        }
        self.last_sample_t = t;
        if self.outcome.is_some() {
            self.final_emitted = true;
        } else {
            self.integrate(&cmd);
        }
        self.step += 1;
        StepOutput { sample, events: std::mem::take(&mut self.pending) }
    }

    fn integrate(&mut self, cmd: &Actuators) {
        for _ in 0..self.substeps {
            let ev = self.plant.step(cmd, self.dt);
            match ev {
                Some(GroundEvent::LiftOff) => {
                    self.emit(EventKind::LiftOff);
                    if self.mode == Mode::Ground {
                        self.set_mode(Mode::Takeoff, "thrust exceeds weight");
                    }
                }
                Some(GroundEvent::Touchdown { speed_m_s, tilt_rad }) => {
                    self.touchdowns.push(speed_m_s);
                    self.emit(EventKind::Touchdown { speed_m_s, tilt_deg: tilt_rad.to_degrees() });
                    if self.mode != Mode::OpenLoop {
                        self.set_mode(Mode::Ground, "touchdown");
                    }
                }
                Some(GroundEvent::Crash { speed_m_s, tilt_rad }) => {
                    let reason = format!(
                        "ground contact at {speed_m_s:.2} m/s down, nose {:.1}° from vertical (limits {} m/s, {}°)",
                        tilt_rad.to_degrees(),
                        self.plant.af.crash_speed_m_s,
                        self.plant.af.crash_tilt_deg
                    );
                    self.crash(reason);
                    return;
                }
                None => {}
            }
            if !self.plant.state.is_finite() {
                self.crash("the state became non-finite (numerical blow-up)".into());
                return;
            }
        }
    }

    fn crash(&mut self, reason: String) {
        self.plant.crashed = true;
        self.crash = Some(reason.clone());
        self.emit(EventKind::Crash { reason });
        self.set_mode(Mode::Crashed, "crash");
        self.close_phase(false);
        self.outcome = Some(Outcome::Crashed);
    }

    /// Phase guidance: updates `self.refs` and moves through the phases.
    fn guide(&mut self, t: f64, v_ned: &Vector3<f64>) {
        if self.landing {
            let tp = t - self.phase_start_s;
            let rate = 0.8;
            self.refs.vz_ff = rate;
            self.refs.p_ned.z = (self.guidance.carrot.z + rate * tp).min(1.0);
            if self.plant.on_ground {
                self.landing = false;
                self.outcome = Some(Outcome::Completed);
                self.emit(EventKind::Info { message: "landed".into() });
            }
            return;
        }
        if self.manual {
            self.refs.vz_ff = 0.0;
            return;
        }
        let Some(p) = self.mission.phases.get(self.phase).cloned() else { return };
        let tp = t - self.phase_start_s;
        if let Some(limit) = p.timeout_s {
            if tp > limit {
                self.emit(EventKind::Info { message: format!("phase `{}` timed out after {limit} s", p.name) });
                self.close_phase(false);
                self.outcome = Some(Outcome::TimedOut);
                return;
            }
        }
        let pos = self.plant.state.p_ned;
        self.refs.vz_ff = 0.0;
        match &p.phase {
            Phase::Takeoff { altitude_m, climb_rate_m_s } => {
                let target = -altitude_m;
                let start = self.guidance.carrot.z;
                let z_ref = (start - climb_rate_m_s * tp).max(target);
                self.refs.p_ned = Vector3::new(self.guidance.carrot.x, self.guidance.carrot.y, z_ref);
                if z_ref > target {
                    self.refs.vz_ff = -climb_rate_m_s;
                }
                self.refs.heading = self.guidance.heading;
                if z_ref <= target && (pos.z - target).abs() < 0.3 && v_ned.z.abs() < 0.3 {
                    self.set_mode(Mode::Vtol, "take-off altitude reached");
                    self.start_phase(self.phase + 1);
                }
            }
            Phase::Setpoints { duration_s, steps } => {
                for s in steps.iter().filter(|s| s.t_s <= tp + 1e-9) {
                    if let Some(pn) = s.position_ned {
                        self.refs.p_ned = Vector3::from(pn);
                    }
                    if let Some(h) = s.heading_deg {
                        self.refs.heading = h.to_radians();
                    }
                }
                if tp >= duration_s - 1e-9 {
                    self.start_phase(self.phase + 1);
                }
            }
            Phase::Vtol { waypoints, speed_m_s } => self.fly_waypoints(t, waypoints, *speed_m_s),
            Phase::Land { climb_rate_m_s } => {
                self.refs.vz_ff = *climb_rate_m_s;
                let z_ref = (self.guidance.carrot.z + climb_rate_m_s * tp).min(1.0);
                self.refs.p_ned = Vector3::new(self.guidance.carrot.x, self.guidance.carrot.y, z_ref);
                if self.plant.on_ground {
                    self.start_phase(self.phase + 1);
                }
            }
            Phase::Transition { .. } | Phase::FixedWing { .. } | Phase::BackTransition => {}
        }
    }

    fn fly_waypoints(&mut self, t: f64, waypoints: &[Waypoint], speed: f64) {
        let Some(w) = waypoints.get(self.guidance.waypoint).copied() else {
            self.start_phase(self.phase + 1);
            return;
        };
        let pos = self.plant.state.p_ned;
        // The reference moves toward the waypoint at the leg speed.
        let to_go = w.p_ned - self.guidance.carrot;
        let stepv = speed * self.ts;
        self.guidance.carrot = if to_go.norm() <= stepv { w.p_ned } else { self.guidance.carrot + to_go.normalize() * stepv };
        self.refs.p_ned = self.guidance.carrot;
        if let Some(h) = w.heading {
            self.refs.heading = h;
            self.guidance.heading = h;
        }
        let d = (pos - w.p_ned).norm();
        self.guidance.closest = self.guidance.closest.min(d);
        let phase = self.phase;
        let idx = self.guidance.waypoint;
        if let Some(r) = self.waypoints.iter_mut().find(|r| r.phase == phase && r.index == idx) {
            r.miss_distance_m = r.miss_distance_m.min(d);
        }
        if d <= w.acceptance_radius_m && self.guidance.carrot == w.p_ned {
            let since = *self.guidance.inside_since.get_or_insert(t);
            if t - since >= w.hold_s - 1e-9 {
                let miss = self.guidance.closest;
                if let Some(r) = self.waypoints.iter_mut().find(|r| r.phase == phase && r.index == idx) {
                    r.reached_s = Some(t);
                }
                self.emit(EventKind::WaypointReached { phase, index: idx, miss_distance_m: miss });
                self.guidance.waypoint += 1;
                self.guidance.inside_since = None;
                self.guidance.closest = f64::INFINITY;
                if self.guidance.waypoint >= waypoints.len() {
                    self.start_phase(self.phase + 1);
                }
            }
        } else {
            self.guidance.inside_since = None;
        }
    }

    /// Ends the run early (user stop), closing the phase being flown.
    pub fn stop(&mut self) {
        if self.outcome.is_none() {
            self.close_phase(false);
            self.outcome = Some(Outcome::Stopped);
            self.emit(EventKind::Info { message: "stopped by the user".into() });
        }
    }

    /// The report so far.
    pub fn report(&self, wall_time_s: f64) -> Report {
        let mut phases = self.phase_reports.clone();
        // A phase still being flown is reported as not completed.
        if !self.trackers.is_empty() {
            if let Some(p) = self.mission.phases.get(self.phase) {
                let units = ["m", "m", "m", "rad", "rad", "rad"];
                phases.push(PhaseReport {
                    name: p.name.clone(),
                    kind: p.kind,
                    start_s: self.phase_start_s,
                    end_s: self.time(),
                    completed: false,
                    variables: self.trackers.iter().cloned().zip(units).map(|(t, u)| t.finish(u)).collect(),
                });
            }
        }
        let mut outcome = self.outcome.unwrap_or(Outcome::Stopped);
        if outcome == Outcome::Completed && self.waypoints.iter().any(|w| w.reached_s.is_none()) {
            outcome = Outcome::TimedOut;
        }
        Report {
            mission: self.mission.name.clone(),
            source: self.mission.source.clone(),
            gains: self.mission.gains.name(),
            seed: self.mission.seed,
            outcome,
            sim_time_s: self.last_sample_t,
            wall_time_s,
            control_steps: self.step,
            phases,
            waypoints: self.waypoints.clone(),
            touchdowns: self.touchdowns.clone(),
            crash: self.crash.clone(),
            events: self.events.clone(),
        }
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

impl Report {
    /// A short human-readable summary, like the paper's Tables 3-4.
    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "mission `{}` ({} gains): {}", self.mission, self.gains, self.outcome.name());
        let _ = writeln!(
            s,
            "  {:.2} s simulated in {:.3} s wall ({:.0}× real time)",
            self.sim_time_s,
            self.wall_time_s,
            self.sim_time_s / self.wall_time_s.max(1e-9)
        );
        if let Some(c) = &self.crash {
            let _ = writeln!(s, "  crash: {c}");
        }
        for p in &self.phases {
            let _ = writeln!(
                s,
                "  phase `{}` ({}) {:.2}–{:.2} s{}",
                p.name,
                p.kind.name(),
                p.start_s,
                p.end_s,
                if p.completed { "" } else { "  [not completed]" }
            );
            let _ = writeln!(s, "    {:<10} {:>12} {:>12} {:>12} {:>10}", "variable", "ISE", "settling s", "max |e|", "overshoot");
            for v in &p.variables {
                let settle = v.settling_time_s.map_or("—".to_string(), |t| format!("{t:.2}"));
                let _ = writeln!(
                    s,
                    "    {:<10} {:>12.4} {:>12} {:>9.4} {:<3} {:>8.1} %",
                    v.name, v.ise, settle, v.max_abs_error, v.unit, v.overshoot
                );
            }
        }
        if !self.waypoints.is_empty() {
            let _ = writeln!(s, "  waypoints:");
            for w in &self.waypoints {
                let when = w.reached_s.map_or("not reached".to_string(), |t| format!("reached at {t:.2} s"));
                let _ = writeln!(
                    s,
                    "    phase {} #{} ({:.1}, {:.1}, {:.1}) {when}, miss {:.2} m",
                    w.phase, w.index, w.position_ned[0], w.position_ned[1], w.position_ned[2], w.miss_distance_m
                );
            }
        }
        s
    }
}
