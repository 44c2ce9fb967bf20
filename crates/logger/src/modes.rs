//! Plots by flight mode: a loop's measured and reference series are logged
//! only while the controller that flies that loop does ([`Sample::flying`]).
//! The VTOL cascade's variables (position, vertical Euler angles, heading
//! rate) are singular in wing-borne flight and swing ±180° (flying on
//! sensors, so are the estimated ones beside them); the 3-2-1 roll
//! and yaw are singular in the nose-down hover. Outside its controller a
//! plot gets one empty row, which the viewer draws as a break in the line,
//! and nothing after. Plots that hold in every mode (altitude, airspeed,
//! actuators, α, forces) are continuous.

use super::*;
use vskye_core::telemetry::Flying;

/// When a plot is logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Gate {
    Always,
    /// While the rotors carry the aircraft (the VTOL cascade, the
    /// rotor-borne parts of the transitions).
    RotorBorne,
    /// While the wing carries it (fixed wing, the wing-borne parts).
    WingBorne,
}

/// The VTOL cascade's loops.
pub const ROTOR_BORNE_PLOTS: [&str; 5] = [
    "plots/vtol/position",
    "plots/vtol/vz",
    "plots/vtol/attitude",
    "plots/vtol/heading",
    "plots/vtol/rate_p",
];

/// Flying on sensors, the estimated vertical Euler angles beside the true
/// ones: singular in wing-borne flight like the VTOL loops', so logged
/// while the rotors carry the aircraft too.
pub const ROTOR_BORNE_ESTIMATE_PLOTS: [&str; 1] = ["plots/estimate/attitude_vertical"];

/// The fixed-wing attitude loops.
pub const WING_BORNE_PLOTS: [&str; 2] = ["plots/fixed_wing/roll_pitch", "plots/fixed_wing/yaw"];

impl Gate {
    pub(super) fn of(path: &str) -> Gate {
        if ROTOR_BORNE_PLOTS.contains(&path) || ROTOR_BORNE_ESTIMATE_PLOTS.contains(&path) {
            Gate::RotorBorne
        } else if WING_BORNE_PLOTS.contains(&path) {
            Gate::WingBorne
        } else {
            Gate::Always
        }
    }

    pub(super) fn open(self, flying: Flying) -> bool {
        match self {
            Gate::Always => true,
            Gate::RotorBorne => flying.rotor_borne(),
            Gate::WingBorne => flying.wing_borne(),
        }
    }
}

/// Keeps the row just pushed to `buf` (at time `t`) if `gate` is open;
/// otherwise empties it (a clear: the line breaks) when the gate has just
/// closed, and drops it while the gate stays closed. An absent reading
/// (`ScalarBuf::push_absent`) closes it too, but breaks the line only
/// after values: a reading never given logs no row at all.
pub(super) fn gate_row(buf: &mut ScalarBuf, t: f64, gate: Gate, flying: Flying) {
    let present = !std::mem::take(&mut buf.absent);
    let open = present && gate.open(flying);
    let was_open = buf.open.replace(open);
    if open {
        buf.t.push(t);
        return;
    }
    let n = buf.lengths.pop().unwrap_or(0);
    buf.values.truncate(buf.values.len() - n);
    let breaks = if present {
        was_open != Some(false)
    } else {
        was_open == Some(true)
    };
    if breaks {
        buf.t.push(t);
        buf.lengths.push(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_gate_leaves_one_empty_row_then_nothing() {
        let mut buf = ScalarBuf::default();
        let flights = [
            Flying::Vtol,
            Flying::TransitionRotorBorne,
            Flying::TransitionWingBorne,
            Flying::FixedWing,
            Flying::BackTransitionRotorBorne,
        ];
        for (k, f) in flights.into_iter().enumerate() {
            buf.push(&[k as f64, 10.0 + k as f64]);
            gate_row(&mut buf, k as f64, Gate::RotorBorne, f);
        }
        assert_eq!(buf.t, [0.0, 1.0, 2.0, 4.0]);
        assert_eq!(buf.lengths, [2, 2, 0, 2]);
        assert_eq!(buf.values, [0.0, 10.0, 1.0, 11.0, 4.0, 14.0]);
    }

    #[test]
    fn an_absent_reading_logs_nothing_until_it_has_been_given() {
        let mut buf = ScalarBuf::default();
        // None, None, Some, Some, None, None, Some.
        for (k, v) in [None, None, Some(1.0), Some(2.0), None, None, Some(3.0)]
            .into_iter()
            .enumerate()
        {
            match v {
                Some(x) => buf.push(&[x]),
                None => buf.push_absent(),
            }
            gate_row(&mut buf, k as f64, Gate::Always, Flying::Vtol);
        }
        assert_eq!(buf.t, [2.0, 3.0, 4.0, 6.0]);
        assert_eq!(buf.lengths, [1, 1, 0, 1]);
        assert_eq!(buf.values, [1.0, 2.0, 3.0]);
        let mut never = ScalarBuf::default();
        for k in 0..5 {
            never.push_absent();
            gate_row(&mut never, k as f64, Gate::Always, Flying::Vtol);
        }
        assert!(never.t.is_empty() && never.lengths.is_empty());
    }

    #[test]
    fn the_vtol_and_wing_loops_are_gated_the_rest_is_not() {
        for path in ROTOR_BORNE_PLOTS
            .into_iter()
            .chain(ROTOR_BORNE_ESTIMATE_PLOTS)
            .chain(WING_BORNE_PLOTS)
        {
            assert!(PLOTS.iter().any(|d| d.path == path), "{path}");
        }
        assert_eq!(Gate::of("plots/vtol/attitude"), Gate::RotorBorne);
        assert_eq!(Gate::of("plots/fixed_wing/roll_pitch"), Gate::WingBorne);
        assert_eq!(
            Gate::of("plots/estimate/attitude_vertical"),
            Gate::RotorBorne
        );
        for p in [
            "plots/estimate/attitude_euler",
            "plots/vtol/altitude",
            "plots/airspeed",
            "plots/actuators/tilt",
        ] {
            assert_eq!(Gate::of(p), Gate::Always);
        }
        assert!(!Gate::RotorBorne.open(Flying::Nothing));
        assert!(!Gate::WingBorne.open(Flying::Vtol));
    }
}
