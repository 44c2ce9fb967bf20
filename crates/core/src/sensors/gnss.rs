//! GNSS receiver: position and velocity (NED, of the CG; no antenna
//! offset) measured at t_k = k / rate and delivered `latency_s` later.
//! Position error = per-axis first-order Gauss-Markov (the slow wander of
//! a real fix) + white noise; velocity error = white noise.

use super::{normal, sensor_rng, Schedule, Truth};
use super::{STREAM_GNSS, TIME_EPS_S};
use crate::problem::{Problems, Validate};
use crate::rng::StreamRng;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The receiver class whose figures are the defaults of `[sensors.gnss]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GnssKind {
    /// A single-frequency receiver (u-blox M8/M9 class): metres of slow
    /// wander.
    #[default]
    Standard,
    /// RTK with a fixed solution (u-blox ZED-F9P class, a base station
    /// within ~10 km): centimetres.
    Rtk,
}

/// `[sensors.gnss]`. `kind` picks the defaults of every other key (a key
/// given overrides its default): the figures below are `standard`'s,
/// [`GnssParams::rtk`] gives `rtk`'s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "GnssToml")]
pub struct GnssParams {
    /// `standard` (default) or `rtk`.
    pub kind: GnssKind,
    /// Fix rate (Hz): 5, ArduPilot's SIM_GPS1_HZ (u-blox M8: 10 Hz max
    /// with two constellations).
    pub rate_hz: f64,
    /// Delay from time of validity to delivery (s): 0.12, ArduPilot's lag
    /// budget for u-blox M8/M9 (`AP_GPS_UBLOX.cpp`; PX4 EKF2_GPS_DELAY
    /// 0.11 s).
    pub latency_s: f64,
    /// White position noise σ per axis (m): 0.1, an *estimate* (fix-to-fix
    /// jitter).
    pub pos_noise_m: f64,
    /// Gauss-Markov position error σ per horizontal axis (m): 2.1 = the
    /// u-blox M8's 2.5 m CEP / 1.1774.
    pub pos_markov_h_m: f64,
    /// Gauss-Markov position error σ, down (m): 1.5 × horizontal, as PX4's
    /// GPS simulator (u-blox gives no vertical figure).
    pub pos_markov_v_m: f64,
    /// Gauss-Markov correlation time (s): 60, an *estimate* ("tens of
    /// seconds or more" is the usual assumption; no source found).
    pub pos_markov_tau_s: f64,
    /// Velocity noise σ per horizontal axis (m/s): 0.05, u-blox M8.
    pub vel_noise_h_m_s: f64,
    /// Velocity noise σ, down (m/s): 1.5 × horizontal (*estimate*).
    pub vel_noise_v_m_s: f64,
}

impl Default for GnssParams {
    fn default() -> Self {
        Self {
            kind: GnssKind::Standard,
            rate_hz: 5.0,
            latency_s: 0.12,
            pos_noise_m: 0.1,
            pos_markov_h_m: 2.1,
            pos_markov_v_m: 3.2,
            pos_markov_tau_s: 60.0,
            vel_noise_h_m_s: 0.05,
            vel_noise_v_m_s: 0.075,
        }
    }
}

impl GnssParams {
    /// `kind = "rtk"`: a fixed RTK solution of the u-blox ZED-F9P class.
    /// Horizontal σ 0.02 m: the datasheet's 0.01 m + 1 ppm CEP at a 10 km
    /// baseline is 2 cm CEP (σ 1.7 cm, rounded up); vertical σ 0.04 m,
    /// twice the horizontal (the usual ratio for RTK; the F9P gives
    /// 0.01 m + 1 ppm R50); white jitter 0.005 m and velocity σ
    /// 0.02 / 0.03 m/s (h/v) are *estimates* (the datasheet's 0.05 m/s is
    /// a 50 % figure without RTK). Same 5 Hz rate and 0.12 s latency as the
    /// standard receiver, which the estimator's `gnss_delay_s` assumes.
    pub fn rtk() -> Self {
        Self {
            kind: GnssKind::Rtk,
            pos_noise_m: 0.005,
            pos_markov_h_m: 0.02,
            pos_markov_v_m: 0.04,
            vel_noise_h_m_s: 0.02,
            vel_noise_v_m_s: 0.03,
            ..Self::default()
        }
    }

    /// The defaults of receiver class `kind`.
    pub fn of_kind(kind: GnssKind) -> Self {
        match kind {
            GnssKind::Standard => Self::default(),
            GnssKind::Rtk => Self::rtk(),
        }
    }
}

/// `[sensors.gnss]` as written: every key optional, the missing ones taken
/// from the defaults of `kind`.
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct GnssToml {
    kind: GnssKind,
    rate_hz: Option<f64>,
    latency_s: Option<f64>,
    pos_noise_m: Option<f64>,
    pos_markov_h_m: Option<f64>,
    pos_markov_v_m: Option<f64>,
    pos_markov_tau_s: Option<f64>,
    vel_noise_h_m_s: Option<f64>,
    vel_noise_v_m_s: Option<f64>,
}

impl From<GnssToml> for GnssParams {
    fn from(t: GnssToml) -> Self {
        let d = GnssParams::of_kind(t.kind);
        Self {
            kind: t.kind,
            rate_hz: t.rate_hz.unwrap_or(d.rate_hz),
            latency_s: t.latency_s.unwrap_or(d.latency_s),
            pos_noise_m: t.pos_noise_m.unwrap_or(d.pos_noise_m),
            pos_markov_h_m: t.pos_markov_h_m.unwrap_or(d.pos_markov_h_m),
            pos_markov_v_m: t.pos_markov_v_m.unwrap_or(d.pos_markov_v_m),
            pos_markov_tau_s: t.pos_markov_tau_s.unwrap_or(d.pos_markov_tau_s),
            vel_noise_h_m_s: t.vel_noise_h_m_s.unwrap_or(d.vel_noise_h_m_s),
            vel_noise_v_m_s: t.vel_noise_v_m_s.unwrap_or(d.vel_noise_v_m_s),
        }
    }
}

impl Validate for GnssParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[rate_hz], non_negative[latency_s, pos_noise_m, pos_markov_h_m, pos_markov_v_m], positive[pos_markov_tau_s], non_negative[vel_noise_h_m_s, vel_noise_v_m_s]);
    }
}

/// One fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssFix {
    /// Delivery time (s).
    pub t_s: f64,
    /// Time of validity (s): the instant the fix describes, t_s − latency.
    pub t_meas_s: f64,
    /// Position, NED (m): the true one plus the Gauss-Markov error and
    /// white noise.
    pub p_ned: Vector3<f64>,
    /// Velocity, NED (m/s): the true one plus white noise.
    pub v_ned: Vector3<f64>,
    /// Reported 1σ horizontal position accuracy (m).
    pub eph_m: f64,
    /// Reported 1σ vertical position accuracy (m).
    pub epv_m: f64,
}

/// The GNSS receiver: fixes at `rate_hz`, each delivered `latency_s`
/// after the instant it describes.
#[derive(Debug, Clone)]
pub struct Gnss {
    p: GnssParams,
    a: f64,
    drive: Vector3<f64>,
    markov: Vector3<f64>,
    pending: VecDeque<GnssFix>,
    schedule: Schedule,
    rng: StreamRng,
}

impl Gnss {
    /// The receiver of `p`, its noise from the mission `seed`; the position
    /// error starts in its stationary distribution.
    pub fn new(p: &GnssParams, seed: u64) -> Self {
        let mut rng = sensor_rng(seed, STREAM_GNSS);
        let sigma = Vector3::new(p.pos_markov_h_m, p.pos_markov_h_m, p.pos_markov_v_m);
        let a = (-1.0 / (p.rate_hz * p.pos_markov_tau_s)).exp();
        let markov = Vector3::new(normal(&mut rng), normal(&mut rng), normal(&mut rng))
            .component_mul(&sigma);
        Self {
            p: p.clone(),
            a,
            drive: sigma * (1.0 - a * a).sqrt(),
            markov,
            pending: VecDeque::with_capacity(4),
            schedule: Schedule::new(p.rate_hz),
            rng,
        }
    }

    /// The current correlated position error (m, NED), for logging and tests.
    pub fn markov_error_ned(&self) -> Vector3<f64> {
        self.markov
    }

    /// The sample period (s).
    pub fn period_s(&self) -> f64 {
        self.schedule.period_s()
    }

    /// The delivery latency (s).
    pub fn latency_s(&self) -> f64 {
        self.p.latency_s
    }

    /// The next measurement or delivery instant (s).
    pub fn next_due_s(&self) -> f64 {
        let next = self.schedule.next_time();
        self.pending.front().map_or(next, |f| next.min(f.t_s))
    }

    /// Measures when a fix is due and delivers the newest fix whose delivery
    /// time has come (older undelivered ones are dropped: latest wins).
    pub fn sample(&mut self, truth: &Truth) -> Option<GnssFix> {
        if self.schedule.take(truth.t_s) {
            self.measure(truth);
        }
        let mut out = None;
        while let Some(f) = self.pending.front() {
            if truth.t_s + TIME_EPS_S < f.t_s {
                break;
            }
            out = self.pending.pop_front();
        }
        out
    }

    fn measure(&mut self, truth: &Truth) {
        let p = &self.p;
        let rng = &mut self.rng;
        let white = Vector3::new(normal(rng), normal(rng), normal(rng)) * p.pos_noise_m;
        let vel_sigma = Vector3::new(p.vel_noise_h_m_s, p.vel_noise_h_m_s, p.vel_noise_v_m_s);
        let vel_noise =
            Vector3::new(normal(rng), normal(rng), normal(rng)).component_mul(&vel_sigma);
        let fix = GnssFix {
            t_s: truth.t_s + p.latency_s,
            t_meas_s: truth.t_s,
            p_ned: truth.p_ned + self.markov + white,
            v_ned: truth.v_ned() + vel_noise,
            eph_m: p.pos_markov_h_m.hypot(p.pos_noise_m),
            epv_m: p.pos_markov_v_m.hypot(p.pos_noise_m),
        };
        let step = Vector3::new(normal(rng), normal(rng), normal(rng)).component_mul(&self.drive);
        self.markov = self.markov * self.a + step;
        self.pending.push_back(fix);
    }
}
