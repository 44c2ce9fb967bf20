//! The transition corridor is computed, not drawn: its level-flight points
//! are what `vskye-viz trim` prints at the same airspeed.

mod common;

use common::cli::{bin, run_ok};
use vskye_core::params::Airframe;
use vskye_core::trim::{default_corridor, Branch};

/// (α = θ deg, λ rad, δ) of the level-flight trim `vskye-viz trim --airspeed V` prints.
fn cli_level_trim(v: f64) -> (f64, f64, f64) {
    let text = run_ok(bin().args(["trim", "--airspeed", &v.to_string()]));
    let level = text
        .split("Level flight at")
        .nth(1)
        .unwrap_or_else(|| panic!("no level-flight section: {text}"));
    let field = |name: &str| -> f64 {
        let line = level
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no `{name}` in {level}"));
        line.trim_start()[name.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap_or_else(|e| panic!("`{line}`: {e}"))
    };
    (field("α = θ"), field("tilt λ_R = λ_L"), field("throttle δ"))
}

#[test]
fn the_corridor_trim_line_is_the_trim_solvers_at_the_same_airspeed() {
    let cols = default_corridor(&Airframe::default());
    for v in [10.0, 12.0, 14.0, 18.0] {
        let (alpha_deg, lambda, delta) = cli_level_trim(v);
        let col = cols
            .iter()
            .find(|c| (c.airspeed_m_s - v).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no corridor column at {v} m/s"));
        let trim = col
            .trims
            .iter()
            .filter(|c| c.branch == Branch::Pushing)
            .min_by(|a, b| {
                let d = |c: &&vskye_core::trim::CorridorCell| {
                    (c.pitch_rad.to_degrees() - alpha_deg).abs()
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap_or_else(|| panic!("no pushing trim at {v} m/s: {:?}", col.trims));
        // The CLI prints 3 decimals of degrees and 4 of radians and throttle.
        assert!(
            (trim.pitch_rad.to_degrees() - alpha_deg).abs() <= 0.0005 + 1e-9,
            "{v} m/s: pitch {} vs {alpha_deg} deg",
            trim.pitch_rad.to_degrees()
        );
        assert!(
            (trim.lambda_rad - lambda).abs() <= 0.00005 + 1e-9,
            "{v} m/s: tilt {} vs {lambda}",
            trim.lambda_rad
        );
        assert!(
            (trim.delta - delta).abs() <= 0.00005 + 1e-9,
            "{v} m/s: throttle {} vs {delta}",
            trim.delta
        );
        assert!(trim.accel_along_m_s2.abs() < 1e-9);
        // The trim is inside the corridor's band at that airspeed.
        let (lo, hi) = col.pitch_range_rad().unwrap();
        assert!(lo <= trim.pitch_rad && trim.pitch_rad <= hi);
    }
}
