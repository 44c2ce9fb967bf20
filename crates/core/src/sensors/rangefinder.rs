//! Downward rangefinder: a small-UAV lidar (Benewake TFmini / TFmini Plus,
//! LightWare LW20 class) measuring the distance to flat ground (the plane
//! z_ned = 0) along the body's thrust axis.
//!
//! Axis: in hover the V-Skye hangs nose down and its rotors pull along
//! −X_B (nose to tail, `docs/model.md`), so the ground is along +X_B: the
//! beam points along +X_B, straight down at the nose-down attitude
//! (`frames::q_nose_down`). Tilted by θ from the vertical (the angle
//! between the beam and down), the beam meets the ground at h / cos θ.
//!
//! Mount: the sensor sits `ground_clearance_m` up the beam axis from the
//! CG (the plant's ground acts on the CG), so it reads
//! h / cos θ + `ground_clearance_m`, that clearance standing on the pad —
//! ArduPilot's `RNGFND1_GNDCLEAR` — which keeps the last centimetres
//! above the lidar's minimum range.
//!
//! No reading (`None`): the true distance outside
//! [`min_range_m`, `max_range_m`], the beam more than `max_incidence_deg`
//! from the ground's normal (a grazing return is too weak), or pointing at
//! or above the horizon. Noise: white, Gaussian, σ = `noise_m`; drawn at
//! every sample with a return or not, so the stream's use does not depend
//! on the flight.

use super::STREAM_RANGE;
use super::{normal, sensor_rng};
use super::{Measure, Periodic, Truth};
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// `[sensors.rangefinder]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RangefinderParams {
    /// Fitted and read when the sensor set is on (`[sensors] enabled`):
    /// true, the complete autopilot lands on it. False: no reading, the
    /// landing judges the height on the navigation altitude (what the
    /// paper-sensors missions name to keep their flights).
    pub enabled: bool,
    /// Sample rate (Hz): 100, the TFmini's default frame rate (100-1000 Hz
    /// settable). The estimator uses the latest sample of each control
    /// period.
    pub rate_hz: f64,
    /// Shortest distance with a reading (m): 0.1 (TFmini / TFmini Plus).
    pub min_range_m: f64,
    /// Longest distance with a reading (m): 12 (TFmini at 90 % reflectivity
    /// indoors; outdoors in sunlight it is less).
    pub max_range_m: f64,
    /// White noise σ (m): 0.02, within the TFmini Plus's ±5 cm below 6 m
    /// (1 % beyond), the LW20's ±0.1 m.
    pub noise_m: f64,
    /// Largest angle between the beam and the ground's normal with a
    /// return (deg): 45, an *estimate* (flat diffuse ground; PX4's EKF2
    /// ignores range beyond the same tilt, `range_cos_max_tilt` 0.707).
    pub max_incidence_deg: f64,
    /// Distance (m) from the sensor to the ground standing on the pad:
    /// 0.25, the mount up the thrust axis from the CG.
    pub ground_clearance_m: f64,
}

impl Default for RangefinderParams {
    fn default() -> Self {
        Self {
            enabled: true,
            rate_hz: 100.0,
            min_range_m: 0.1,
            max_range_m: 12.0,
            noise_m: 0.02,
            max_incidence_deg: 45.0,
            ground_clearance_m: 0.25,
        }
    }
}

impl Validate for RangefinderParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[rate_hz], non_negative[min_range_m], positive[max_range_m], non_negative[noise_m, ground_clearance_m]);
        crate::require!(
            out,
            path,
            self.max_range_m,
            |v| v > self.min_range_m,
            "must be > min_range_m ({}), got {v}",
            self.min_range_m
        );
        crate::require!(
            out,
            path,
            self.max_incidence_deg,
            |v| v > 0.0 && v < 90.0,
            "must be in (0, 90) degrees, got {v}"
        );
    }
}

/// One rangefinder sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeSample {
    /// Sample time (s).
    pub t_s: f64,
    /// Distance along the beam (m); `None`: no return (out of range, too
    /// oblique, or the beam above the horizon).
    pub range_m: Option<f64>,
}

/// The beam's direction, NED, for attitude `q` (body → NED): +X_B.
pub fn beam_ned(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q * Vector3::x()
}

/// The true distance (m) from a sensor at the CG to the ground plane along
/// the beam at attitude `q` and height `height_m` (CG above the plane), or
/// `None` with the beam at or above the horizon. No range limits, no mount
/// offset: the geometry alone.
pub fn beam_distance_m(q: &UnitQuaternion<f64>, height_m: f64) -> Option<f64> {
    let cos_down = beam_ned(q).z;
    (cos_down > 0.0).then(|| height_m.max(0.0) / cos_down)
}

/// The rangefinder, sampled at `rate_hz`.
pub type Rangefinder = Periodic<RangefinderModel>;

/// What the rangefinder measures: the beam's distance to the ground with
/// its noise, when there is a return.
#[derive(Debug, Clone)]
pub struct RangefinderModel {
    p: RangefinderParams,
    cos_max_incidence: f64,
    rng: StreamRng,
}

impl Rangefinder {
    /// The rangefinder of `p`, its noise from the mission `seed`.
    pub fn new(p: &RangefinderParams, seed: u64) -> Self {
        let model = RangefinderModel {
            p: p.clone(),
            cos_max_incidence: p.max_incidence_deg.to_radians().cos(),
            rng: sensor_rng(seed, STREAM_RANGE),
        };
        Periodic::at_rate(p.rate_hz, model)
    }
}

impl Measure for RangefinderModel {
    type Sample = RangeSample;

    fn measure(&mut self, truth: &Truth) -> RangeSample {
        let n = normal(&mut self.rng);
        let p = &self.p;
        let cos_down = beam_ned(&truth.q).z;
        let range_m = beam_distance_m(&truth.q, -truth.p_ned.z)
            .filter(|_| cos_down >= self.cos_max_incidence)
            .map(|d| d + p.ground_clearance_m)
            .filter(|d| (p.min_range_m..=p.max_range_m).contains(d))
            .map(|d| d + p.noise_m * n);
        RangeSample {
            t_s: truth.t_s,
            range_m,
        }
    }
}
