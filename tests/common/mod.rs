//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use vskye_viz::mission::Mission;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn mission_file(name: &str) -> Mission {
    Mission::load(&repo().join("missions").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn mission_str(src: &str) -> Mission {
    Mission::from_toml(src, "test.toml", None).unwrap_or_else(|e| panic!("{e}"))
}
