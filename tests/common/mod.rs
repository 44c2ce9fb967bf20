//! The kit every integration test shares, so that a test states what it
//! checks and not how to get there: the built binary and its output
//! (`cli`), CSV files (`csv`), missions flown to the end (`flight`),
//! recordings read back by the Rerun reader (`rrd`) and mission text
//! (`text`).
#![allow(dead_code)]

pub mod cli;
pub mod csv;
pub mod flight;
pub mod rrd;
pub mod text;

use std::path::PathBuf;
use vskye_core::mission::Mission;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `missions/<name>` of the repository.
pub fn mission_path(name: &str) -> PathBuf {
    repo().join("missions").join(name)
}

/// The text of `missions/<name>`, for tests that edit a shipped mission.
pub fn mission_text(name: &str) -> String {
    let p = mission_path(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

pub fn mission_file(name: &str) -> Mission {
    Mission::load(&mission_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn mission_str(src: &str) -> Mission {
    Mission::from_toml(src, "test.toml", None).unwrap_or_else(|e| panic!("{e}"))
}
