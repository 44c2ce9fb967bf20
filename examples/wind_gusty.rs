//! The full cycle with a crude turbulence stand-in (until the atmosphere
//! module is wired in): each horizontal wind component gets a first-order
//! Gauss-Markov process (σ, τ) on top of the mean, the vertical σ/2.
//! `cargo run --no-default-features --example wind_gusty -- SPEED SIGMA
//! TAU SEEDS`.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use vskye_core::mission::Mission;
use vskye_core::sim::{Outcome, Simulation};

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (speed, sigma, tau, seeds) = (a[0], a[1], a[2], a[3] as u64);
    let src = std::fs::read_to_string("missions/windy-cycle.toml").unwrap();
    for k in 0..8 {
        let from = 45.0 * k as f64;
        for seed in 0..seeds {
            let (s, c) = f64::to_radians(from).sin_cos();
            let mean = nalgebra::Vector3::new(-speed * c, -speed * s, 0.0);
            let m = Mission::from_toml(&src, "w.toml", None).unwrap();
            let mut sim = Simulation::new(m).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let n = Normal::new(0.0, 1.0).unwrap();
            let ts = sim.control_period();
            let phi = (-ts / tau).exp();
            let q = (1.0 - phi * phi).sqrt();
            let mut g = nalgebra::Vector3::<f64>::zeros();
            let mut last = None;
            let mut max_lean: f64 = 0.0;
            while !sim.finished() {
                for i in 0..3 {
                    let sd = if i == 2 { 0.5 * sigma } else { sigma };
                    g[i] = phi * g[i] + q * sd * n.sample(&mut rng);
                }
                sim.plant.wind_ned = mean + g;
                let out = sim.step();
                let v = out.sample.vertical;
                if out.sample.state.p_ned.z > -5.0
                    && !out.sample.on_ground
                    && out.sample.mode == vskye_core::telemetry::Mode::Landing
                {
                    max_lean = max_lean.max(v.theta_v.hypot(v.psi_v));
                }
                last = Some(out.sample);
            }
            let r = sim.report(0.0);
            let p = last.unwrap().state.p_ned;
            let td = r.touchdowns.last().copied().unwrap_or(f64::NAN);
            let ok = r.outcome == Outcome::Completed && p.xy().norm() <= 3.0;
            let phase = r.phases.last().map_or(String::new(), |p| p.name.clone());
            println!(
                "from {from:5.1} seed {seed}: `{phase}` {} {:9} off {:5.2} m td {td:.2} m/s, lean below 5 m ≤ {:.1}° {}",
                if ok { "OK  " } else { "FAIL" },
                r.outcome.name(),
                p.xy().norm(),
                max_lean.to_degrees(),
                r.crash.unwrap_or_default()
            );
        }
    }
}
