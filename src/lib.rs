//! vskye-viz: the V-Skye bi-rotor tilt-rotor tail-sitter in a 6-DoF
//! simulation, with the paper's cascade PIDs, missions from TOML, and a
//! Rerun logger.
//!
//! Physics modules are pure functions of state and input
//! (`frames`, `aerodynamics`, `rotors`, `dynamics`); control modules hold
//! only their loop memories (`control`, `vtol`, `fixed_wing`); `sim` steps plant
//! and controller; `run`'s threads only move data. The command line (flags,
//! terminal, exit status) is the binary's `src/cli/`.

pub mod aerodynamics;
pub mod atmosphere;
pub mod autopilot;
pub mod back_transition;
pub mod campaign;
pub mod control;
pub mod dynamics;
pub mod estimator;
mod fastmath;
pub mod fixed_wing;
pub mod frames;
pub mod gains;
pub mod keyboard;
pub mod landing;
pub mod linear;
#[cfg(feature = "viz")]
pub mod logger;
pub mod metrics;
pub mod mission;
pub mod params;
pub mod plan;
pub mod rng;
pub mod rotors;
pub mod run;
pub mod sensors;
pub mod setpoint;
pub mod sim;
pub mod telemetry;
pub mod transition;
pub mod trim;
pub mod vtol;
pub mod wind;
