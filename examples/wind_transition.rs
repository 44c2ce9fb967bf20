//! The transition alone from a hover at rest, in steady wind from several
//! directions: `cargo run --no-default-features --example wind_transition
//! -- [SPEEDS] [DIRECTIONS]`.

use vskye_core::mission::Mission;
use vskye_core::sim::Simulation;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let speeds: Vec<f64> = args
        .get(1)
        .map_or("8".into(), |s| s.clone())
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let ndir: usize = args.get(2).map_or(8, |s| s.parse().unwrap());
    for &w in &speeds {
        for k in 0..ndir {
            let from = 360.0 * k as f64 / ndir as f64;
            let (s, c) = from.to_radians().sin_cos();
            let src = format!(
                r#"duration = 60
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -60.0]
[wind]
velocity_ned = [{}, {}, 0.0]
[[phases]]
kind = "transition"
toward_ned = [300.0, 0.0, -60.0]
[[phases]]
kind = "fixed_wing"
waypoints = [{{ position_ned = [600.0, 0.0, -60.0] }}]
"#,
                -w * c,
                -w * s
            );
            let mission = Mission::from_toml(&src, "t.toml", None).unwrap();
            let mut sim = Simulation::new(mission).unwrap();
            let samples = sim.run_collect();
            let r = sim.report(0.0);
            let t = &r.transitions[0];
            let minz = samples
                .iter()
                .map(|s| -s.state.p_ned.z)
                .fold(f64::INFINITY, f64::min);
            let maxa = samples
                .iter()
                .filter(|s| s.airspeed > 3.0)
                .map(|s| s.alpha.abs().to_degrees())
                .fold(0.0, f64::max);
            println!(
                "W {w:4.1} from {from:5.1}: {:9} loss {:5.2} m dur {} min alt {minz:.1} peak|α| {maxa:.0}° end airspeed {:.1}",
                r.outcome.name(),
                t.altitude_loss_m,
                t.duration_s.map_or("-".into(), |d| format!("{d:.1}s")),
                t.end_airspeed_m_s
            );
        }
    }
}
