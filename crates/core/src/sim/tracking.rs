//! Metrics tracking: which variables each phase kind follows, and the
//! (reference, measurement) pairs of a control step — the measurement
//! always from the true state, whatever the controllers estimate.

use crate::autopilot::{ControlLog, Refs};
use crate::control::{AttitudeLoops, Estimate};
use crate::frames::wrap_pi;
use crate::metrics::{Quantity, Tracker};
use crate::mission::PhaseKind;
use crate::telemetry::References;
use nalgebra::Vector3;

/// The (reference, measurement) pairs of one control step, at most one per
/// `Var`: kept on the stack, as the control loop runs 50 times a second.
#[derive(Debug, Default)]
pub(super) struct Values([Option<(f64, f64)>; Var::COUNT]);

impl Values {
    fn push(&mut self, (v, r, y): (Var, f64, f64)) {
        self.0[v as usize] = Some((r, y));
    }

    fn extend(&mut self, pairs: impl IntoIterator<Item = (Var, f64, f64)>) {
        for p in pairs {
            self.push(p);
        }
    }

    pub(super) fn get(&self, v: Var) -> Option<(f64, f64)> {
        self.0[v as usize]
    }
}

/// A controlled variable the metrics follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Var {
    X,
    Y,
    Altitude,
    ThetaV,
    PsiV,
    Heading,
    Airspeed,
    Course,
    Roll,
    Pitch,
    Yaw,
}

impl Var {
    /// `Values` is indexed by `Var`; `Var::last` fails to compile when a
    /// variant is added, so the count cannot fall behind.
    const COUNT: usize = Var::last() as usize + 1;

    const fn last() -> Var {
        match Var::Yaw {
            Var::X
            | Var::Y
            | Var::Altitude
            | Var::ThetaV
            | Var::PsiV
            | Var::Heading
            | Var::Airspeed
            | Var::Course
            | Var::Roll
            | Var::Pitch
            | Var::Yaw => Var::Yaw,
        }
    }

    pub(super) fn unit(self) -> &'static str {
        match self {
            Var::X | Var::Y | Var::Altitude => "m",
            Var::Airspeed => "m/s",
            _ => "rad",
        }
    }
}

/// The trackers of a phase of kind `kind` (control period `ts`).
pub(super) fn phase_trackers(kind: PhaseKind, ts: f64) -> Vec<(Var, Tracker)> {
    // Wing-borne phases: altitude, airspeed and bearing step trackers,
    // then the attitude (roll and yaw are singular at the nose-down
    // start of a transition, so only pitch is tracked there).
    let wing = || {
        vec![
            (
                Var::Altitude,
                Tracker::with_floor("altitude", Quantity::Position, ts, 1.0),
            ),
            (
                Var::Airspeed,
                Tracker::with_floor("airspeed", Quantity::Speed, ts, 0.5),
            ),
            (
                Var::Course,
                Tracker::with_floor("bearing", Quantity::Angle, ts, 2f64.to_radians()),
            ),
            (
                Var::Pitch,
                Tracker::regulation("pitch", Quantity::Angle, ts),
            ),
        ]
    };
    match kind {
        PhaseKind::Transition | PhaseKind::BackTransition => wing(),
        PhaseKind::FixedWing => {
            let mut v = wing();
            v.push((Var::Roll, Tracker::regulation("roll", Quantity::Angle, ts)));
            v.push((Var::Yaw, Tracker::regulation("yaw", Quantity::Angle, ts)));
            v
        }
        _ => vec![
            (Var::X, Tracker::new("x", Quantity::Position, ts)),
            (Var::Y, Tracker::new("y", Quantity::Position, ts)),
            (
                Var::Altitude,
                Tracker::new("altitude", Quantity::Position, ts),
            ),
            (
                Var::ThetaV,
                Tracker::regulation("theta_v", Quantity::Angle, ts),
            ),
            (Var::PsiV, Tracker::regulation("psi_v", Quantity::Angle, ts)),
            (Var::Heading, Tracker::new("heading", Quantity::Angle, ts)),
        ],
    }
}

/// The tracked pairs of one control step, and the references shown with
/// the sample (`refs_out`), from what the controller did (`log`).
pub(super) fn step_values(
    log: &ControlLog,
    refs: &Refs,
    truth: &Estimate,
    refs_out: &mut References,
) -> Values {
    let mut values = Values::default();
    let (fw, vtol) = (&refs.fw, &refs.vtol);
    let (e, vertical) = (truth.euler, truth.vertical);
    let unwrap_to = |r: f64, y: f64| r - wrap_pi(r - y);
    // Wing-borne loops: the tracked values, and the attitude references
    // shown with the sample.
    let wing = |values: &mut Values, refs_out: &mut References, att: &AttitudeLoops| {
        let (roll, pitch, yaw) = (att.roll_ref, att.pitch_ref, att.yaw_ref);
        refs_out.roll = Some(roll);
        refs_out.pitch = Some(pitch);
        refs_out.yaw = Some(yaw);
        let course = truth.v_ned.y.atan2(truth.v_ned.x);
        values.push((Var::Altitude, fw.altitude_m, -truth.p_ned.z));
        values.push((Var::Airspeed, fw.airspeed_m_s, truth.airspeed_m_s));
        values.push((
            Var::Course,
            fw.bearing_rad,
            unwrap_to(fw.bearing_rad, course),
        ));
        values.push((Var::Roll, roll, e.roll));
        values.push((Var::Pitch, pitch, e.pitch));
        values.push((Var::Yaw, yaw, unwrap_to(yaw, e.yaw)));
    };
    match log {
        ControlLog::Vtol(out)
        | ControlLog::Landing(crate::autopilot::landing::LandingLog { vtol: out, .. }) => {
            refs_out.p_ned = vtol.p_ned;
            refs_out.vz = Some(out.vz_ref);
            refs_out.heading = Some(vtol.heading);
            refs_out.theta_v = Some(out.theta_v_ref);
            refs_out.psi_v = Some(out.psi_v_ref);
            refs_out.rate_p = Some(out.p_ref);
            values.extend([
                (Var::X, vtol.p_ned.x, truth.p_ned.x),
                (Var::Y, vtol.p_ned.y, truth.p_ned.y),
                (Var::Altitude, -vtol.p_ned.z, -truth.p_ned.z),
                (Var::ThetaV, out.theta_v_ref, vertical.theta_v),
                (Var::PsiV, out.psi_v_ref, vertical.psi_v),
                (
                    Var::Heading,
                    vtol.heading,
                    unwrap_to(vtol.heading, vertical.phi_v),
                ),
            ]);
            return values;
        }
        ControlLog::Transition(log) => wing(&mut values, refs_out, &log.attitude),
        ControlLog::FixedWing(out) => wing(&mut values, refs_out, &out.attitude),
        ControlLog::BackTransition(log) => {
            refs_out.theta_v = Some(log.theta_v_ref);
            refs_out.psi_v = Some(log.psi_v_ref);
            wing(&mut values, refs_out, &log.attitude);
        }
    }
    refs_out.p_ned = Vector3::new(vtol.p_ned.x, vtol.p_ned.y, -fw.altitude_m);
    refs_out.bearing = Some(fw.bearing_rad);
    refs_out.airspeed = Some(fw.airspeed_m_s);
    values
}
