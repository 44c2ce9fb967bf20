//! Gyro and accelerometer (body axes, at the CG): reading = (1 + s) x +
//! b + n, with a per-axis scale error s drawn once, a bias b that starts
//! from N(0, bias_sigma²) and random-walks by `K √Δt n` per sample, white
//! noise of one-sided density D (σ = D √(f_s/2) per sample) and
//! saturation at the chip's full scale.

use super::{normal3, sensor_rng, Schedule, Truth, STREAM_ACCEL, STREAM_GYRO};
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;

/// `[sensors.gyro]` and `[sensors.accel]`: one error model, each with its
/// own figures. The marker `S` gives each table its defaults, so a table
/// that sets some keys takes the rest from its own sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, bound = "")]
pub struct TriadParams<S: TriadDefaults> {
    /// White noise density, one-sided (rad/s/√Hz, m/s²/√Hz).
    pub noise_density: f64,
    /// Turn-on bias σ per axis (rad/s, m/s²).
    pub bias_sigma: f64,
    /// Bias random walk K (rad/s/√s, m/s²/√s).
    pub bias_random_walk: f64,
    /// Scale-factor error σ per axis (1), drawn once; 0 = none.
    pub scale_sigma: f64,
    /// Full scale (rad/s, m/s²).
    pub range: f64,
    #[serde(skip)]
    sensor: PhantomData<S>,
}

/// The defaults of one inertial sensor's [`TriadParams`].
pub trait TriadDefaults: Clone + std::fmt::Debug + PartialEq {
    /// The datasheet figures this sensor defaults to.
    fn defaults() -> TriadParams<Self>;
}

/// The gyro's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyro;
/// The accelerometer's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accel;

/// `[sensors.gyro]`: rad/s.
pub type GyroParams = TriadParams<Gyro>;
/// `[sensors.accel]`: m/s².
pub type AccelParams = TriadParams<Accel>;

impl TriadDefaults for Gyro {
    /// Noise 4.9e-5 rad/s/√Hz = 2.8 mdps/√Hz, TDK ICM-42688-P datasheet
    /// DS-000347 (BMI088: 0.014 °/s/√Hz = 2.4e-4); in flight, rotor
    /// vibration dominates (ArduPilot SITL quotes 0.2-0.4 rad/s on a small
    /// copter): raise it to model that. Bias σ 0.5 °/s: the BMI088's
    /// typical zero-rate offset is ±1 °/s (Bosch Sensortec FAE). Walk 1e-4
    /// rad/s/√s (0.34 °/s/√h) is an *estimate* for this class: the
    /// datasheets give no bias instability. Full scale ±2000 °/s.
    fn defaults() -> GyroParams {
        TriadParams::new(4.9e-5, 0.5_f64.to_radians(), 1e-4, 2000_f64.to_radians())
    }
}

impl TriadDefaults for Accel {
    /// Noise 6.9e-4 m/s²/√Hz = 70 µg/√Hz, ICM-42688-P datasheet DS-000347
    /// (vibration, ArduPilot SITL: 0.8-4 m/s² in flight, is not included).
    /// Bias σ 0.05 m/s² (≈ 5 mg) and walk 1e-4 m/s²/√s are *estimates*.
    /// Full scale ±16 g.
    fn defaults() -> AccelParams {
        TriadParams::new(6.9e-4, 0.05, 1e-4, 16.0 * 9.80665)
    }
}

impl<S: TriadDefaults> Default for TriadParams<S> {
    fn default() -> Self {
        S::defaults()
    }
}

impl<S: TriadDefaults> TriadParams<S> {
    /// No scale-factor error.
    fn new(noise_density: f64, bias_sigma: f64, bias_random_walk: f64, range: f64) -> Self {
        Self {
            noise_density,
            bias_sigma,
            bias_random_walk,
            scale_sigma: 0.0,
            range,
            sensor: PhantomData,
        }
    }
}

impl<S: TriadDefaults> Validate for TriadParams<S> {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            non_negative[noise_density, bias_sigma, bias_random_walk, scale_sigma],
            positive[range]);
    }
}

/// The rate at which the bias random walk is stepped (Hz, at most the
/// sample rate).
const WALK_RATE_HZ: f64 = 50.0;

/// One three-axis inertial sensor with its error state.
#[derive(Debug, Clone)]
pub struct Triad {
    sigma_white: f64,
    sigma_walk: f64,
    /// The bias walk steps once every `walk_every` samples (at ≈ 50 Hz,
    /// by σ √(walk_every Δt)): the same statistics at the step instants,
    /// a fifth of the draws at 250 Hz (the walk is far below the noise
    /// within 20 ms).
    walk_every: u32,
    walk_count: u32,
    range: f64,
    scale: Vector3<f64>,
    bias: Vector3<f64>,
    rng: StreamRng,
}

impl Triad {
    fn new<S: TriadDefaults>(p: &TriadParams<S>, rate_hz: f64, seed: u64, stream: u64) -> Self {
        let mut rng = sensor_rng(seed, stream);
        // Turn-on errors first, so they do not depend on the noise figures.
        let bias = normal3(&mut rng, p.bias_sigma);
        let scale = normal3(&mut rng, p.scale_sigma);
        let walk_every = (rate_hz / WALK_RATE_HZ).floor().max(1.0) as u32;
        Self {
            sigma_white: p.noise_density * (rate_hz / 2.0).sqrt(),
            sigma_walk: p.bias_random_walk * (walk_every as f64 / rate_hz).sqrt(),
            walk_every,
            walk_count: 0,
            range: p.range,
            scale,
            bias,
            rng,
        }
    }

    /// Reads the true value `x` (the mean of `n` samples' truths: white
    /// noise σ/√n, exactly the mean of n raw readings' noise), then steps
    /// the bias.
    #[inline]
    fn read(&mut self, x: &Vector3<f64>, n: u32) -> Vector3<f64> {
        let n = normal3(&mut self.rng, self.sigma_white / (n as f64).sqrt());
        let y = x + x.component_mul(&self.scale) + self.bias + n;
        self.walk_count += 1;
        if self.walk_count >= self.walk_every {
            self.walk_count = 0;
            if self.sigma_walk > 0.0 {
                self.bias += normal3(&mut self.rng, self.sigma_walk);
            }
        }
        y.map(|v| v.clamp(-self.range, self.range))
    }

    /// The current (true) bias, for logging and tests.
    pub fn bias(&self) -> Vector3<f64> {
        self.bias
    }
    /// The scale-factor errors drawn at turn-on.
    pub fn scale(&self) -> Vector3<f64> {
        self.scale
    }
    /// Per-sample white-noise σ (D √(f_s/2)).
    pub fn sigma_white(&self) -> f64 {
        self.sigma_white
    }
}

/// One IMU sample (body axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Sample time (s).
    pub t_s: f64,
    /// Interval this sample stands for (s): 1 / imu_rate_hz.
    pub dt_s: f64,
    /// Angular rate (rad/s).
    pub gyro_rad_s: Vector3<f64>,
    /// Specific force (m/s²).
    pub accel_m_s2: Vector3<f64>,
}

/// Gyro + accelerometer on one clock. With `average` = n > 1 the IMU
/// delivers the mean of every n samples (one sample standing for n / rate
/// seconds), as an autopilot driver averaging its FIFO does: the truth is
/// still sampled at every instant, the noise is that of the mean.
#[derive(Debug, Clone)]
pub struct Imu {
    /// The gyro's noise, bias and scale factor.
    pub gyro: Triad,
    /// The accelerometer's noise, bias and scale factor.
    pub accel: Triad,
    schedule: Schedule,
    average: u32,
    count: u32,
    sum_w: Vector3<f64>,
    sum_f: Vector3<f64>,
}

impl Imu {
    /// Raw samples (`average` 1) or the mean of every `average` samples.
    pub fn new(g: &GyroParams, a: &AccelParams, rate_hz: f64, average: u32, seed: u64) -> Self {
        let average = average.max(1);
        let mut gyro = Triad::new(g, rate_hz, seed, STREAM_GYRO);
        let mut accel = Triad::new(a, rate_hz, seed, STREAM_ACCEL);
        // One bias step per delivered sample at least.
        for t in [&mut gyro, &mut accel] {
            let every = (t.walk_every / average).max(1);
            t.sigma_walk *= ((every * average) as f64 / t.walk_every as f64).sqrt();
            t.walk_every = every;
        }
        Self {
            gyro,
            accel,
            schedule: Schedule::new(rate_hz),
            average,
            count: 0,
            sum_w: Vector3::zeros(),
            sum_f: Vector3::zeros(),
        }
    }

    /// The next sample instant (s).
    pub fn next_due_s(&self) -> f64 {
        self.schedule.next_time()
    }

    /// Raw samples averaged into one delivered sample.
    pub fn average_count(&self) -> u32 {
        self.average
    }

    /// The interval one delivered sample stands for (s): `average` raw
    /// sample periods.
    pub fn block_s(&self) -> f64 {
        self.schedule.period_s() * self.average as f64
    }

    /// One delivered sample for the whole block ending at `truth.t_s`,
    /// whose `w_body` and `f_body` are already the block's means (an
    /// integrating IMU: delta angle and delta velocity over the block, over
    /// the interval's time). The noise is that of the mean of `average`
    /// raw samples, as in [`Imu::sample`]. `None` when no sample is due.
    pub fn sample_block(&mut self, truth: &Truth) -> Option<ImuSample> {
        if !self.schedule.take(truth.t_s) {
            return None;
        }
        let n = self.average;
        self.count = 0;
        Some(ImuSample {
            t_s: truth.t_s,
            dt_s: self.block_s(),
            gyro_rad_s: self.gyro.read(&truth.w_body, n),
            accel_m_s2: self.accel.read(&truth.f_body, n),
        })
    }

    /// The sample due at `truth.t_s`, if one is: raw, or with `average`
    /// n > 1 the mean of the last n instants once the n-th is taken.
    pub fn sample(&mut self, truth: &Truth) -> Option<ImuSample> {
        if !self.schedule.take(truth.t_s) {
            return None;
        }
        if self.average == 1 {
            return Some(ImuSample {
                t_s: truth.t_s,
                dt_s: self.schedule.period_s(),
                gyro_rad_s: self.gyro.read(&truth.w_body, 1),
                accel_m_s2: self.accel.read(&truth.f_body, 1),
            });
        }
        self.sum_w += truth.w_body;
        self.sum_f += truth.f_body;
        self.count += 1;
        if self.count < self.average {
            return None;
        }
        let n = self.average;
        let k = 1.0 / n as f64;
        let s = ImuSample {
            t_s: truth.t_s,
            dt_s: self.schedule.period_s() * n as f64,
            gyro_rad_s: self.gyro.read(&(self.sum_w * k), n),
            accel_m_s2: self.accel.read(&(self.sum_f * k), n),
        };
        self.count = 0;
        self.sum_w = Vector3::zeros();
        self.sum_f = Vector3::zeros();
        Some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::super::SensorsConfig;
    use super::*;

    #[test]
    fn a_partial_table_keeps_its_own_sensors_defaults() {
        let c: SensorsConfig =
            toml::from_str("[gyro]\nnoise_density = 0.01\n[accel]\nrange = 50.0\n").unwrap();
        let (g, a) = (GyroParams::default(), AccelParams::default());
        assert_eq!(c.gyro.noise_density, 0.01);
        assert_eq!(c.gyro.bias_sigma, g.bias_sigma);
        assert_eq!(c.gyro.range, g.range);
        assert_eq!(c.accel.range, 50.0);
        assert_eq!(c.accel.noise_density, a.noise_density);
        assert_eq!(c.accel.bias_sigma, a.bias_sigma);
        // The figures of the two chips, as before they shared a type.
        assert_eq!(g.noise_density, 4.9e-5);
        assert_eq!(g.bias_sigma, 0.5_f64.to_radians());
        assert_eq!(g.range, 2000_f64.to_radians());
        assert_eq!(a.noise_density, 6.9e-4);
        assert_eq!(a.bias_sigma, 0.05);
        assert_eq!(a.range, 16.0 * 9.80665);
        for p in [g.bias_random_walk, a.bias_random_walk] {
            assert_eq!(p, 1e-4);
        }
        assert_eq!((g.scale_sigma, a.scale_sigma), (0.0, 0.0));
        assert!(toml::from_str::<SensorsConfig>("[gyro]\nnoise = 1.0\n").is_err());
    }
}
