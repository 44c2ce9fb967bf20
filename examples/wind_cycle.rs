//! Flies the full cycle of issue 11 (take-off at the origin, hover at 60 m
//! for 10 s, transition, a 600 m square at 60 m, back-transition, hover back
//! to 20 m over the pad, land) in steady wind from several directions and
//! prints what held: `cargo run --no-default-features --example wind_cycle
//! -- [SPEEDS] [DIRECTIONS] [EXTRA.toml]` (speeds comma-separated, m/s;
//! directions: how many, evenly spaced, the wind blowing *from* them).

use vskye_core::mission::Mission;
use vskye_core::sim::{Outcome, Simulation};
use vskye_core::telemetry::EventKind;

fn cycle(from_deg: f64, speed: f64, extra: &str) -> String {
    let (s, c) = from_deg.to_radians().sin_cos();
    // The air moves toward the opposite of where it comes from.
    let (wn, we) = (-speed * c, -speed * s);
    format!(
        r#"name = "cycle"
duration = 600
{extra}
[wind]
velocity_ned = [{wn}, {we}, 0.0]
[[phases]]
kind = "takeoff"
altitude_m = 60
climb_rate_m_s = 2.0
[[phases]]
kind = "vtol"
name = "hover"
waypoints = [{{ position_ned = [0.0, 0.0, -60.0], acceptance_radius_m = 3.0, hold_s = 10.0 }}]
[[phases]]
kind = "transition"
toward_ned = [300.0, 0.0, -60.0]
[[phases]]
kind = "fixed_wing"
waypoints = [
  {{ position_ned = [600.0, 0.0, -60.0] }},
  {{ position_ned = [600.0, 600.0, -60.0] }},
  {{ position_ned = [0.0, 600.0, -60.0] }},
  {{ position_ned = [0.0, 0.0, -60.0] }},
]
[[phases]]
kind = "back_transition"
[[phases]]
kind = "vtol"
name = "home"
speed_m_s = 3.0
waypoints = [{{ position_ned = [0.0, 0.0, -20.0], acceptance_radius_m = 1.5, hold_s = 3.0 }}]
[[phases]]
kind = "land"
"#
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let speeds: Vec<f64> = args
        .get(1)
        .map_or("8".into(), |s| s.clone())
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let ndir: usize = args.get(2).map_or(8, |s| s.parse().unwrap());
    let extra = args
        .get(3)
        .map(|p| std::fs::read_to_string(p).unwrap())
        .unwrap_or_default();
    for &w in &speeds {
        for k in 0..ndir {
            let from = 360.0 * k as f64 / ndir as f64;
            let src = cycle(from, w, &extra);
            let mission = match Mission::from_toml(&src, "cycle.toml", None) {
                Ok(m) => m,
                Err(e) => panic!("{e}"),
            };
            let mut sim = Simulation::new(mission).unwrap();
            let samples = sim.run_collect();
            let r = sim.report(0.0);
            let last = samples.last().unwrap();
            let p = last.state.p_ned;
            let td = r.touchdowns.last().copied().unwrap_or(f64::NAN);
            let phase = r.phases.last().map_or("-".to_string(), |p| p.name.clone());
            let tr: Vec<String> = r
                .transitions
                .iter()
                .map(|t| {
                    format!(
                        "{}:{:.1}m/{}",
                        &t.strategy[..4],
                        t.altitude_loss_m,
                        t.duration_s.map_or("-".into(), |d| format!("{d:.1}s"))
                    )
                })
                .collect();
            let fail = r
                .events
                .iter()
                .filter_map(|e| match &e.kind {
                    EventKind::Info { message }
                        if message.contains("FAIL") || message.contains("timed out") =>
                    {
                        Some(message.clone())
                    }
                    _ => None,
                })
                .next()
                .unwrap_or_default();
            if let Some(c) = &r.crash {
                println!("  crash: {c}");
            }
            let ok = r.outcome == Outcome::Completed && p.xy().norm() <= 3.0;
            println!(
                "W {w:4.1} from {from:5.1}: {:9} {} t {:6.1} s  last phase `{phase}`  end ({:7.1},{:7.1},{:6.1}) off {:6.1} m  td {td:.2} m/s  {}  {fail}",
                r.outcome.name(),
                if ok { "OK  " } else { "FAIL" },
                last.t,
                p.x,
                p.y,
                p.z,
                p.xy().norm(),
                tr.join(" "),
            );
            let _ = samples;
        }
    }
}
