//! The wind each rotor-borne manoeuvre holds, by the direction it comes
//! from relative to the heading (0° = from where the back faces, i.e. the
//! transition direction; 90° = from the right wing tip), with the wind
//! laws off and on: `cargo run --no-default-features --example
//! wind_envelope`. Prints a markdown table: the largest steady wind (m/s,
//! 1 m/s steps up to 14) below which every speed held.
//!
//! - hover: from rest at 30 m, within 3 m of the point for the last 40 s
//!   of a 60 s flight;
//! - transition: from rest at 60 m toward the heading, completes with
//!   < 10 m lost;
//! - back-transition: from 15 m/s level flight on the heading at 60 m,
//!   completes, then lands softly;
//! - landing: from rest at 20 m, touches down softly within 3 m.

use vskye_core::mission::Mission;
use vskye_core::sim::{Outcome, Simulation};

const MANOEUVRES: [&str; 4] = ["hover", "transition", "back-transition", "landing"];

fn mission(which: &str, wind: [f64; 2], laws: bool) -> String {
    let laws = if laws {
        "[controller.wind]\nenabled = true\n"
    } else {
        ""
    };
    let body = match which {
        "hover" => {
            r#"duration = 60
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -30.0]
[[phases]]
kind = "vtol"
waypoints = [{ position_ned = [0.0, 0.0, -30.0], acceptance_radius_m = 3.0, hold_s = 40.0 }]
"#
        }
        "transition" => {
            r#"duration = 40
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -60.0]
[[phases]]
kind = "transition"
toward_ned = [300.0, 0.0, -60.0]
timeout_s = 20.0
[[phases]]
kind = "fixed_wing"
waypoints = [{ position_ned = [2000.0, 0.0, -60.0] }]
"#
        }
        "back-transition" => {
            r#"duration = 200
[initial]
kind = "level"
position_ned = [0.0, 0.0, -60.0]
airspeed_m_s = 15.0
[[phases]]
kind = "back_transition"
[[phases]]
kind = "land"
"#
        }
        _ => {
            r#"duration = 60
[initial]
kind = "hover"
position_ned = [0.0, 0.0, -20.0]
[[phases]]
kind = "land"
"#
        }
    };
    format!(
        "{body}{laws}[wind]\nvelocity_ned = [{}, {}, 0.0]\n",
        wind[0], wind[1]
    )
}

fn holds(which: &str, from_deg: f64, speed: f64, laws: bool) -> bool {
    let (s, c) = from_deg.to_radians().sin_cos();
    let src = mission(which, [-speed * c, -speed * s], laws);
    let m = Mission::from_toml(&src, "envelope.toml", None).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulation::new(m).unwrap();
    let samples = sim.run_collect();
    let r = sim.report(0.0);
    let last = samples.last().unwrap().state.p_ned;
    match which {
        "hover" => r.outcome == Outcome::Completed,
        "transition" => r.transitions.first().is_some_and(|t| {
            t.completed_s.is_some() && t.altitude_loss_m < 10.0 && r.crash.is_none()
        }),
        "back-transition" => r.outcome == Outcome::Completed,
        _ => r.outcome == Outcome::Completed && last.xy().norm() <= 3.0,
    }
}

fn main() {
    println!("| manoeuvre | laws | 0° | 45° | 90° | 135° | 180° | 225° | 270° | 315° |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for which in MANOEUVRES {
        for laws in [false, true] {
            let mut row = format!("| {which} | {} |", if laws { "on" } else { "off" });
            for k in 0..8 {
                let from = 45.0 * k as f64;
                let mut held = 0;
                for v in 1..=14 {
                    if holds(which, from, v as f64, laws) {
                        held = v;
                    } else {
                        break;
                    }
                }
                row += &format!(" {held} |");
            }
            println!("{row}");
        }
    }
}
