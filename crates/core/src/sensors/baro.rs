//! Barometer: ISA static pressure at the CG's altitude, plus a constant
//! offset, a slow first-order Gauss-Markov drift and white noise. The pad
//! (NED origin) is at `ground_pressure_pa`.

use super::{normal, sensor_rng};
use super::{Measure, Periodic, Truth};
use super::{GRAVITY_M_S2, STREAM_BARO};
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use serde::{Deserialize, Serialize};

/// ISA troposphere: sea-level temperature (K), lapse rate (K/m), and the
/// exponent g M / (R L) (PX4 `sensor_baro_sim` uses 288 K, 0.0065, 5.256).
const ISA_T0_K: f64 = 288.15;
const ISA_LAPSE_K_M: f64 = 0.0065;
const ISA_EXPONENT: f64 = 5.255_88;

/// ISA pressure (Pa) at `h_m` above a point at `p0_pa`.
pub fn isa_pressure_pa(h_m: f64, p0_pa: f64) -> f64 {
    p0_pa * (1.0 - ISA_LAPSE_K_M * h_m / ISA_T0_K).powf(ISA_EXPONENT)
}

/// Inverse of `isa_pressure_pa`: altitude (m) above the point at `p0_pa`.
pub fn isa_altitude_m(p_pa: f64, p0_pa: f64) -> f64 {
    ISA_T0_K / ISA_LAPSE_K_M * (1.0 - (p_pa / p0_pa).powf(1.0 / ISA_EXPONENT))
}

/// Pressure change per metre near the ground (Pa/m): ρ g ≈ 12.0.
pub fn pa_per_m() -> f64 {
    1.225 * GRAVITY_M_S2
}

/// `[sensors.baro]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaroParams {
    /// Sample rate (Hz): 50; the MS5611 converts in 8.22 ms at OSR 4096
    /// and alternates pressure and temperature.
    pub rate_hz: f64,
    /// White noise σ (Pa): 1.2, the MS5611-01BA03's resolution at OSR 4096
    /// (0.012 mbar ≈ 10 cm).
    pub noise_pa: f64,
    /// Drift σ (Pa) of a first-order Gauss-Markov process: 6 Pa ≈ 0.5 m,
    /// an *estimate* for thermal drift within a flight (the datasheet's
    /// ±1 mbar/yr is long-term).
    pub drift_sigma_pa: f64,
    /// Drift correlation time (s): 300, an *estimate*.
    pub drift_tau_s: f64,
    /// Constant offset (Pa); absolute accuracy is ±1.5 mbar (MS5611), which
    /// the estimator removes by referencing altitude at start.
    pub offset_pa: f64,
    /// Static pressure at the pad (Pa): ISA sea level.
    pub ground_pressure_pa: f64,
}

impl Default for BaroParams {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            noise_pa: 1.2,
            drift_sigma_pa: 6.0,
            drift_tau_s: 300.0,
            offset_pa: 0.0,
            ground_pressure_pa: 101_325.0,
        }
    }
}

impl Validate for BaroParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[rate_hz], non_negative[noise_pa, drift_sigma_pa], positive[drift_tau_s], finite[offset_pa], positive[ground_pressure_pa]);
    }
}

/// One barometer sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaroSample {
    /// Sample time (s).
    pub t_s: f64,
    /// Static pressure (Pa).
    pub pressure_pa: f64,
    /// The same as ISA altitude above `ground_pressure_pa` (m), as the
    /// autopilot's driver computes it.
    pub altitude_m: f64,
}

/// The barometer, sampled at `rate_hz`.
pub type Barometer = Periodic<BaroModel>;

/// What the barometer measures: pressure with its drift and noise.
#[derive(Debug, Clone)]
pub struct BaroModel {
    p: BaroParams,
    /// Gauss-Markov step coefficients a = e^(−Δt/τ), σ √(1 − a²).
    a: f64,
    drive: f64,
    drift_pa: f64,
    rng: StreamRng,
}

impl Barometer {
    /// The barometer of `p`, its noise from the mission `seed`; the drift
    /// starts in its stationary distribution.
    pub fn new(p: &BaroParams, seed: u64) -> Self {
        let mut rng = sensor_rng(seed, STREAM_BARO);
        let a = (-1.0 / (p.rate_hz * p.drift_tau_s)).exp();
        // Start in the stationary distribution: no start-up transient.
        let drift_pa = p.drift_sigma_pa * normal(&mut rng);
        let model = BaroModel {
            p: p.clone(),
            a,
            drive: p.drift_sigma_pa * (1.0 - a * a).sqrt(),
            drift_pa,
            rng,
        };
        Periodic::at_rate(p.rate_hz, model)
    }

    /// The current drift (Pa), for logging and tests.
    pub fn drift_pa(&self) -> f64 {
        self.model.drift_pa
    }
}

impl Measure for BaroModel {
    type Sample = BaroSample;

    fn measure(&mut self, truth: &Truth) -> BaroSample {
        let p0 = self.p.ground_pressure_pa;
        let pressure_pa = isa_pressure_pa(-truth.p_ned.z, p0)
            + self.p.offset_pa
            + self.drift_pa
            + self.p.noise_pa * normal(&mut self.rng);
        self.drift_pa = self.a * self.drift_pa + self.drive * normal(&mut self.rng);
        BaroSample {
            t_s: truth.t_s,
            pressure_pa,
            altitude_m: isa_altitude_m(pressure_pa, p0),
        }
    }
}
