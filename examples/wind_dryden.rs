//! The full cycle of `missions/windy-cycle.toml` in a mean wind with the
//! atmosphere module's MIL-F-8785C Dryden turbulence, driven from here the
//! way the module's doc says the simulation will (one `wind_ned` per
//! control step, held over its RK4 substeps) until it is wired in:
//! `cargo run --no-default-features --example wind_dryden -- SPEED LEVEL
//! SEEDS` (LEVEL light, moderate or severe).

use vskye_core::atmosphere::{Atmosphere, TurbulenceLevel, WindSpec};
use vskye_core::mission::Mission;
use vskye_core::sim::{Outcome, Simulation};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let speed: f64 = a[0].parse().unwrap();
    let level = match a[1].as_str() {
        "light" => TurbulenceLevel::Light,
        "moderate" => TurbulenceLevel::Moderate,
        _ => TurbulenceLevel::Severe,
    };
    let seeds: u64 = a[2].parse().unwrap();
    let src = std::fs::read_to_string(
        std::env::var("CYCLE").unwrap_or("missions/windy-cycle.toml".into()),
    )
    .unwrap();
    let (mut ok_count, mut runs) = (0, 0);
    for k in 0..8 {
        let from = 45.0 * k as f64;
        for seed in 0..seeds {
            let (s, c) = f64::to_radians(from).sin_cos();
            let spec = WindSpec {
                velocity_ned: [-speed * c, -speed * s, 0.0],
                turbulence: Some(level),
                ..WindSpec::default()
            };
            let mut atmo = Atmosphere::new(&spec, seed);
            let m = Mission::from_toml(&src, "w.toml", None).unwrap();
            let mut sim = Simulation::new(m).unwrap();
            let ts = sim.control_period();
            let mut last = None;
            while !sim.finished() {
                let st = sim.plant.state;
                let v = st.attitude() * st.v_body;
                sim.plant.wind_ned = atmo.wind_ned(sim.time(), ts, &st.p_ned, &v).total_ned();
                last = Some(sim.step().sample);
            }
            let r = sim.report(0.0);
            let p = last.unwrap().state.p_ned;
            let td = r.touchdowns.last().copied().unwrap_or(f64::NAN);
            let ok = r.outcome == Outcome::Completed && p.xy().norm() <= 3.0 && td < 3.0;
            runs += 1;
            ok_count += ok as u32;
            let phase = r.phases.last().map_or(String::new(), |p| p.name.clone());
            println!(
                "from {from:5.1} seed {seed}: {} `{phase}` {:9} off {:5.2} m td {td:.2} m/s {}",
                if ok { "OK  " } else { "FAIL" },
                r.outcome.name(),
                p.xy().norm(),
                r.crash.unwrap_or_default()
            );
        }
    }
    println!("{ok_count}/{runs} complete within 3 m");
}
