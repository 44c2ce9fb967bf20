//! The controller flying the aircraft and its control step: the active
//! controller's update on the estimate, the values its phase's metrics
//! track (on the truth), the motors cut once landed, and the hand-over
//! once a manoeuvre is done.

use super::*;

/// The controller flying the aircraft.
pub(super) enum Active {
    Vtol,
    /// The VTOL cascade taken over by the landing (`Simulation::vtol` is
    /// stale until it is handed back).
    Landing(Box<LandingController>),
    Transition(Box<TransitionController>),
    BackTransition(Box<BackTransitionController>),
    FixedWing(Box<FixedWingController>),
}

impl Simulation {
    /// The active controller's step: the command, the references shown
    /// with the sample, the metrics fed (on the true state `truth`) and
    /// the hand-over once a manoeuvre is done.
    pub(super) fn control(
        &mut self,
        t: f64,
        truth: &Estimate,
        est: &Estimate,
        refs_out: &mut References,
        flying: &mut Flying,
    ) -> Actuators {
        let mut refs = Refs {
            vtol: self.refs,
            fw: self.fw_refs,
        };
        let step = match &mut self.active {
            Active::Vtol => Controller::update(&mut self.vtol, &refs, est),
            Active::Landing(c) => Controller::update(c.as_mut(), &refs, est),
            Active::Transition(c) => Controller::update(c.as_mut(), &refs, est),
            Active::FixedWing(c) => Controller::update(c.as_mut(), &refs, est),
            Active::BackTransition(c) => Controller::update(c.as_mut(), &refs, est),
        };
        // The weathervane's heading is the phase's from now on.
        if let Some(out) = step.log.vtol() {
            let cascade = match &self.active {
                Active::Landing(c) => c.cascade(),
                _ => &self.vtol,
            };
            if cascade.wind().is_some_and(|w| w.weathervane) {
                self.refs.heading = out.heading_ref;
                self.guidance.heading = out.heading_ref;
                refs.vtol.heading = out.heading_ref;
            }
        }
        let values = tracking::step_values(&step.log, &refs, truth, refs_out);
        *flying = step.log.flying();
        // Landed: the motors are cut and the landing is over before the
        // step is tracked (the next phase's trackers, if any, take it).
        let landed = match step.log {
            ControlLog::Landing(log) if step.done => log.landed,
            _ => None,
        };
        if let Some(reason) = landed {
            self.finish_landing(reason);
        }
        // Idle on the ground unless a take-off phase spools up.
        let idle = landed.is_some()
            || matches!(step.log, ControlLog::Vtol(_))
                && self.mode == Mode::Ground
                && est.on_ground
                && self.phases.get(self.phase).map(|p| p.kind) != Some(PhaseKind::Takeoff);
        let cmd = if idle {
            Actuators::default()
        } else {
            mix(&step.u)
        };
        for (tr, var) in self.trackers.iter_mut().zip(&self.var_trackers) {
            if let Some((r, y)) = values.get(*var) {
                tr.add(t, r, y);
            }
        }
        if step.done {
            match step.log {
                ControlLog::Transition(_) => self.finish_transition(t),
                ControlLog::BackTransition(_) => self.finish_back_transition(t, step.u.u4),
                _ => {}
            }
        }
        self.last_cmd = cmd;
        cmd
    }
}
