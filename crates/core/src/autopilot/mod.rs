//! The flight controllers behind one interface: each reads the references
//! guidance gives and the [`Estimate`] (never the plant's state) and
//! returns a [`ControlStep`]: the virtual inputs for the mixer, whether
//! its manoeuvre is complete (the supervisor, `supervisor`, then hands over), and what
//! it did, for the sample and the metrics.
//!
//! | controller | flies | done when |
//! |---|---|---|
//! | [`VtolController`](vtol::VtolController) | hover, take-off, waypoints | never: guidance moves on |
//! | [`TransitionController`](transition::TransitionController) | VTOL → wing-borne | level flight held (its module doc) |
//! | [`FixedWingController`](fixed_wing::FixedWingController) | wing-borne flight | never |
//! | [`BackTransitionController`](back_transition::BackTransitionController) | wing-borne → hover | hover held (its module doc) |
//! | [`LandingController`](landing::LandingController) | the descent and touch-down (the VTOL cascade taken over, lift held to the weight near the ground) | landed: contact switch, or at rest near the ground for a dwell (its module doc) |

pub mod actuator_health;
pub mod back_transition;
pub mod failsafe;
pub mod fixed_wing;
pub mod gains;
pub mod landing;
pub mod margins;
pub(crate) mod supervisor;
pub mod transition;
pub mod vtol;
pub mod wind_laws;

use crate::autopilot::back_transition::{BackTransitionLog, BackTransitionPhase};
use crate::autopilot::fixed_wing::{FwOutput, FwRefs};
use crate::autopilot::landing::LandingLog;
use crate::autopilot::transition::{TransitionLog, TransitionPhase};
use crate::autopilot::vtol::{VtolOutput, VtolRefs};
use crate::control::{Estimate, Virtual};
use crate::telemetry::Flying;

/// The references of one control step: guidance keeps both sets, each
/// controller reads the one it flies by.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Refs {
    /// The VTOL cascade's references (hover, landing, the rotor-borne brake).
    pub vtol: VtolRefs,
    /// The wing-borne references (transition, fixed wing, back-transition).
    pub fw: FwRefs,
}

/// What a controller did at one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlLog {
    /// The VTOL cascade.
    Vtol(VtolOutput),
    /// The fixed-wing loops.
    FixedWing(FwOutput),
    /// The transition.
    Transition(TransitionLog),
    /// The back-transition.
    BackTransition(BackTransitionLog),
    /// The landing (on the VTOL cascade).
    Landing(LandingLog),
}

impl ControlLog {
    /// The VTOL cascade's step, when the cascade flew (hover or landing).
    pub fn vtol(&self) -> Option<&VtolOutput> {
        match self {
            ControlLog::Vtol(out) | ControlLog::Landing(LandingLog { vtol: out, .. }) => Some(out),
            _ => None,
        }
    }

    /// The fixed-wing loops' step, when they flew alone.
    pub fn fixed_wing(&self) -> Option<&FwOutput> {
        match self {
            ControlLog::FixedWing(out) => Some(out),
            _ => None,
        }
    }

    /// Which controller flew, and on the rotors or on the wing. A landing
    /// is [`Flying::Vtol`]: the VTOL cascade flies the descent, and the
    /// recordings gate the VTOL loops' plots on it; a `Flying` of its own
    /// would move them (and the calm missions' landings in them).
    pub fn flying(&self) -> Flying {
        match self {
            ControlLog::Vtol(_) | ControlLog::Landing(_) => Flying::Vtol,
            ControlLog::FixedWing(_) => Flying::FixedWing,
            ControlLog::Transition(log) => match log.phase {
                TransitionPhase::Rotate => Flying::TransitionRotorBorne,
                _ => Flying::TransitionWingBorne,
            },
            ControlLog::BackTransition(log) => match log.phase {
                BackTransitionPhase::Reverse | BackTransitionPhase::Decelerate => {
                    Flying::BackTransitionWingBorne
                }
                BackTransitionPhase::Brake | BackTransitionPhase::Done => {
                    Flying::BackTransitionRotorBorne
                }
            },
        }
    }
}

/// One control step's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlStep {
    /// Virtual inputs for the mixer.
    pub u: Virtual,
    /// The manoeuvre is complete: hand over to the next controller.
    pub done: bool,
    /// What the controller did (sample, metrics, hand-over).
    pub log: ControlLog,
}

impl ControlStep {
    /// A step of virtual inputs `u`, manoeuvre `done`, and its `log`.
    pub fn new(u: Virtual, done: bool, log: ControlLog) -> Self {
        Self { u, done, log }
    }
}

/// A flight controller: loop memories in, one step per control period.
///
/// The supervisor (`supervisor`) drives every controller through this
/// trait alone: `start` when it takes over, `update` each period.
pub trait Controller {
    /// Takes over from `u_now`, the virtual inputs applied now, at the
    /// estimate `est`, so that the hand-over is bumpless. Default: nothing
    /// to start (the VTOL cascade, preloaded by the supervisor, and the
    /// landing, which flies on the cascade's memories).
    fn start(&mut self, _u_now: &Virtual, _est: &Estimate) {}

    /// One control step on the references `refs` (each controller reads
    /// the set it flies by) and the estimate `est`.
    fn update(&mut self, refs: &Refs, est: &Estimate) -> ControlStep;
}
