//! Sensor models of a small-UAV autopilot (issue 10): IMU (gyro and
//! accelerometer), magnetometer, barometer, GNSS with latency, a pitot
//! along the nose axis and a downward rangefinder (issue 20), sampled from
//! the true state at their own rates.
//!
//! Every sensor draws from its own `ChaCha8Rng` stream, seeded with the
//! mission seed and a fixed stream id (`STREAM_*`), so adding or retuning
//! one sensor never changes what another reads. Noise densities follow
//! the one-sided datasheet convention: per-sample σ = D √(f_s / 2)
//! (atmosphere-sensors-notes §2.1); bias random walks step `K √Δt n`.

pub mod baro;
mod describe;
pub mod faults;
pub mod gnss;
pub mod imu;
pub mod mag;
pub mod pitot;
pub mod rangefinder;

pub use baro::{BaroParams, BaroSample, Barometer};
pub use gnss::{Gnss, GnssFix, GnssKind, GnssParams};
pub use imu::{Accel, AccelParams, Gyro, GyroParams, Imu, ImuSample, TriadDefaults, TriadParams};
pub use mag::{MagParams, MagSample, Magnetometer};
pub use pitot::{Pitot, PitotParams, PitotSample};
pub use rangefinder::{RangeSample, Rangefinder, RangefinderParams};

use crate::dynamics::State;
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use nalgebra::{UnitQuaternion, Vector3};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Stream ids ("SENS" + index): fixed, so each sensor's noise depends on
/// the seed and on its own parameters only.
pub(crate) const STREAM_GYRO: u64 = 0x5345_4E53_0001;
pub(crate) const STREAM_ACCEL: u64 = 0x5345_4E53_0002;
pub(crate) const STREAM_MAG: u64 = 0x5345_4E53_0003;
pub(crate) const STREAM_BARO: u64 = 0x5345_4E53_0004;
pub(crate) const STREAM_GNSS: u64 = 0x5345_4E53_0005;
pub(crate) const STREAM_PITOT: u64 = 0x5345_4E53_0006;
pub(crate) const STREAM_RANGE: u64 = 0x5345_4E53_0007;

/// Standard gravity used to express the specific force (m/s²).
pub const GRAVITY_M_S2: f64 = 9.81;

/// Tolerance on sample instants (s): a sample due at t_k is taken at the
/// first call with t ≥ t_k − `TIME_EPS_S` (physics times are sums of dt).
pub const TIME_EPS_S: f64 = 1e-9;

/// The true state the sensors measure, at time `t_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Simulated time (s).
    pub t_s: f64,
    /// CG position, NED (m).
    pub p_ned: Vector3<f64>,
    /// CG velocity, body axes (m/s).
    pub v_body: Vector3<f64>,
    /// Attitude body → NED.
    pub q: UnitQuaternion<f64>,
    /// Angular rate, body axes (rad/s).
    pub w_body: Vector3<f64>,
    /// Specific force, body axes (m/s²): non-gravity force / mass (what an
    /// accelerometer at the CG reads; (−g, 0, 0) hovering nose down).
    pub f_body: Vector3<f64>,
    /// Air-relative velocity, body axes (m/s): v_body − Rᵀ wind_ned.
    pub v_air_body: Vector3<f64>,
}

impl Truth {
    /// From the plant's state, its non-gravity force (body axes, N), mass
    /// and the wind (NED, m/s).
    pub fn from_state(
        t_s: f64,
        s: &State,
        non_gravity_force_body: &Vector3<f64>,
        mass_kg: f64,
        wind_ned: &Vector3<f64>,
    ) -> Self {
        let q = s.attitude();
        Self {
            t_s,
            p_ned: s.p_ned,
            v_body: s.v_body,
            q,
            w_body: s.w_body,
            f_body: non_gravity_force_body / mass_kg,
            v_air_body: s.v_body - q.inverse_transform_vector(wind_ned),
        }
    }

    /// Velocity, NED (m/s).
    pub fn v_ned(&self) -> Vector3<f64> {
        self.q * self.v_body
    }
}

/// `[sensors]`: the whole sensor set. Off by default (flights on the true
/// state stay as they were).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorsConfig {
    /// Fly on the sensors and the estimator instead of the true state.
    pub enabled: bool,
    /// Gyro and accelerometer sample rate (Hz); one chip samples both.
    pub imu_rate_hz: f64,
    /// Deliver the mean of every n IMU samples (1 = every raw sample).
    /// 5 at 250 Hz is one averaged sample per 50 Hz control step, what an
    /// autopilot driver averaging its FIFO hands on; a fifth of the noise
    /// draws (the bench budget).
    pub imu_average: u32,
    /// `[sensors.gyro]`.
    pub gyro: GyroParams,
    /// `[sensors.accel]`.
    pub accel: AccelParams,
    /// `[sensors.mag]`.
    pub mag: MagParams,
    /// `[sensors.baro]`.
    pub baro: BaroParams,
    /// `[sensors.gnss]`.
    pub gnss: GnssParams,
    /// `[sensors.pitot]`.
    pub pitot: PitotParams,
    /// `[sensors.rangefinder]`: on with the set unless it says
    /// `enabled = false`.
    pub rangefinder: RangefinderParams,
}

impl Default for SensorsConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            // ICM-42688 / BMI088 run at 0.2-8 kHz; 250 Hz keeps the cost
            // within the bench budget and is 5 samples per 50 Hz step.
            imu_rate_hz: 250.0,
            imu_average: 5,
            gyro: GyroParams::default(),
            accel: AccelParams::default(),
            mag: MagParams::default(),
            baro: BaroParams::default(),
            gnss: GnssParams::default(),
            pitot: PitotParams::default(),
            rangefinder: RangefinderParams::default(),
        }
    }
}

impl Validate for SensorsConfig {
    /// Every bad value, as (dotted path such as `sensors.gyro.noise_density`,
    /// message). Empty when the set is usable.
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[imu_rate_hz]);
        crate::require!(out, path, self.imu_average, |n| n >= 1, "must be ≥ 1");
        crate::check_fields!(out, path, self; table[gyro, accel, mag, baro, gnss, pitot, rangefinder]);
    }
}

/// A `ChaCha8Rng` stream for one sensor: the mission seed, the sensor's
/// stream (generated by `crate::rng::StreamRng`).
pub fn sensor_rng(seed: u64, stream: u64) -> StreamRng {
    StreamRng::new(seed, stream)
}

/// One N(0, 1) draw.
#[inline]
pub(crate) fn normal(rng: &mut StreamRng) -> f64 {
    use rand::Rng;
    rng.sample::<f64, _>(StandardNormal)
}

/// Three N(0, σ²) draws.
#[inline]
pub(crate) fn normal3(rng: &mut StreamRng, sigma: f64) -> Vector3<f64> {
    Vector3::new(normal(rng), normal(rng), normal(rng)) * sigma
}

/// Sample instants k / rate from t = 0: `due` says whether sample k is due
/// at time t; `advance` moves to the next one. Counting instead of adding
/// periods keeps the rate exact over hours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Schedule {
    period_s: f64,
    next: u64,
}

impl Schedule {
    /// Samples at `rate_hz`, the first at t = 0.
    pub fn new(rate_hz: f64) -> Self {
        Self {
            period_s: 1.0 / rate_hz,
            next: 0,
        }
    }
    /// Time of the next sample (s).
    pub fn next_time(&self) -> f64 {
        self.next as f64 * self.period_s
    }
    /// The sample period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }
    /// True (and moves on) when the next sample is due at `t_s`. A caller
    /// that skips past several instants gets one sample and the schedule
    /// resynchronises on the next instant after `t_s`.
    pub fn take(&mut self, t_s: f64) -> bool {
        if t_s + TIME_EPS_S < self.next_time() {
            return false;
        }
        self.next = ((t_s + TIME_EPS_S) / self.period_s).floor() as u64 + 1;
        true
    }
}

/// A sensor sampled at its own fixed rate: it measures once per sample
/// instant (k / rate from t = 0) and has nothing to deliver in between.
#[derive(Debug, Clone)]
pub struct Periodic<M> {
    schedule: Schedule,
    model: M,
}

/// What a [`Periodic`] sensor measures when a sample is due.
pub trait Measure {
    /// One reading.
    type Sample;
    /// The sample of `truth`, taken at `truth.t_s`.
    fn measure(&mut self, truth: &Truth) -> Self::Sample;
}

impl<M: Measure> Periodic<M> {
    /// `model` sampled at `rate_hz`, the first sample at t = 0.
    pub fn at_rate(rate_hz: f64, model: M) -> Self {
        Self {
            schedule: Schedule::new(rate_hz),
            model,
        }
    }

    /// The sample period (s).
    pub fn period_s(&self) -> f64 {
        self.schedule.period_s()
    }

    /// The next sample instant (s).
    pub fn next_due_s(&self) -> f64 {
        self.schedule.next_time()
    }

    /// The sample due at `truth.t_s`, if one is.
    pub fn sample(&mut self, truth: &Truth) -> Option<M::Sample> {
        if !self.schedule.take(truth.t_s) {
            return None;
        }
        Some(self.model.measure(truth))
    }
}

/// What the sensors delivered since the estimator last consumed them:
/// every IMU sample in order, and the latest of each aiding sensor.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Readings {
    /// IMU samples, oldest first.
    pub imu: Vec<ImuSample>,
    /// The latest magnetometer sample.
    pub mag: Option<MagSample>,
    /// The latest barometer sample.
    pub baro: Option<BaroSample>,
    /// The latest GNSS fix delivered (after its latency).
    pub gnss: Option<GnssFix>,
    /// The latest pitot sample.
    pub pitot: Option<PitotSample>,
    /// The latest rangefinder sample (with or without a return).
    pub range: Option<RangeSample>,
}

impl Readings {
    /// Empty, once the estimator has consumed them (keeps the IMU buffer's
    /// allocation).
    pub fn clear(&mut self) {
        self.imu.clear();
        self.mag = None;
        self.baro = None;
        self.gnss = None;
        self.pitot = None;
        self.range = None;
    }
}

/// All sensors, each at its own rate.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    /// Gyro and accelerometer.
    pub imu: Imu,
    /// Magnetometer.
    pub mag: Magnetometer,
    /// Barometer.
    pub baro: Barometer,
    /// GNSS receiver.
    pub gnss: Gnss,
    /// Pitot along the nose axis.
    pub pitot: Pitot,
    /// Downward rangefinder, when fitted (`enabled`). Its instants are
    /// not among the suite's (`next_due_s`, `samples_per_control_period`):
    /// it is read at the other sensors' instants at or after its own, so
    /// at the control instants in the per-period mode — the estimator
    /// takes one reading per control period, and a 100 Hz sensor must not
    /// cut the plant's integration into pieces nor move the IMU's
    /// averaging intervals (the flights without it stay bit for bit).
    pub rangefinder: Option<Rangefinder>,
    /// Injected faults, applied to each sample as it is delivered (none
    /// by default: the suite skips them).
    pub faults: faults::SensorFaults,
}

impl SensorSuite {
    /// The suite of `cfg` (check `cfg` first), seeded by the
    /// mission `seed`.
    pub fn new(cfg: &SensorsConfig, seed: u64) -> Self {
        Self {
            imu: Imu::new(
                &cfg.gyro,
                &cfg.accel,
                cfg.imu_rate_hz,
                cfg.imu_average,
                seed,
            ),
            mag: Magnetometer::new(&cfg.mag, seed),
            baro: Barometer::new(&cfg.baro, seed),
            gnss: Gnss::new(&cfg.gnss, seed),
            pitot: Pitot::new(&cfg.pitot, seed),
            rangefinder: cfg
                .rangefinder
                .enabled
                .then(|| Rangefinder::new(&cfg.rangefinder, seed)),
            faults: Default::default(),
        }
    }

    /// The suite with `faults` injected into its samples.
    pub fn with_faults(mut self, faults: faults::SensorFaults) -> Self {
        self.faults = faults;
        self
    }

    /// The earliest time (s) at which `sample` will have something to do:
    /// the simulation may skip building `Truth` and calling `sample` at
    /// substeps before it.
    pub fn next_due_s(&self) -> f64 {
        self.imu
            .next_due_s()
            .min(self.mag.next_due_s())
            .min(self.baro.next_due_s())
            .min(self.gnss.next_due_s())
            .min(self.pitot.next_due_s())
            - TIME_EPS_S
    }

    /// True when the whole suite can be sampled at the control instants
    /// alone (period `ts_s`): the IMU delivers one averaged sample per
    /// control period and every other sensor's period is a whole number
    /// of control periods (the GNSS latency too). The simulation then integrates the period in
    /// one piece and feeds the IMU the period's mean rate and specific
    /// force ([`SensorSuite::sample_block`]) instead of stopping at every
    /// raw IMU instant.
    pub fn samples_per_control_period(&self, ts_s: f64) -> bool {
        let whole = |period_s: f64| {
            let k = (period_s / ts_s).round();
            k >= 1.0 && (period_s - k * ts_s).abs() < TIME_EPS_S
        };
        self.imu.average_count() > 1
            && (self.imu.block_s() - ts_s).abs() < TIME_EPS_S
            && [
                self.mag.period_s(),
                self.baro.period_s(),
                self.gnss.period_s(),
                self.pitot.period_s(),
            ]
            .into_iter()
            .all(whole)
            && (self.gnss.latency_s() == 0.0 || whole(self.gnss.latency_s()))
    }

    /// [`SensorSuite::sample`] at a control instant in the per-period
    /// mode: the IMU's sample is the block's, from `truth`'s `w_body` and
    /// `f_body` taken as the means over the period; without `imu` (the
    /// first instant, which ends no block) the IMU is left out.
    pub fn sample_block(&mut self, truth: &Truth, imu: bool, out: &mut Readings) {
        if let Some(mut s) = imu.then(|| self.imu.sample_block(truth)).flatten() {
            if !self.faults.is_empty() {
                self.faults.imu(&mut s);
            }
            out.imu.push(s);
        }
        self.sample_range(truth, out);
        self.sample_aiding(truth, out);
    }

    /// The rangefinder, when fitted and due.
    fn sample_range(&mut self, truth: &Truth, out: &mut Readings) {
        if let Some(s) = self.rangefinder.as_mut().and_then(|r| r.sample(truth)) {
            out.range = Some(s);
        }
    }

    /// Samples every sensor that is due at `truth.t_s` into `out`. Call it
    /// at every physics substep (times non-decreasing); a sensor whose
    /// instant falls between two calls samples at the later call.
    pub fn sample(&mut self, truth: &Truth, out: &mut Readings) {
        // The rangefinder is read at the suite's own instants only (the
        // `next_due_s` contract: nothing arrives before it).
        if truth.t_s >= self.next_due_s() {
            self.sample_range(truth, out);
        }
        if let Some(mut s) = self.imu.sample(truth) {
            if !self.faults.is_empty() {
                self.faults.imu(&mut s);
            }
            out.imu.push(s);
        }
        self.sample_aiding(truth, out);
    }

    /// The sensors other than the IMU.
    fn sample_aiding(&mut self, truth: &Truth, out: &mut Readings) {
        let faulty = !self.faults.is_empty();
        if let Some(mut s) = self.mag.sample(truth) {
            if faulty {
                self.faults.mag(&mut s, &truth.q);
            }
            out.mag = Some(s);
        }
        if let Some(mut s) = self.baro.sample(truth) {
            if faulty {
                self.faults.baro(&mut s);
            }
            out.baro = Some(s);
        }
        if let Some(s) = self.gnss.sample(truth) {
            // A lost fix is not delivered: an earlier one of the period stays.
            if let Some(s) = if faulty { self.faults.gnss(s) } else { Some(s) } {
                out.gnss = Some(s);
            }
        }
        if let Some(mut s) = self.pitot.sample(truth) {
            if faulty {
                self.faults.pitot(&mut s);
            }
            out.pitot = Some(s);
        }
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    use crate::problem::Problems;

    /// `P::default()` validates, and with `break_it` applied the problems
    /// are at `paths`, in that order.
    pub(crate) fn assert_problems_located<P: Default>(
        validate: impl Fn(&P) -> Problems,
        break_it: impl FnOnce(&mut P),
        paths: &[&str],
    ) {
        assert!(validate(&P::default()).is_empty());
        let mut p = P::default();
        break_it(&mut p);
        let problems = validate(&p);
        let at: Vec<&str> = problems.iter().map(|p| p.path.as_str()).collect();
        assert_eq!(at, paths);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_is_exact_on_a_millisecond_grid() {
        let mut s = Schedule::new(250.0);
        let n = (0..10_000).filter(|&k| s.take(k as f64 * 1e-3)).count();
        assert_eq!(n, 2500);
        let mut s = Schedule::new(3.0);
        let n = (0..10_000).filter(|&k| s.take(k as f64 * 1e-3)).count();
        assert_eq!(n, 30);
    }

    #[test]
    fn defaults_are_valid_and_bad_values_are_located() {
        test_support::assert_problems_located(
            |c: &SensorsConfig| c.problems("sensors"),
            |c| {
                c.gyro.noise_density = -1.0;
                c.gnss.rate_hz = 0.0;
                c.baro.drift_tau_s = f64::NAN;
            },
            &[
                "sensors.gyro.noise_density",
                "sensors.baro.drift_tau_s",
                "sensors.gnss.rate_hz",
            ],
        );
    }

    #[test]
    fn streams_are_distinct() {
        use rand::RngCore;
        let a = sensor_rng(7, STREAM_GYRO).next_u64();
        let b = sensor_rng(7, STREAM_ACCEL).next_u64();
        assert_ne!(a, b);
        assert_eq!(a, sensor_rng(7, STREAM_GYRO).next_u64());
    }
}
