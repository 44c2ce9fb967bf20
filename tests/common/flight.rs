//! Closed-loop flights: a mission loaded (by file name or text), flown to
//! its end in the library, its samples and its report.

use vskye_core::mission::Mission;
use vskye_core::sim::{Report, Simulation};
use vskye_core::telemetry::Sample;

/// A mission flown to the end: every control step's sample, and the report.
pub struct Flight {
    pub samples: Vec<Sample>,
    pub report: Report,
}

pub fn fly(m: Mission) -> Flight {
    let mut sim = Simulation::new(m).unwrap_or_else(|e| panic!("{e}"));
    let samples = sim.run_collect();
    Flight {
        samples,
        report: sim.report(0.0),
    }
}

/// `missions/<name>` flown.
pub fn fly_file(name: &str) -> Flight {
    fly(super::mission_file(name))
}

/// A mission text flown.
pub fn fly_text(src: &str) -> Flight {
    fly(super::mission_str(src))
}

/// Only the report: the samples are not kept (long flights in parallel).
pub fn report_of(m: Mission) -> Report {
    let mut sim = Simulation::new(m).unwrap_or_else(|e| panic!("{e}"));
    while !sim.finished() {
        sim.step();
    }
    sim.report(0.0)
}

/// The trajectory as bits, step by step: time, position, body velocity and
/// rates, quaternion, then the commanded and the reached actuators.
pub fn trajectory_bits(samples: &[Sample]) -> Vec<u64> {
    samples
        .iter()
        .flat_map(|s| {
            let st = &s.state;
            let mut v: Vec<f64> = vec![s.t];
            v.extend(
                st.p_ned
                    .iter()
                    .chain(st.v_body.iter())
                    .chain(st.w_body.iter()),
            );
            v.extend(st.q.coords.iter());
            for a in [&s.cmd, &s.actual] {
                v.extend([a.delta_r, a.delta_l, a.lambda_r, a.lambda_l]);
            }
            v.into_iter().map(f64::to_bits).collect::<Vec<_>>()
        })
        .collect()
}
