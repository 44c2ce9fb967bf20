//! The supervisor: which controller flies, its start, the preloads and
//! the bumpless hand-overs between controllers, and the decisions that
//! read the estimate (the land detector's verdict, the motors idled on
//! the estimated contact).
//!
//! It drives every controller through [`Controller`] alone. The active
//! controller is an enum rather than a `Box<dyn Controller>` because the
//! hand-overs move the concrete value on: the landing hands its VTOL
//! cascade back, the transition its fixed-wing loops; a trait object
//! would hide them behind a downcast. Each step goes through
//! `&mut dyn Controller` all the same (the boxes only keep the enum
//! small; nothing numeric depends on them).
//!
//! The mission side (modes, events, transition records, phase changes)
//! stays with the simulation, which asks the supervisor to hand over.

use crate::autopilot::back_transition::{BackTransitionController, BackTransitionParams};
use crate::autopilot::fixed_wing::{FixedWingController, FixedWingGains};
use crate::autopilot::gains::GainsError;
use crate::autopilot::landing::{LandReason, LandingController, LandingParams};
use crate::autopilot::transition::{TransitionController, TransitionParams};
use crate::autopilot::vtol::VtolController;
use crate::autopilot::wind_laws::WindParams;
use crate::autopilot::{ControlLog, ControlStep, Controller, Refs};
use crate::control::{mix, unmix, Estimate};
use crate::params::Airframe;
use crate::rotors::Actuators;
use nalgebra::Vector3;

/// The controller flying the aircraft.
#[derive(Debug, Clone)]
enum Active {
    /// The supervisor's own VTOL cascade.
    Vtol,
    /// The VTOL cascade taken over by the landing (the supervisor's is
    /// stale until it is handed back).
    Landing(Box<LandingController>),
    Transition(Box<TransitionController>),
    BackTransition(Box<BackTransitionController>),
    FixedWing(Box<FixedWingController>),
}

/// One supervised control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervised {
    /// The active controller's step.
    pub step: ControlStep,
    /// The actuator command: the step's virtual inputs mixed, or the
    /// motors idle (landed, or resting on the ground with no take-off).
    pub cmd: Actuators,
    /// The land detector fired this step: the landing is over and the
    /// cascade is back with the supervisor.
    pub landed: Option<LandReason>,
}

/// Owns the active controller and hands the aircraft from one to the next.
#[derive(Debug, Clone)]
pub struct Supervisor {
    /// The VTOL cascade: it outlives the manoeuvres (a back-transition
    /// hands back to it), so it is kept apart from [`Active`].
    vtol: VtolController,
    active: Active,
    /// The fixed-wing design, or why it failed for this airframe (only an
    /// error when a wing-borne controller is asked for).
    fw_gains: Result<FixedWingGains, GainsError>,
    /// The actuator command applied now: what a new controller starts from.
    applied: Actuators,
}

impl Supervisor {
    /// The VTOL cascade flying, its collective integrator preloaded with
    /// the throttle `applied` now (a hover start is bumpless).
    pub fn new(
        mut vtol: VtolController,
        fw_gains: Result<FixedWingGains, GainsError>,
        applied: Actuators,
    ) -> Self {
        vtol.preload_collective(unmix(&applied).u4);
        Self {
            vtol,
            active: Active::Vtol,
            fw_gains,
            applied,
        }
    }

    /// A level start: the fixed-wing loops fly from the first step,
    /// started at the applied command and the estimate `est`.
    pub fn start_level(
        &mut self,
        af: &Airframe,
        ts: f64,
        est: &Estimate,
    ) -> Result<(), GainsError> {
        let gains = self.fw_gains.clone()?;
        let mut fw = FixedWingController::new(af, &gains, ts);
        fw.start(&unmix(&self.applied), est);
        self.active = Active::FixedWing(Box::new(fw));
        Ok(())
    }

    fn controller(&mut self) -> &mut dyn Controller {
        match &mut self.active {
            Active::Vtol => &mut self.vtol,
            Active::Landing(c) => c.as_mut(),
            Active::Transition(c) => c.as_mut(),
            Active::BackTransition(c) => c.as_mut(),
            Active::FixedWing(c) => c.as_mut(),
        }
    }

    /// The active controller's step on `refs` and the estimate `est`. The
    /// motors idle once landed, or while the estimate rests on the ground
    /// and `hold_on_ground` (no take-off is asked for). A landing whose
    /// detector fired hands the cascade back here.
    pub fn step(&mut self, refs: &Refs, est: &Estimate, hold_on_ground: bool) -> Supervised {
        let step = self.controller().update(refs, est);
        let landed = match step.log {
            ControlLog::Landing(log) if step.done => log.landed,
            _ => None,
        };
        if landed.is_some() {
            self.take_cascade_back();
        }
        let idle = landed.is_some()
            || matches!(step.log, ControlLog::Vtol(_)) && hold_on_ground && est.on_ground;
        let cmd = if idle {
            Actuators::default()
        } else {
            mix(&step.u)
        };
        Supervised { step, cmd, landed }
    }

    /// Records the command applied this step (after the step's
    /// hand-overs: a controller started within the step starts from the
    /// command before it).
    pub fn applied(&mut self, cmd: Actuators) {
        self.applied = cmd;
    }

    /// The heading the weathervane chose at `step`, when the VTOL cascade
    /// flew it weathervaning (the phase's heading from then on).
    pub fn weathervane_heading(&self, step: &ControlStep) -> Option<f64> {
        let out = step.log.vtol()?;
        let cascade = match &self.active {
            Active::Landing(c) => c.cascade(),
            _ => &self.vtol,
        };
        cascade
            .wind()
            .is_some_and(|w| w.weathervane)
            .then_some(out.heading_ref)
    }

    /// The VTOL cascade flies (hovering or landing).
    pub fn rotor_borne(&self) -> bool {
        matches!(self.active, Active::Vtol | Active::Landing(_))
    }

    /// A landing flies.
    pub fn landing(&self) -> bool {
        matches!(self.active, Active::Landing(_))
    }

    /// The fixed-wing loops fly alone.
    pub fn fixed_wing(&self) -> bool {
        matches!(self.active, Active::FixedWing(_))
    }

    /// The landing takes the VTOL cascade over, loop memories and all (no
    /// bump); already landing, it flies on.
    pub fn begin_landing(&mut self, p: &LandingParams, af: &Airframe, ts: f64) {
        if matches!(self.active, Active::Vtol) {
            let lc = LandingController::take_over(self.vtol.clone(), p, af, ts);
            self.active = Active::Landing(Box::new(lc));
        }
    }

    /// The landing's cascade back to the supervisor (the landing ended or
    /// was abandoned); nothing to do when no landing flies.
    pub fn take_cascade_back(&mut self) {
        if !matches!(self.active, Active::Landing(_)) {
            return;
        }
        if let Active::Landing(lc) = std::mem::replace(&mut self.active, Active::Vtol) {
            self.vtol = lc.into_cascade();
        }
    }

    /// The transition takes over (a landing given up for it), started at
    /// the applied command and the estimate `est`, with the wind laws'
    /// completion backstop when `wind` has them on; an error when there
    /// are no fixed-wing gains (nothing changes then).
    pub fn begin_transition(
        &mut self,
        af: &Airframe,
        params: &TransitionParams,
        wind: &WindParams,
        ts: f64,
        est: &Estimate,
    ) -> Result<(), GainsError> {
        let gains = self.fw_gains.clone()?;
        self.take_cascade_back();
        let mut tc = TransitionController::new(af, params, &gains, ts).with_wind(wind);
        tc.start(&unmix(&self.applied), est);
        self.active = Active::Transition(Box::new(tc));
        Ok(())
    }

    /// Level flight reached: the transition's fixed-wing loops fly on
    /// (their memories carry over). False when no transition flew.
    pub fn finish_transition(&mut self) -> bool {
        match std::mem::replace(&mut self.active, Active::Vtol) {
            Active::Transition(tc) => {
                self.active = Active::FixedWing(Box::new(tc.into_fixed_wing()));
                true
            }
            other => {
                self.active = other;
                false
            }
        }
    }

    /// The back-transition takes over, started at the applied command and
    /// the estimate `est`; an error when there are no fixed-wing gains.
    pub fn begin_back_transition(
        &mut self,
        af: &Airframe,
        params: &BackTransitionParams,
        wind: &WindParams,
        ts: f64,
        est: &Estimate,
    ) -> Result<(), GainsError> {
        let gains = self.fw_gains.clone()?;
        let mut bt = BackTransitionController::new(af, params, &gains, ts).with_wind(wind);
        bt.start(&unmix(&self.applied), est);
        self.active = Active::BackTransition(Box::new(bt));
        Ok(())
    }

    /// Hover reached: the VTOL cascade takes over where the aircraft is,
    /// its collective integrator preloaded with the last throttle `u4`.
    /// Wind laws: the lean the brake ended with (in `est`) is the wind's
    /// push on an aircraft of `weight_n`, so the lean feed-forward starts
    /// there (bumpless in a leaned hover).
    pub fn finish_back_transition(&mut self, u4: f64, est: &Estimate, weight_n: f64) {
        self.active = Active::Vtol;
        self.vtol.reset();
        self.vtol.preload_collective(u4);
        let v = est.vertical;
        let (fx, fy) = (weight_n * v.theta_v.tan(), weight_n * v.psi_v.tan());
        let (s, c) = v.phi_v.sin_cos();
        self.vtol
            .preload_wind_force(Vector3::new(c * fx - s * fy, s * fx + c * fy, 0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aerodynamics::AeroState;
    use crate::autopilot::vtol::{VtolGains, VtolRefs};
    use crate::dynamics::State;
    use crate::frames::q_nose_down;

    const TS: f64 = 0.02;

    fn supervisor(fw_gains: Result<FixedWingGains, GainsError>) -> Supervisor {
        let vtol = VtolController::new(&VtolGains::tuned(&Airframe::default()), TS);
        Supervisor::new(vtol, fw_gains, Actuators::default())
    }

    /// A fixed-wing design that failed.
    fn failed() -> GainsError {
        GainsError::Toml("design failed".into())
    }

    fn tuned_wing() -> Result<FixedWingGains, GainsError> {
        FixedWingGains::tuned(&Airframe::default()).map_err(GainsError::from)
    }

    /// The estimate of a nose-down (hovering) aircraft at rest at height
    /// `h` (m), on the ground or not.
    fn at_rest(h: f64, on_ground: bool) -> Estimate {
        let s = State {
            p_ned: Vector3::new(0.0, 0.0, -h),
            v_body: Vector3::zeros(),
            q: *q_nose_down().quaternion(),
            w_body: Vector3::zeros(),
        };
        Estimate::from_truth(&s, &AeroState::default(), on_ground)
    }

    /// References 5 m up: the cascade asks for thrust.
    fn climb() -> Refs {
        Refs {
            vtol: VtolRefs {
                p_ned: Vector3::new(0.0, 0.0, -5.0),
                ..Default::default()
            },
            ..Default::default()
        }
    }

    #[test]
    fn on_the_estimated_ground_the_motors_idle_until_a_take_off() {
        let mut s = supervisor(Err(failed()));
        let held = s.step(&climb(), &at_rest(0.0, true), true);
        assert_eq!(held.cmd, Actuators::default());
        assert_eq!(held.landed, None);
        // The same step with a take-off asked for, or off the ground.
        let mut s = supervisor(Err(failed()));
        assert_ne!(
            s.step(&climb(), &at_rest(0.0, true), false).cmd,
            Actuators::default()
        );
        let mut s = supervisor(Err(failed()));
        assert_ne!(
            s.step(&climb(), &at_rest(2.0, false), true).cmd,
            Actuators::default()
        );
    }

    #[test]
    fn the_land_detector_cuts_the_motors_and_hands_the_cascade_back() {
        let mut s = supervisor(Err(failed()));
        let p = LandingParams {
            contact_switch: true,
            ..Default::default()
        };
        s.begin_landing(&p, &Airframe::default(), TS);
        assert!(s.landing() && s.rotor_borne());
        let flown = s.step(&climb(), &at_rest(0.0, true), false);
        assert_eq!(flown.landed, Some(LandReason::ContactSwitch));
        assert_eq!(flown.cmd, Actuators::default());
        assert!(!s.landing() && s.rotor_borne());
    }

    #[test]
    fn without_wing_gains_no_manoeuvre_starts() {
        let mut s = supervisor(Err(failed()));
        let af = Airframe::default();
        let e = at_rest(30.0, false);
        let (tp, wind) = (TransitionParams::default(), WindParams::default());
        assert_eq!(s.begin_transition(&af, &tp, &wind, TS, &e), Err(failed()));
        let bp = BackTransitionParams::default();
        assert!(s.begin_back_transition(&af, &bp, &wind, TS, &e).is_err());
        assert!(s.rotor_borne() && !s.fixed_wing());
    }

    #[test]
    fn a_transition_gives_up_the_landing_and_hands_over_to_the_wing() {
        let mut s = supervisor(tuned_wing());
        let af = Airframe::default();
        s.begin_landing(&LandingParams::default(), &af, TS);
        let e = at_rest(30.0, false);
        s.begin_transition(
            &af,
            &TransitionParams::default(),
            &WindParams::default(),
            TS,
            &e,
        )
        .expect("tuned wing gains");
        assert!(!s.rotor_borne() && !s.landing());
        assert!(s.finish_transition());
        assert!(s.fixed_wing());
        // Only a transition finishes: the wing-borne loops fly on.
        assert!(!s.finish_transition());
        assert!(s.fixed_wing());
        s.finish_back_transition(-0.3, &e, 10.0);
        assert!(s.rotor_borne() && !s.landing());
    }
}
