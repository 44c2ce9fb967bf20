//! Three-axis magnetometer: the Earth field rotated into body axes, plus a
//! hard-iron offset and white noise. (Soft iron and motor-current fields,
//! which dominate on real airframes, are not modelled.)

use super::{normal3, sensor_rng};
use super::{Measure, Periodic, Truth, STREAM_MAG};
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// `[sensors.mag]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagParams {
    /// Sample rate (Hz): 50, as PX4's `sensor_mag_sim`.
    pub rate_hz: f64,
    /// Earth field, NED (µT). (25.5, 0.5, 36.5): ≈ 44.5 µT, inclination
    /// 55°, declination 1° — an *estimate* of the WMM field near Valencia,
    /// where the V-Skye was built.
    pub field_ned_ut: [f64; 3],
    /// White noise σ per axis (µT): 0.3, the IST8310's resolution
    /// (0.3 µT/LSB, driver constants citing its datasheet).
    pub noise_ut: f64,
    /// Constant hard-iron offset, body axes (µT).
    pub hard_iron_ut: [f64; 3],
}

impl Default for MagParams {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            field_ned_ut: [25.5, 0.5, 36.5],
            noise_ut: 0.3,
            hard_iron_ut: [0.0; 3],
        }
    }
}

impl Validate for MagParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[rate_hz], finite3[field_ned_ut]);
        crate::require!(
            out,
            path,
            self.field_ned_ut,
            |f| !f.iter().all(|x| x.is_finite()) || f[0].hypot(f[1]) >= 1e-3,
            "needs a horizontal component (heading is unobservable otherwise)"
        );
        crate::check_fields!(out, path, self; non_negative[noise_ut], finite3[hard_iron_ut]);
    }
}

/// One magnetometer sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagSample {
    /// Sample time (s).
    pub t_s: f64,
    /// Field, body axes (µT).
    pub field_body_ut: Vector3<f64>,
}

/// The magnetometer, sampled at `rate_hz`.
pub type Magnetometer = Periodic<MagModel>;

/// What the magnetometer measures: the field with hard iron and noise.
#[derive(Debug, Clone)]
pub struct MagModel {
    field_ned: Vector3<f64>,
    hard_iron: Vector3<f64>,
    sigma: f64,
    rng: StreamRng,
}

impl Magnetometer {
    /// The magnetometer of `p`, its noise from the mission `seed`.
    pub fn new(p: &MagParams, seed: u64) -> Self {
        let model = MagModel {
            field_ned: Vector3::from(p.field_ned_ut),
            hard_iron: Vector3::from(p.hard_iron_ut),
            sigma: p.noise_ut,
            rng: sensor_rng(seed, STREAM_MAG),
        };
        Periodic::at_rate(p.rate_hz, model)
    }
}

impl Measure for MagModel {
    type Sample = MagSample;

    fn measure(&mut self, truth: &Truth) -> MagSample {
        let b = truth.q.inverse_transform_vector(&self.field_ned);
        MagSample {
            t_s: truth.t_s,
            field_body_ut: b + self.hard_iron + normal3(&mut self.rng, self.sigma),
        }
    }
}
