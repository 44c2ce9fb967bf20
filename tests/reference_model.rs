//! The flight model against an independent transcription of
//! vskye-model.md §1-3 (`tests/reference/vskye_model.py`, pure Python,
//! written from the document alone), on open-loop runs: the same equations
//! integrated the same way must give the same trajectory to round-off.
//! A sign, a lever arm or a coefficient wrong in either shows up as a
//! difference of order one; the 1e-9 bound leaves room only for the order
//! in which floating-point sums are taken (measured: ≤ 5e-13).

mod common;

use std::process::Command;
use vskye_core::mission::Mission;

/// The Python model's CSV: header, then t,x,y,z,u,v,w,q0..q3,p,q,r rows.
fn python_run(mission: &std::path::Path) -> Option<Vec<[f64; 14]>> {
    let script = common::repo().join("tests/reference/vskye_model.py");
    let out = match Command::new("python3").arg(&script).arg(mission).output() {
        Ok(out) => out,
        Err(e) => {
            // CI sets VSKYE_REQUIRE_PYTHON so that a missing python3 fails there.
            assert!(
                std::env::var_os("VSKYE_REQUIRE_PYTHON").is_none(),
                "python3 is required (VSKYE_REQUIRE_PYTHON is set): {e}"
            );
            eprintln!("python3 not found ({e}): skipping the reference-model comparison");
            return None;
        }
    };
    assert!(
        out.status.success(),
        "reference model failed on {}: {}",
        mission.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,x,y,z,u,v,w,q0,q1,q2,q3,p,q,r"),
        "reference model header"
    );
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            <[f64; 14]>::try_from(v).unwrap()
        })
        .collect();
    Some(rows)
}

fn compare(relative: &str) {
    let path = common::repo().join(relative);
    let Some(reference) = python_run(&path) else {
        return;
    };
    let mission = Mission::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(!mission.open_loop.is_empty(), "{relative} is not open-loop");
    let samples = common::flight::fly(mission).samples;
    assert_eq!(samples.len(), reference.len(), "{relative}: rows");
    let names = [
        "x", "y", "z", "u", "v", "w", "q0", "q1", "q2", "q3", "p", "q", "r",
    ];
    let mut worst = (0.0, 0.0, "");
    for (s, r) in samples.iter().zip(&reference) {
        assert!(
            (s.t - r[0]).abs() < 1e-12,
            "{relative}: t {} vs {}",
            s.t,
            r[0]
        );
        let st = &s.state;
        let ours = [
            st.p_ned.x,
            st.p_ned.y,
            st.p_ned.z,
            st.v_body.x,
            st.v_body.y,
            st.v_body.z,
            st.q.w,
            st.q.i,
            st.q.j,
            st.q.k,
            st.w_body.x,
            st.w_body.y,
            st.w_body.z,
        ];
        for ((name, a), b) in names.iter().zip(ours).zip(&r[1..]) {
            let d = (a - b).abs() / b.abs().max(1.0);
            if d > worst.0 {
                worst = (d, s.t, name);
            }
        }
    }
    eprintln!(
        "{relative}: largest difference {:.1e} ({} at t = {} s)",
        worst.0, worst.2, worst.1
    );
    assert!(
        worst.0 < 1e-9,
        "{relative}: {} differs by {:.3e} at t = {} s",
        worst.2,
        worst.0,
        worst.1
    );
    // The run must have gone somewhere: a comparison of two resting states
    // would prove little.
    let moved = (samples.last().unwrap().state.p_ned - samples[0].state.p_ned).norm();
    assert!(moved > 1.0, "{relative}: moved only {moved} m");
}

/// The shipped validation run: hover throttle, a collective-tilt pulse and
/// a differential-throttle pulse, calm air.
#[test]
fn open_loop_mission_matches_the_independent_model() {
    compare("missions/open-loop.toml");
}

/// Tumbling and side-slipping in wind, large reversing asymmetric inputs:
/// post-stall, flow from behind (α to 124°), reaction torques, Ixz.
#[test]
fn aggressive_run_in_wind_matches_the_independent_model() {
    compare("tests/reference/aggressive.toml");
}

/// The build imperfections (per-rotor thrust factors, servo zero errors,
/// a lateral CG offset) set to non-default values, in wind, with
/// asymmetric and reversing inputs.
#[test]
fn imperfect_airframe_matches_the_independent_model() {
    compare("tests/reference/imperfect.toml");
}
