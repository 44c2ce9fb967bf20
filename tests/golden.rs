//! The shipped calm-air missions fly bit-identically from commit to commit.
//!
//! Each mission's trajectory (time, full state, commanded and reached
//! actuators at every control step) is folded into a 64-bit FNV-1a hash of
//! the f64 bit patterns, and compared with `tests/golden/calm-missions.txt`.
//! Opt-in realism (turbulence, sensors, new control laws) must leave these
//! flights untouched; a change that has to move them regenerates the file
//! with `VSKYE_BLESS=1 cargo test --test golden` and says why in its commit
//! and in the README.

mod common;

use std::fmt::Write;

const MISSIONS: [&str; 8] = [
    "paper.toml",
    "vtol-steps.toml",
    "fixed-wing-circuit.toml",
    "level-cruise.toml",
    "vtol-steps-windy.toml",
    "takeoff.toml",
    "vtol-box.toml",
    "open-loop.toml",
];

fn fnv(h: &mut u64, bits: u64) {
    for b in bits.to_le_bytes() {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

/// (steps, hash) of one mission's flight.
fn fingerprint(name: &str) -> (usize, u64) {
    let samples = common::flight::fly_file(name).samples;
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for bits in common::flight::trajectory_bits(&samples) {
        fnv(&mut h, bits);
    }
    (samples.len(), h)
}

#[test]
fn calm_missions_fly_bit_identically() {
    let mut now = String::new();
    for m in MISSIONS {
        let (n, h) = fingerprint(m);
        writeln!(now, "{m} {n} {h:016x}").unwrap();
    }
    let path = common::repo().join("tests/golden/calm-missions.txt");
    if std::env::var_os("VSKYE_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(&path).expect("tests/golden/calm-missions.txt");
    assert_eq!(
        now, golden,
        "a calm-air mission no longer flies bit-identically (steps, hash per mission)"
    );
}
