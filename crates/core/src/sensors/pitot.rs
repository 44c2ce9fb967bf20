//! Pitot-static probe along the nose axis X_B: it reads the dynamic
//! pressure of the air-velocity component along the nose,
//! Δp = ½ ρ u_a |u_a| + offset + n (u_a = v_air_body.x; the PX4 and
//! ArduPilot models), i.e. the probe-axis component only.
//!
//! What that means on a tail-sitter: hovering nose down, X_B points down,
//! so the probe reads the *descent* air speed (air coming up from below);
//! climbing, the flow arrives from behind and Δp is negative (the
//! bidirectional ±1 psi sensor reports it; the airspeed derived from it is
//! 0); flow from the side (translation in hover) reads ≈ 0. A plain probe
//! is good to ~10° flow angle and badly wrong beyond ~20°: the estimator
//! flags airspeed invalid there. The rotor slipstream is not modelled.

use super::STREAM_PITOT;
use super::{normal, sensor_rng};
use super::{Measure, Periodic, Truth};
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use serde::{Deserialize, Serialize};

/// `[sensors.pitot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitotParams {
    /// Sample rate (Hz): 50, one per control step (a choice; the MS4525DO
    /// converts at up to 1 kHz).
    pub rate_hz: f64,
    /// White noise σ on Δp (Pa): 1.0, as PX4's `sensor_airspeed_sim`
    /// (MS4525DO ±1 psi: ≈1.05 Pa per count; noise not published). 1 Pa
    /// is 0.05 m/s at 15 m/s, 0.27 m/s at 3 m/s.
    pub noise_pa: f64,
    /// Constant offset (Pa); users report offset drift on the MS4525DO.
    pub offset_pa: f64,
    /// Air density (kg/m³) of the true dynamic pressure.
    pub rho_kg_m3: f64,
}

impl Default for PitotParams {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            noise_pa: 1.0,
            offset_pa: 0.0,
            rho_kg_m3: 1.225,
        }
    }
}

impl Validate for PitotParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[rate_hz], non_negative[noise_pa], finite[offset_pa], positive[rho_kg_m3]);
    }
}

/// One pitot sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitotSample {
    /// Sample time (s).
    pub t_s: f64,
    /// Differential pressure (Pa), signed: negative for flow from behind.
    pub dp_pa: f64,
}

impl PitotSample {
    /// Indicated airspeed (m/s) at density `rho`: √(2 Δp / ρ) for Δp > 0,
    /// 0 otherwise (reversed or no flow).
    pub fn airspeed_m_s(&self, rho_kg_m3: f64) -> f64 {
        (2.0 * self.dp_pa.max(0.0) / rho_kg_m3).sqrt()
    }
}

/// The pitot, sampled at `rate_hz`.
pub type Pitot = Periodic<PitotModel>;

/// What the pitot measures: the dynamic pressure with offset and noise.
#[derive(Debug, Clone)]
pub struct PitotModel {
    p: PitotParams,
    rng: StreamRng,
}

impl Pitot {
    /// The pitot of `p`, its noise from the mission `seed`.
    pub fn new(p: &PitotParams, seed: u64) -> Self {
        let model = PitotModel {
            p: p.clone(),
            rng: sensor_rng(seed, STREAM_PITOT),
        };
        Periodic::at_rate(p.rate_hz, model)
    }
}

impl Measure for PitotModel {
    type Sample = PitotSample;

    fn measure(&mut self, truth: &Truth) -> PitotSample {
        let u = truth.v_air_body.x;
        PitotSample {
            t_s: truth.t_s,
            dp_pa: 0.5 * self.p.rho_kg_m3 * u * u.abs()
                + self.p.offset_pa
                + self.p.noise_pa * normal(&mut self.rng),
        }
    }
}
