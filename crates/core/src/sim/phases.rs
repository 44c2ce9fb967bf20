//! The flow through the mission's phases: phase guidance applied each
//! step (its references, waypoint reports and events, phase ends), and
//! the opening and closing of a phase (trackers, handovers, reports),
//! and the run's early ends (crash, user stop, time-out).

use super::guidance::{Guidance, GuidanceStep, GuidanceView, PhaseEnd};
use super::{tracking, Envelope, Outcome, PhaseReport, Simulation, TURN_DONE_DEG};
use crate::control::Estimate;
use crate::dynamics::GroundEvent;
use crate::frames::wrap_pi;
use crate::mission::{Phase, PhaseKind, PlannedPhase, TransitionStrategy};
use crate::telemetry::{EventKind, Level, Mode};
use nalgebra::Vector3;

/// Heading within this of the transition bearing (rad) starts it (wind laws).
const ALIGNED_RAD: f64 = 0.05;

impl Simulation {
    /// Guidance for this step: a land command's descent (the landing
    /// controller says when it has landed), the user's held setpoint, or
    /// the phase's guidance applied.
    pub(super) fn guide(&mut self, t: f64, est: &Estimate) {
        if self.landing {
            let tp = t - self.phase_start_s;
            let rate = crate::mission::LAND_RATE_M_S;
            self.refs.vtol.vz_ff = rate;
            self.refs.vtol.p_ned.z = (self.guidance.carrot.z + rate * tp).min(1.0);
            return;
        }
        if self.manual {
            self.refs.vtol.vz_ff = 0.0;
            self.refs.vtol.v_ff_ned = Vector3::zeros();
            return;
        }
        let phases = std::sync::Arc::clone(&self.phases);
        let Some(p) = phases.get(self.phase) else {
            return;
        };
        let view = GuidanceView {
            refs: self.refs,
            p_ned: est.p_ned,
            v_ned: est.v_ned,
            on_ground: est.on_ground,
            wing_borne: !self.supervisor.rotor_borne(),
            landing: self.supervisor.landing(),
            phase_index: self.phase,
            phase_start_s: self.phase_start_s,
            ts: self.ts,
        };
        let step = self.guidance.update(p, &view, t);
        self.apply_guidance(t, p, step);
        self.align_for_transition(est);
    }

    /// Wind laws: once the hover faces the transition bearing (within
    /// ALIGNED_RAD, heading rate below 0.1 rad/s), the transition starts.
    fn align_for_transition(&mut self, est: &Estimate) {
        let Some(bearing) = self.aligning else {
            return;
        };
        // The phase now: guidance may just have started the transition phase.
        let Some(Phase::Transition {
            strategy,
            toward_ned,
            airspeed_m_s,
            reverse_at_pitch_deg,
        }) = self.phases.get(self.phase).map(|p| p.phase.clone())
        else {
            self.aligning = None;
            return;
        };
        if wrap_pi(est.vertical.phi_v - bearing).abs() < ALIGNED_RAD && est.w_body.x.abs() < 0.1 {
            self.aligning = None;
            self.begin_transition(
                self.phase,
                strategy,
                toward_ned,
                airspeed_m_s,
                reverse_at_pitch_deg,
            );
        }
    }

    /// The simulation's side of a guidance step: references, the waypoint
    /// report (miss distance, reached time, the fixed-wing turn timing on
    /// the true velocity), events and the phase change.
    fn apply_guidance(&mut self, t: f64, p: &PlannedPhase, step: GuidanceStep) {
        self.refs = step.refs;
        let phase = self.phase;
        if let Some(leg) = step.progress {
            let report = self
                .records
                .waypoints
                .iter()
                .position(|r| r.phase == phase && r.index == leg.index);
            if let Some(b) = leg.leg_bearing {
                self.time_turn(t, b, report);
            }
            if let Some(i) = report {
                let r = &mut self.records.waypoints[i];
                r.miss_distance_m = r.miss_distance_m.min(leg.distance_m);
                if step.reached.is_some() {
                    r.reached_s = Some(t);
                }
            }
        }
        for e in step.events {
            self.emit(e);
        }
        if step.airborne {
            self.set_mode(Mode::Vtol, "take-off altitude reached");
        }
        match step.next_phase {
            None => {}
            Some(PhaseEnd::Next) => self.start_phase(self.phase + 1),
            Some(PhaseEnd::TimedOut(limit)) => {
                self.time_out(format!("phase `{}` timed out after {limit} s", p.name))
            }
            Some(PhaseEnd::Failed(limit)) => {
                let message = if let Phase::Transition { strategy, .. } = &p.phase {
                    let lost = self
                        .records
                        .transition
                        .as_ref()
                        .map_or(0.0, |r| r.report.altitude_loss_m);
                    let name = if *strategy == TransitionStrategy::Paper {
                        "paper"
                    } else {
                        "pitch_up"
                    };
                    format!("transition ({name}) FAILED: no level flight within {limit} s ({lost:.1} m lost)")
                } else {
                    format!("back-transition FAILED: not in hover within {limit} s")
                };
                self.time_out(message);
            }
        }
    }

    /// A ground contact between two control steps: the events and the
    /// mode it changes; true when it was a crash (the flight ends).
    pub(super) fn ground_event(&mut self, ev: GroundEvent) -> bool {
        match ev {
            GroundEvent::LiftOff => {
                self.emit(EventKind::LiftOff);
                if self.mode == Mode::Ground {
                    self.set_mode(Mode::Takeoff, "thrust exceeds weight");
                }
            }
            GroundEvent::Touchdown {
                speed_m_s,
                tilt_rad,
            } => {
                self.records.touchdowns.push(speed_m_s);
                self.emit(EventKind::Touchdown {
                    speed_m_s,
                    tilt_deg: tilt_rad.to_degrees(),
                });
                // A landing's own detector says when it has landed.
                if self.mode != Mode::OpenLoop && !self.supervisor.landing() {
                    self.set_mode(Mode::Ground, "touchdown");
                }
            }
            GroundEvent::Crash {
                speed_m_s,
                tilt_rad,
            } => {
                let reason = format!(
                    "ground contact at {speed_m_s:.2} m/s down, nose {:.1}° from vertical (limits {} m/s, {}°)",
                    tilt_rad.to_degrees(),
                    self.plant.af.crash_speed_m_s,
                    self.plant.af.crash_tilt_deg
                );
                self.crash(reason);
                return true;
            }
        }
        false
    }

    /// A crash: the run ends with its reason.
    pub(super) fn crash(&mut self, reason: String) {
        self.plant.crashed = true;
        self.crash = Some(reason.clone());
        self.emit(EventKind::Crash { reason });
        self.set_mode(Mode::Crashed, "crash");
        self.close_phase(false);
        self.outcome = Some(Outcome::Crashed);
    }

    /// Ends the run early (user stop), closing the phase being flown.
    pub fn stop(&mut self) {
        if self.outcome.is_none() {
            self.close_phase(false);
            self.outcome = Some(Outcome::Stopped);
            self.emit(EventKind::Info {
                message: "stopped by the user".into(),
            });
        }
    }

    fn time_out(&mut self, message: String) {
        self.emit_at(Level::Warning, EventKind::Info { message });
        self.close_phase(false);
        self.outcome = Some(Outcome::TimedOut);
    }

    /// Fixed-wing turn timing (report `turn_s`): from the start of a leg
    /// until the true course is within TURN_DONE_DEG of the leg bearing.
    fn time_turn(&mut self, t: f64, leg_bearing: f64, report: Option<usize>) {
        if self.records.turn.is_none_or(|(_, _, i)| Some(i) != report) {
            if let Some(i) = report {
                if self.records.waypoints[i].turn_s.is_none() {
                    self.records.turn = Some((t, leg_bearing, i));
                }
            }
        }
        let v = self.plant.state.v_ned();
        if let Some((t0, b, i)) = self.records.turn {
            if self.records.waypoints[i].turn_s.is_none()
                && wrap_pi(v.y.atan2(v.x) - b).abs() < TURN_DONE_DEG.to_radians()
            {
                self.records.waypoints[i].turn_s = Some(t - t0);
            }
        }
    }

    pub(super) fn start_phase(&mut self, index: usize) {
        self.close_phase(true);
        self.phase = index;
        self.phase_start_s = self.time();
        let Some(p) = self.phases.get(index) else {
            self.outcome = Some(Outcome::Completed);
            self.emit(EventKind::Info {
                message: "mission completed".into(),
            });
            return;
        };
        let (name, kind, phase_spec) = (p.name.clone(), p.kind, p.phase.clone());
        let weathervane_key = p.weathervane;
        self.emit(EventKind::PhaseStart { index, name });
        let pos = self.seen_p_ned();
        self.guidance = Guidance::for_phase(self.refs.vtol.p_ned, pos, self.guidance.heading);
        if kind == PhaseKind::Takeoff {
            self.guidance.carrot = pos;
        }
        let vars = tracking::phase_trackers(kind, self.ts);
        (self.records.var_trackers, self.records.trackers) = vars.into_iter().unzip();
        self.records.envelope = Envelope::default();
        // Weathervane (wind laws) in rotor-borne phases that set no heading
        // themselves, unless the phase says otherwise; a waypoint's heading
        // wins on its leg (guidance).
        let weathervane = weathervane_key.unwrap_or(match &phase_spec {
            Phase::Takeoff { .. } | Phase::Land { .. } | Phase::Vtol { .. } => true,
            Phase::Setpoints { steps, .. } => steps.iter().all(|s| s.heading_deg.is_none()),
            _ => false,
        });
        self.guidance.weathervane = weathervane;
        self.refs.vtol.weathervane = weathervane;
        if let Phase::Transition { toward_ned, .. } = &phase_spec {
            if self.mission.wind_control.enabled {
                // Wind laws: turn to the transition's bearing in hover first
                // (weathervane off), then pitch up; yawing up to 90° from a
                // side-in hover during the pitch-up loses control in wind.
                let bearing = toward_ned
                    .filter(|q| (q - pos).xy().norm() > 1.0)
                    .map_or(self.refs.vtol.heading, |q| (q.y - pos.y).atan2(q.x - pos.x));
                self.aligning = Some(bearing);
                self.refs.vtol.heading = bearing;
                self.guidance.heading = bearing;
            }
        }
        if let Phase::Transition {
            strategy,
            toward_ned,
            airspeed_m_s,
            reverse_at_pitch_deg,
        } = phase_spec
        {
            if self.aligning.is_none() {
                self.begin_transition(
                    index,
                    strategy,
                    toward_ned,
                    airspeed_m_s,
                    reverse_at_pitch_deg,
                );
            }
        }
        if kind == PhaseKind::BackTransition {
            self.begin_back_transition(index);
        }
        // On the estimated contact (the contact switch on sensors).
        let on_ground = self.estimate_now().on_ground;
        if kind == PhaseKind::Land && !on_ground {
            self.begin_landing("land phase: descending");
        }
        if !on_ground
            && matches!(self.mode, Mode::Ground | Mode::Takeoff)
            && kind != PhaseKind::Takeoff
        {
            self.set_mode(Mode::Vtol, "take-off complete");
        }
    }

    pub(super) fn close_phase(&mut self, completed: bool) {
        if self.records.trackers.is_empty() {
            return;
        }
        let Some(p) = self.phases.get(self.phase) else {
            return;
        };
        let units: Vec<&'static str> = self.records.var_trackers.iter().map(|v| v.unit()).collect();
        let variables = std::mem::take(&mut self.records.trackers)
            .into_iter()
            .zip(units)
            .map(|(t, u)| t.finish(u))
            .collect();
        if let Some(rec) = self.records.transition.take() {
            self.records.transitions.push(rec.report);
        }
        self.records.phase_reports.push(PhaseReport {
            name: p.name.clone(),
            kind: p.kind,
            start_s: self.phase_start_s,
            end_s: self.time(),
            completed,
            variables,
            envelope: std::mem::take(&mut self.records.envelope),
        });
    }
}
