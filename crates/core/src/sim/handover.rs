//! The simulation's side of the supervisor (`autopilot::supervisor`):
//! each control step flown through it (the references shown, the metrics
//! fed on the truth), and the mission's side of its hand-overs (modes,
//! events, transition records, the next phase).

use super::report::TransitionRecorder;
use super::{tracking, Outcome, Simulation};
use crate::autopilot::landing::LandReason;
use crate::autopilot::transition::{Strategy, TransitionParams};
use crate::autopilot::vtol::VtolRefs;
use crate::autopilot::ControlLog;
use crate::control::Estimate;
use crate::mission::{PhaseKind, TransitionStrategy};
use crate::rotors::Actuators;
use crate::telemetry::{EventKind, Flying, Level, Mode, References};
use nalgebra::Vector3;

impl Simulation {
    /// The supervised step: the command, the references shown with the
    /// sample, the metrics fed (on the true state `truth`) and the
    /// hand-over once a manoeuvre is done.
    pub(super) fn control(
        &mut self,
        t: f64,
        truth: &Estimate,
        est: &Estimate,
        refs_out: &mut References,
        flying: &mut Flying,
    ) -> Actuators {
        let mut refs = self.refs;
        // Idle on the ground unless a take-off phase spools up.
        let hold_on_ground = self.mode == Mode::Ground
            && self.phases.get(self.phase).map(|p| p.kind) != Some(PhaseKind::Takeoff);
        let flown = self.supervisor.step(&refs, est, hold_on_ground);
        let step = flown.step;
        // The weathervane's heading is the phase's from now on.
        if let Some(heading) = self.supervisor.weathervane_heading(&step) {
            self.refs.vtol.heading = heading;
            self.guidance.heading = heading;
            refs.vtol.heading = heading;
        }
        let values = tracking::step_values(&step.log, &refs, truth, refs_out);
        *flying = step.log.flying();
        // Landed: the motors are cut and the landing is over before the
        // step is tracked (the next phase's trackers, if any, take it).
        if let Some(reason) = flown.landed {
            self.finish_landing(reason);
        }
        for (tr, var) in self
            .records
            .trackers
            .iter_mut()
            .zip(&self.records.var_trackers)
        {
            if let Some((r, y)) = values.get(*var) {
                tr.add(t, r, y);
            }
        }
        if step.done {
            match step.log {
                ControlLog::Transition(_) => self.finish_transition(t),
                ControlLog::BackTransition(_) => self.finish_back_transition(t, step.u.u4, est),
                _ => {}
            }
        }
        self.supervisor.applied(flown.cmd);
        flown.cmd
    }

    /// The estimate of the aircraft now (between the steps' estimates: a
    /// hand-over's start).
    pub(super) fn estimate_now(&self) -> Estimate {
        self.estimate(&self.truth(&self.plant.loads().aero))
    }

    /// The supervisor could not start `what`: the warning says why.
    fn no_wing_gains(&mut self, what: &str, why: &crate::autopilot::gains::GainsError) {
        let message = format!("no {what}: fixed-wing gains unavailable ({why})");
        self.emit_at(Level::Warning, EventKind::Info { message });
    }

    pub(super) fn begin_back_transition(&mut self, index: usize) {
        let t = self.time();
        let m = self.estimate_now();
        let started = self.supervisor.begin_back_transition(
            &self.mission.design_airframe,
            &self.mission.back_transition,
            &self.mission.wind_control,
            self.ts,
            &m,
        );
        if let Err(e) = started {
            self.no_wing_gains("back-transition", &e);
            return;
        }
        let (pos, v) = (m.p_ned, m.v_ned);
        let bearing = if v.xy().norm() > 1.0 {
            v.y.atan2(v.x)
        } else {
            self.refs.fw.bearing_rad
        };
        self.refs.fw.altitude_m = -pos.z;
        self.refs.fw.bearing_rad = bearing;
        self.refs.vtol.p_ned = pos;
        self.set_mode(
            Mode::BackTransition,
            &format!("back-transition on bearing {:.0}°", bearing.to_degrees()),
        );
        self.records.transition = Some(TransitionRecorder::new(
            index,
            "back_transition",
            self.plant.af.reversal_time_s,
            t,
            self.plant.state.p_ned,
            bearing,
        ));
    }

    /// Hover reached (at the estimate `est`): the VTOL cascade takes over
    /// where the aircraft is, and the mission moves on.
    fn finish_back_transition(&mut self, t: f64, u4: f64, est: &Estimate) {
        // The weight the autopilot believes it holds up.
        let af = &self.mission.design_airframe;
        let weight = af.mass_kg * af.gravity_m_s2;
        self.supervisor.finish_back_transition(u4, est, weight);
        let pos = self.seen_p_ned();
        let true_pos = self.plant.state.p_ned;
        self.refs.vtol = VtolRefs {
            p_ned: pos,
            vz_ff: 0.0,
            v_ff_ned: Vector3::zeros(),
            heading: self.refs.fw.bearing_rad,
            weathervane: false,
        };
        self.guidance.heading = self.refs.fw.bearing_rad;
        self.guidance.carrot = pos;
        let d = self
            .records
            .transition
            .as_ref()
            .map_or(0.0, |r| (true_pos - r.start_p).xy().norm());
        self.end_manoeuvre(
            t,
            Mode::Vtol,
            &format!("hovering {d:.1} m from where the back-transition began"),
        );
    }

    /// A manoeuvre done at `t`: its record completed, the mode `to`, and
    /// the next phase (or, under user control, the record filed).
    fn end_manoeuvre(&mut self, t: f64, to: Mode, reason: &str) {
        if let Some(rec) = &mut self.records.transition {
            rec.report.completed_s = Some(t);
            rec.report.duration_s = Some(t - rec.report.start_s);
        }
        self.set_mode(to, reason);
        if self.manual {
            if let Some(rec) = self.records.transition.take() {
                self.records.transitions.push(rec.report);
            }
        } else {
            self.start_phase(self.phase + 1);
        }
    }

    /// A land phase or command: the landing takes the VTOL cascade over
    /// (already landing, it flies on).
    pub(super) fn begin_landing(&mut self, reason: &str) {
        self.supervisor.begin_landing(
            &self.mission.landing,
            &self.mission.design_airframe,
            self.ts,
        );
        self.set_mode(Mode::Landing, reason);
    }

    /// The land detector fired: on the ground with the motors cut (the
    /// supervisor idles them), the land command or phase complete.
    fn finish_landing(&mut self, reason: LandReason) {
        self.set_mode(Mode::Ground, "landed");
        self.emit(EventKind::Info {
            message: format!("landed: {reason}"),
        });
        if self.landing {
            self.landing = false;
            self.outcome = Some(Outcome::Completed);
        } else {
            self.start_phase(self.phase + 1);
        }
    }

    pub(super) fn begin_transition(
        &mut self,
        index: usize,
        strategy: TransitionStrategy,
        toward: Option<Vector3<f64>>,
        airspeed: f64,
        reverse_at_pitch_deg: f64,
    ) {
        let t = self.time();
        let pos = self.seen_p_ned();
        let base = self.mission.transition.clone();
        let params = TransitionParams {
            strategy: match strategy {
                TransitionStrategy::Paper => Strategy::Paper,
                TransitionStrategy::PitchUp => Strategy::PitchUp,
            },
            reverse_at_pitch_deg,
            ..base
        };
        let m = self.estimate_now();
        let started = self.supervisor.begin_transition(
            &self.mission.design_airframe,
            &params,
            &self.mission.wind_control,
            self.ts,
            &m,
        );
        if let Err(e) = started {
            self.no_wing_gains("transition", &e);
            return;
        }
        // A landing (command) given up for the transition.
        self.landing = false;
        let heading = m.vertical.phi_v;
        let bearing = toward
            .filter(|p| (p - pos).xy().norm() > 1.0)
            .map_or(heading, |p| (p.y - pos.y).atan2(p.x - pos.x));
        self.refs.fw = crate::autopilot::fixed_wing::FwRefs {
            altitude_m: -pos.z,
            airspeed_m_s: airspeed,
            bearing_rad: bearing,
        };
        self.refs.vtol.p_ned =
            toward.unwrap_or(pos + Vector3::new(bearing.cos(), bearing.sin(), 0.0) * 150.0);
        self.refs.vtol.p_ned.z = pos.z;
        let name = if strategy == TransitionStrategy::Paper {
            "paper"
        } else {
            "pitch_up"
        };
        self.set_mode(
            Mode::Transition,
            &format!(
                "transition ({name} strategy) toward bearing {:.0}°",
                bearing.to_degrees()
            ),
        );
        self.records.transition = Some(TransitionRecorder::new(
            index,
            name,
            self.plant.af.reversal_time_s,
            t,
            self.plant.state.p_ned,
            bearing,
        ));
    }

    fn finish_transition(&mut self, t: f64) {
        if !self.supervisor.finish_transition() {
            return;
        }
        let airspeed = self.plant.loads().aero.airspeed;
        self.records.turn = None;
        self.guidance.leg_start = self.seen_p_ned();
        self.end_manoeuvre(
            t,
            Mode::FixedWing,
            &format!("level flight at {airspeed:.1} m/s"),
        );
    }
}
