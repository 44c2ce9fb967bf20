//! The run's report (`--report` JSON) and its human-readable summary,
//! with the figures it gathers while the mission flies: each phase's
//! flight envelope (how close the flight came to the edges a
//! flight-control engineer watches: angle of attack, load factor, the
//! airspeed margin over the stall) and each transition's and
//! back-transition's figures, recorded from the true state of every
//! sample while one is flown.

use super::tracking::Var;
use super::{EstimationErrors, Simulation};
use crate::metrics::{Tracker, VariableMetrics};
use crate::mission::{Phase, PhaseKind, PlannedPhase};
use crate::setpoint::SetpointCommand;
use crate::telemetry::{Event, Mode, Sample};
use nalgebra::Vector3;
use serde::Serialize;
/// Figures of one flown phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseReport {
    /// Phase name.
    pub name: String,
    /// Phase kind.
    pub kind: PhaseKind,
    /// When it started (s).
    pub start_s: f64,
    /// When it ended (s).
    pub end_s: f64,
    /// It completed (not timed out, crashed or stopped).
    pub completed: bool,
    /// The metrics of its tracked variables.
    pub variables: Vec<VariableMetrics>,
    /// Peak α, peak load factor and stall margin over the phase.
    pub envelope: Envelope,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every phase done (every waypoint reached).
    Completed,
    /// Crashed (ground contact too hard, or a numerical blow-up).
    Crashed,
    /// The duration cap or a phase timeout was reached first.
    TimedOut,
    /// Stopped by the user (Ctrl-C, quit key) before the end.
    Stopped,
}

impl Outcome {
    /// The outcome's name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Crashed => "crashed",
            Outcome::TimedOut => "timed_out",
            Outcome::Stopped => "stopped",
        }
    }
}

/// One waypoint's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaypointReport {
    /// Index of the phase.
    pub phase: usize,
    /// Index of the waypoint in its phase.
    pub index: usize,
    /// Position (m, NED).
    pub position_ned: [f64; 3],
    /// When it was reached (s), `None` if never.
    pub reached_s: Option<f64>,
    /// Closest approach (m).
    pub miss_distance_m: f64,
    /// Fixed wing: time from the previous waypoint (or the transition's end)
    /// until the course is within 5° of this leg's bearing (s).
    pub turn_s: Option<f64>,
}

impl WaypointReport {
    /// The waypoints of `phases`, none reached yet.
    pub(super) fn planned(phases: &[PlannedPhase]) -> Vec<Self> {
        let mut out = Vec::new();
        for (pi, p) in phases.iter().enumerate() {
            if let Phase::Vtol { waypoints, .. } | Phase::FixedWing { waypoints, .. } = &p.phase {
                for (i, w) in waypoints.iter().enumerate() {
                    out.push(WaypointReport {
                        phase: pi,
                        index: i,
                        position_ned: [w.p_ned.x, w.p_ned.y, w.p_ned.z],
                        reached_s: None,
                        miss_distance_m: f64::INFINITY,
                        turn_s: None,
                    });
                }
            }
        }
        out
    }
}

/// The report's figures, gathered while the mission flies.
#[derive(Default)]
pub(super) struct Records {
    /// Envelope figures of the phase being flown.
    pub(super) envelope: Envelope,
    /// The metrics of the phase being flown, and the variables they track.
    pub(super) trackers: Vec<Tracker>,
    pub(super) var_trackers: Vec<Var>,
    pub(super) phase_reports: Vec<PhaseReport>,
    pub(super) waypoints: Vec<WaypointReport>,
    /// Vertical speed at each touch-down (m/s).
    pub(super) touchdowns: Vec<f64>,
    /// The transition being flown, and those flown.
    pub(super) transition: Option<TransitionRecorder>,
    pub(super) transitions: Vec<TransitionReport>,
    /// The fixed-wing turn being timed: (start t, leg bearing, waypoint
    /// report index).
    pub(super) turn: Option<(f64, f64, usize)>,
}

/// The run's report (`--report`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Mission name.
    pub mission: String,
    /// Where the mission was read from.
    pub source: String,
    /// Which gain set flew (`tuned`, `published`).
    pub gains: &'static str,
    /// The aircraft flown, every field.
    pub airframe: crate::params::Airframe,
    /// The airframe the autopilot was designed on (its gains, trims and
    /// models), every field: `airframe` unless the mission or campaign
    /// separates them.
    pub design_airframe: crate::params::Airframe,
    /// The seed of the seeded models.
    pub seed: u64,
    /// How the run ended.
    pub outcome: Outcome,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time (s).
    pub wall_time_s: f64,
    /// Control steps flown.
    pub control_steps: u64,
    /// Per phase.
    pub phases: Vec<PhaseReport>,
    /// Per waypoint.
    pub waypoints: Vec<WaypointReport>,
    /// Vertical speed at each touch-down (m/s).
    pub touchdowns: Vec<f64>,
    /// Per transition and back-transition.
    pub transitions: Vec<TransitionReport>,
    /// Why it crashed.
    pub crash: Option<String>,
    /// Every event.
    pub events: Vec<Event>,
    /// Every setpoint change applied (live or scripted, ignored ones too),
    /// with the time it took effect (s): what `--record-script` replays.
    pub inputs: Vec<(f64, SetpointCommand)>,
    /// Flying on sensors: estimate − truth per flight mode (`None` with
    /// sensors off).
    pub estimation: Option<Vec<EstimationErrors>>,
}

impl Simulation {
    /// The report so far.
    pub fn report(&self, wall_time_s: f64) -> Report {
        let mut phases = self.records.phase_reports.clone();
        // A phase still being flown is reported as not completed.
        if !self.records.trackers.is_empty() {
            if let Some(p) = self.phases.get(self.phase) {
                let units: Vec<&'static str> =
                    self.records.var_trackers.iter().map(|v| v.unit()).collect();
                phases.push(PhaseReport {
                    name: p.name.clone(),
                    kind: p.kind,
                    start_s: self.phase_start_s,
                    end_s: self.time(),
                    completed: false,
                    variables: self
                        .records
                        .trackers
                        .iter()
                        .cloned()
                        .zip(units)
                        .map(|(t, u)| t.finish(u))
                        .collect(),
                    envelope: self.records.envelope,
                });
            }
        }
        let mut outcome = self.outcome.unwrap_or(Outcome::Stopped);
        if outcome == Outcome::Completed
            && self.records.waypoints.iter().any(|w| w.reached_s.is_none())
        {
            outcome = Outcome::TimedOut;
        }
        Report {
            mission: self.mission.name.clone(),
            source: self.mission.source.clone(),
            gains: self.mission.gains.set.name(),
            airframe: self.mission.airframe.clone(),
            design_airframe: self.mission.design_airframe.clone(),
            seed: self.mission.seed,
            outcome,
            sim_time_s: self.last_sample_t,
            wall_time_s,
            control_steps: self.step,
            phases,
            waypoints: self.records.waypoints.clone(),
            touchdowns: self.records.touchdowns.clone(),
            transitions: self.all_transitions(),
            crash: self.crash.clone(),
            events: self.events.clone(),
            inputs: self.applied_inputs(),
            estimation: self.sensing.as_ref().map(|s| s.report()),
        }
    }
}

impl Report {
    /// A short human-readable summary, like the paper's Tables 3-4.
    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "mission `{}` ({} gains): {}",
            self.mission,
            self.gains,
            self.outcome.name()
        );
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
            let _ = writeln!(
                s,
                "    {:<10} {:>12} {:>12} {:>12} {:>10}",
                "variable", "ISE", "settling s", "max |e|", "overshoot"
            );
            let _ = writeln!(s, "    {}", p.envelope.describe());
            for v in &p.variables {
                let settle = v
                    .settling_time_s
                    .map_or("—".to_string(), |t| format!("{t:.2}"));
                let _ = writeln!(
                    s,
                    "    {:<10} {:>12.4} {:>12} {:>9.4} {:<3} {:>8.1} %",
                    v.name, v.ise, settle, v.max_abs_error, v.unit, v.overshoot
                );
            }
        }
        for t in &self.transitions {
            let goal = if t.strategy == "back_transition" {
                "hover"
            } else {
                "level flight"
            };
            let done = match (t.completed_s, t.duration_s) {
                (Some(at), Some(d)) => format!("{goal} at {at:.2} s after {d:.2} s"),
                _ => format!("NEVER reached {goal}"),
            };
            let _ = writeln!(
                s,
                "  transition ({}, reversal {} s): {done}; altitude lost {:.2} m, lateral {:.2} m, peak α {:.1}°, peak load factor {:.2}",
                t.strategy, t.reversal_time_s, t.altitude_loss_m, t.lateral_deviation_m, t.peak_alpha_deg, t.peak_load_factor
            );
        }
        if let Some(rows) = &self.estimation {
            s.push_str(&estimation_table(rows));
        }
        if !self.waypoints.is_empty() {
            let _ = writeln!(s, "  waypoints:");
            for w in &self.waypoints {
                let when = w.reached_s.map_or("not reached".to_string(), |t| {
                    format!("reached at {t:.2} s")
                });
                let _ = writeln!(
                    s,
                    "    phase {} #{} ({:.1}, {:.1}, {:.1}) {when}, miss {:.2} m",
                    w.phase,
                    w.index,
                    w.position_ned[0],
                    w.position_ned[1],
                    w.position_ned[2],
                    w.miss_distance_m
                );
                if let Some(turn) = w.turn_s {
                    let _ = writeln!(s, "      turned onto the leg in {turn:.2} s");
                }
            }
        }
        s
    }
}

/// The per-mode estimation-error table of the summary.
pub fn estimation_table(rows: &[EstimationErrors]) -> String {
    use std::fmt::Write;
    let mut s = String::from(
        "  estimation error (estimate − truth), RMS / worst:\n    \
         mode              steps   attitude °      horizontal m    altitude m      velocity m/s    airspeed m/s (valid %)   α ° (valid)\n",
    );
    for r in rows {
        let air = match r.airspeed_m_s {
            Some(a) => format!("{:.3} / {:.3}", a.rms, a.max),
            None => "—".into(),
        };
        let alpha = match r.alpha_deg {
            Some(a) => format!("{:.2} / {:.2}", a.rms, a.max),
            None => "—".into(),
        };
        let stats: String = r
            .stats()
            .iter()
            .map(|(_, _, e)| format!("{:>5.2} / {:<6.2}  ", e.rms, e.max))
            .collect();
        let _ = writeln!(
            s,
            "    {:<16} {:>6}   {stats}{air} ({:.0} %)   {alpha}",
            r.mode.name(),
            r.steps,
            100.0 * r.airspeed_valid_fraction,
        );
    }
    s
}

/// Below this airspeed (m/s) α means little (hovering it is just the
/// direction of the drift), so it is not counted; the transition report
/// uses the same rule.
pub const ALPHA_MIN_AIRSPEED_M_S: f64 = 3.0;

/// The envelope figures of one phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Envelope {
    /// Largest |α| (deg) at ≥ 3 m/s of airspeed; 0 if never that fast.
    pub peak_alpha_deg: f64,
    /// Largest non-gravity force over the weight.
    pub peak_load_factor: f64,
    /// Smallest V − V_stall·√n (m/s) in wing-borne (fixed-wing) flight,
    /// the stall speed raised by the load factor; `None` when the phase
    /// flew no sample on the wing.
    pub min_stall_margin_m_s: Option<f64>,
}

impl Default for Envelope {
    fn default() -> Self {
        Self {
            peak_alpha_deg: 0.0,
            peak_load_factor: 0.0,
            min_stall_margin_m_s: None,
        }
    }
}

impl Envelope {
    /// Folds one sample in; `stall_speed_m_s` is the 1 g stall speed.
    pub fn add(&mut self, s: &Sample, stall_speed_m_s: f64) {
        if s.airspeed >= ALPHA_MIN_AIRSPEED_M_S {
            self.peak_alpha_deg = self.peak_alpha_deg.max(s.alpha.abs().to_degrees());
        }
        self.peak_load_factor = self.peak_load_factor.max(s.load_factor);
        if s.mode == Mode::FixedWing {
            let margin = s.airspeed - stall_speed_m_s * s.load_factor.max(0.0).sqrt();
            self.min_stall_margin_m_s =
                Some(self.min_stall_margin_m_s.map_or(margin, |m| m.min(margin)));
        }
    }

    /// One line for the printed summary.
    pub fn describe(&self) -> String {
        let margin = self
            .min_stall_margin_m_s
            .map_or(String::new(), |m| format!(", stall margin ≥ {m:.2} m/s"));
        format!(
            "envelope: peak α {:.1}°, peak load factor {:.2}{margin}",
            self.peak_alpha_deg, self.peak_load_factor
        )
    }
}

/// The figures of one transition (`--report`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransitionReport {
    /// Index of the phase.
    pub phase: usize,
    /// Strategy (`paper`, `pitch_up`, `back_transition`).
    pub strategy: &'static str,
    /// The airframe's rotor reversal time (s).
    pub reversal_time_s: f64,
    /// When it started (s).
    pub start_s: f64,
    /// When the completion criterion was met (s), `None` if never.
    pub completed_s: Option<f64>,
    /// From start to completion (s).
    pub duration_s: Option<f64>,
    /// Start altitude minus the lowest altitude during the transition (m).
    pub altitude_loss_m: f64,
    /// Largest horizontal distance from the line through the start point
    /// along the transition bearing (m).
    pub lateral_deviation_m: f64,
    /// Largest angle of attack (deg).
    pub peak_alpha_deg: f64,
    /// Largest load factor.
    pub peak_load_factor: f64,
    /// Airspeed at the end (m/s).
    pub end_airspeed_m_s: f64,
}

pub(super) struct TransitionRecorder {
    pub(super) report: TransitionReport,
    pub(super) start_p: Vector3<f64>,
    bearing: f64,
}

impl TransitionRecorder {
    pub(super) fn new(
        phase: usize,
        strategy: &'static str,
        reversal_time_s: f64,
        start_s: f64,
        start_p: Vector3<f64>,
        bearing: f64,
    ) -> Self {
        let report = TransitionReport {
            phase,
            strategy,
            reversal_time_s,
            start_s,
            completed_s: None,
            duration_s: None,
            altitude_loss_m: 0.0,
            lateral_deviation_m: 0.0,
            peak_alpha_deg: 0.0,
            peak_load_factor: 0.0,
            end_airspeed_m_s: 0.0,
        };
        Self {
            report,
            start_p,
            bearing,
        }
    }
}

impl Simulation {
    /// Transition figures from each sample while a transition is flown.
    pub(super) fn record_transition(&mut self, s: &Sample) {
        let Some(rec) = &mut self.records.transition else {
            return;
        };
        if rec.report.completed_s.is_some() {
            return;
        }
        let r = &mut rec.report;
        r.altitude_loss_m = r.altitude_loss_m.max(s.state.p_ned.z - rec.start_p.z);
        let d = s.state.p_ned - rec.start_p;
        let lateral = (-rec.bearing.sin() * d.x + rec.bearing.cos() * d.y).abs();
        r.lateral_deviation_m = r.lateral_deviation_m.max(lateral);
        // α means little at walking speed (hovering it is just the fall direction).
        if s.airspeed >= 3.0 {
            r.peak_alpha_deg = r.peak_alpha_deg.max(s.alpha.abs().to_degrees());
        }
        r.peak_load_factor = r.peak_load_factor.max(s.load_factor);
        r.end_airspeed_m_s = s.airspeed;
    }

    pub(super) fn all_transitions(&self) -> Vec<TransitionReport> {
        let mut v = self.records.transitions.clone();
        if let Some(rec) = &self.records.transition {
            v.push(rec.report.clone());
        }
        v
    }
}
