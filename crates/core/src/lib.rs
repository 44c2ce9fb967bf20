//! vskye-core: the V-Skye bi-rotor tilt-rotor tail-sitter in a 6-DoF
//! simulation, with the paper's cascade PIDs and missions from TOML; no
//! terminal, no viewer, no command line.
//!
//! Physics modules are pure functions of state and input
//! (`frames`, `aerodynamics`, `rotors`, `dynamics`); `autopilot` holds the
//! flight controllers, built from `control`'s blocks; `sim` steps plant
//! and controller; `run`'s threads only move data. The Rerun logger is the
//! `vskye-logger` crate, the command line (flags, terminal, progress bars,
//! exit status) the `vskye-viz` binary.

#![warn(missing_docs)]

pub mod aerodynamics;
pub mod atmosphere;
pub mod autopilot;
pub mod campaign;
pub mod control;
pub mod detection;
pub mod dynamics;
pub mod estimator;
mod fastmath;
pub mod faults;
pub mod frames;
pub mod keyboard;
pub mod linear;
pub mod metrics;
pub mod mission;
pub mod params;
pub mod plan;
pub mod problem;
pub mod rng;
pub mod rotors;
pub mod run;
pub mod sensors;
pub mod setpoint;
pub mod sim;
pub mod spectra;
pub mod telemetry;
pub mod trim;
