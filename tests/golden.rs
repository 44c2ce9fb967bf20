//! The shipped missions fly bit-identically from commit to commit.
//!
//! Each mission's trajectory (time, full state, commanded and reached
//! actuators at every control step) is folded into a 64-bit FNV-1a hash of
//! the f64 bit patterns, and compared with a file under `tests/golden/`:
//! `calm-missions.txt` for the calm missions on the true state,
//! `realistic-missions.txt` for the seeded ones (turbulence, sensors, the
//! wind laws) and the missions added since. Opt-in realism must leave the
//! calm flights untouched; a change that has to move any of them
//! regenerates the file with `VSKYE_BLESS=1 cargo test --test golden` and
//! says why in its commit and in the README.

mod common;

use std::fmt::Write;

const CALM: [&str; 8] = [
    "paper.toml",
    "vtol-steps.toml",
    "fixed-wing-circuit.toml",
    "level-cruise.toml",
    "vtol-steps-windy.toml",
    "takeoff.toml",
    "vtol-box.toml",
    "open-loop.toml",
];

/// Seeded (turbulence, sensor noise) and the remaining shipped missions,
/// each with the seed it names.
const REALISTIC: [&str; 6] = [
    "paper-turbulent.toml",
    "paper-sensors.toml",
    "paper-sensors-turbulent.toml",
    "windy-cycle.toml",
    "paper-complete.toml",
    "hover.toml",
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

/// Flies `missions` (in parallel) and compares their fingerprints with
/// `tests/golden/<file>`, or writes it with `VSKYE_BLESS` set.
fn check(missions: &[&str], file: &str, what: &str) {
    let prints: Vec<(usize, u64)> = std::thread::scope(|s| {
        let hs: Vec<_> = missions
            .iter()
            .map(|m| s.spawn(move || fingerprint(m)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut now = String::new();
    for (m, (n, h)) in missions.iter().zip(prints) {
        writeln!(now, "{m} {n} {h:016x}").unwrap();
    }
    let path = common::repo().join("tests/golden").join(file);
    if std::env::var_os("VSKYE_BLESS").is_some() {
        std::fs::write(&path, &now).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
    assert_eq!(
        now, golden,
        "a {what} mission no longer flies bit-identically (steps, hash per mission)"
    );
}

#[test]
fn calm_missions_fly_bit_identically() {
    check(&CALM, "calm-missions.txt", "calm-air");
}

#[test]
fn seeded_and_remaining_missions_fly_bit_identically() {
    check(&REALISTIC, "realistic-missions.txt", "seeded or realistic");
}

/// Every shipped mission is in one of the two lists.
#[test]
fn every_shipped_mission_is_golden() {
    let dir = common::repo().join("missions");
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".toml") {
            assert!(
                CALM.contains(&name.as_str()) || REALISTIC.contains(&name.as_str()),
                "missions/{name} has no golden fingerprint"
            );
        }
    }
}
