//! What the default transition corridor costs to compute — the logger does
//! it once per recording: `cargo run --example corridor_cost` (dev
//! profile, as the tests build it; `--release` for the release figure).
//! Prints the wall time of three computations and the corridor's size.

use std::time::Instant;
use vskye_core::params::Airframe;
use vskye_core::trim::default_corridor;

fn main() {
    let af = Airframe::default();
    for _ in 0..3 {
        let start = Instant::now();
        let cols = default_corridor(&af);
        let s = start.elapsed().as_secs_f64();
        let cells: usize = cols.iter().map(|c| c.cells.len()).sum();
        let trims: usize = cols.iter().map(|c| c.trims.len()).sum();
        println!(
            "default_corridor: {s:.3} s wall ({} airspeeds, {cells} cells, {trims} trims)",
            cols.len()
        );
    }
}
