//! The whole cycle of `missions/windy-cycle.toml` (issue 20) in a mean
//! wind from 8 directions, in its light (or moderate) Dryden turbulence,
//! on sensors or on the true state, with the default autopilot (the
//! mission's `[controller.wind]` table removed), and what held:
//! `cargo run --no-default-features --example wind_sensors -- SPEEDS SEEDS
//! [sensors|truth] [light|moderate] [CSV_DIR]` (speeds comma-separated,
//! m/s; seeds 1..=SEEDS; the environment's `EXTRA` is appended to each
//! mission, e.g. `EXTRA=$'[controller.wind]\ntouchdown_height_m = 1.5'`). A flight counts when it completes without a
//! crash, touches down at ≤ 1.5 m/s, within 5 m of the pad. With CSV_DIR
//! each flight's samples go to `CSV_DIR/w<speed>-d<from>-s<seed>.csv`
//! (a subset of the CLI's columns: enough to read a failure).

use std::fmt::Write as _;
use vskye_core::mission::Mission;
use vskye_core::sim::{Outcome, Simulation};

/// The shipped cycle with wind `speed` m/s from `from_deg`, `seed`, the
/// sensors on or off, the turbulence `level`, the default autopilot.
fn cycle(speed: f64, from_deg: f64, seed: u64, sensors: bool, level: &str) -> Mission {
    let src = std::fs::read_to_string("missions/windy-cycle.toml").expect("run from the root");
    let (s, c) = from_deg.to_radians().sin_cos();
    let wind = format!("velocity_ned = [{}, {}, 0.0]", -speed * c, -speed * s);
    let mut src = src
        .replace("velocity_ned = [-4.0, 6.928, 0.0]", &wind)
        .replace(
            "turbulence = \"light\"",
            &format!("turbulence = \"{level}\""),
        );
    let table = src
        .find("[controller.wind]")
        .expect("the mission's wind table");
    let end = table + src[table..].find("\n\n").expect("a blank line after it");
    src.replace_range(table..end, "");
    let head = if sensors {
        format!("seed = {seed}\n[sensors]\nenabled = true\n")
    } else {
        format!("seed = {seed}\n")
    };
    // Top-level keys must precede the first table: prepend `seed`, and the
    // `[sensors]` table after every top-level key (before `[initial]`).
    let at = src.find("[initial]").expect("an [initial] table");
    src.insert_str(at, &head[head.find('[').unwrap_or(head.len())..]);
    // `EXTRA`: TOML tables appended to every mission (experiments).
    let extra = std::env::var("EXTRA").unwrap_or_default();
    let src = format!("seed = {seed}\n{src}\n{extra}\n");
    Mission::from_toml(&src, "windy-cycle.toml", None).unwrap_or_else(|e| panic!("{e}"))
}

struct Result {
    line: String,
    ok: bool,
    crashed: bool,
}

fn fly(speed: f64, from: f64, seed: u64, sensors: bool, level: &str, csv: Option<&str>) -> Result {
    let mut sim = Simulation::new(cycle(speed, from, seed, sensors, level)).unwrap();
    let samples = sim.run_collect();
    let r = sim.report(0.0);
    let p = samples.last().unwrap().state.p_ned;
    let td = r.touchdowns.last().copied().unwrap_or(f64::NAN);
    let off = p.xy().norm();
    let crashed = r.crash.is_some();
    let ok = r.outcome == Outcome::Completed && !crashed && td <= 1.5 && off <= 5.0;
    if let Some(dir) = csv {
        let mut out = String::from(
            "t,mode,x,y,z,airspeed,alpha,airspeed_est,alpha_est,airspeed_valid,z_est,wind_n,wind_e,wind_n_est,wind_e_est\n",
        );
        for s in &samples {
            let w = s.wind.total_ned();
            let (ae, al, av, ze, we) =
                s.sensed
                    .as_ref()
                    .map_or((f64::NAN, f64::NAN, 0, f64::NAN, None), |e| {
                        (
                            e.airspeed_m_s,
                            e.alpha_rad,
                            u8::from(e.airspeed_valid),
                            e.p_ned.z,
                            e.wind_ned_est,
                        )
                    });
            let we = we.unwrap_or(nalgebra::Vector3::repeat(f64::NAN));
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{ae},{al},{av},{ze},{},{},{},{}",
                s.t,
                s.mode.name(),
                s.state.p_ned.x,
                s.state.p_ned.y,
                s.state.p_ned.z,
                s.airspeed,
                s.alpha,
                w.x,
                w.y,
                we.x,
                we.y
            );
        }
        let path = format!("{dir}/w{speed}-d{from}-s{seed}.csv");
        std::fs::write(&path, out).unwrap();
    }
    let phase = r.phases.last().map_or(String::new(), |p| p.name.clone());
    Result {
        line: format!(
            "{speed:4.1} m/s from {from:5.1} seed {seed}: {} `{phase}` {:9} off {off:5.2} m td {td:.2} m/s {}",
            if ok { "OK  " } else { "FAIL" },
            r.outcome.name(),
            r.crash.unwrap_or_default()
        ),
        ok,
        crashed,
    }
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let speeds: Vec<f64> = a
        .first()
        .map_or("8", |s| s.as_str())
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let seeds: u64 = a.get(1).map_or(2, |s| s.parse().unwrap());
    let sensors = a.get(2).is_none_or(|s| s != "truth");
    let level = a.get(3).map_or("light", |s| s.as_str()).to_string();
    let csv = a.get(4).cloned();
    for &speed in &speeds {
        let runs: Vec<(f64, u64)> = (0..8)
            .flat_map(|k| (1..=seeds).map(move |s| (45.0 * k as f64, s)))
            .collect();
        // Two threads: the machine is shared.
        let results: Vec<Result> = std::thread::scope(|sc| {
            let (a, b) = runs.split_at(runs.len() / 2);
            let level = &level;
            let csv = csv.as_deref();
            let h: Vec<_> = [a, b]
                .into_iter()
                .map(|part| {
                    sc.spawn(move || {
                        part.iter()
                            .map(|&(from, seed)| fly(speed, from, seed, sensors, level, csv))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            h.into_iter().flat_map(|h| h.join().unwrap()).collect()
        });
        let mut by_dir = [0u32; 8];
        for (r, (from, _)) in results.iter().zip(&runs) {
            println!("{}", r.line);
            by_dir[(*from / 45.0) as usize] += r.ok as u32;
        }
        let ok = results.iter().filter(|r| r.ok).count();
        let crashed = results.iter().filter(|r| r.crashed).count();
        println!(
            "{speed} m/s {level} on {}: {ok}/{} ok, {crashed} crashed; by direction 0..315: {by_dir:?}",
            if sensors { "sensors" } else { "the true state" },
            results.len()
        );
    }
}
