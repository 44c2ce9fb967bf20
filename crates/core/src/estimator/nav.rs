//! Position and velocity (NED) from the accelerometer, corrected by the
//! GNSS (position and velocity, at their time of validity) and the
//! barometer (down axis).
//!
//! Horizontal, two laws (`[estimator.nav] horizontal`):
//! - **The complementary filter** (`"complementary"`; the paper-sensors missions name it): per
//!   axis the third-order filter of the legacy ArduPilot AP_InertialNav
//!   (states p, v and an accelerometer bias b in NED, triple pole at −1/τ
//!   on the position error: k1 = 3/τ, k2 = 3/τ², k3 = 1/τ³,
//!   `horizontal_tau_s`), plus a velocity correction from the GNSS
//!   velocity (PI: `gnss_vel_gain` on v, `gnss_vel_bias_gain` on b). With
//!   τ = 2.5 s (AP_InertialNav TC_XY) it follows the receiver's position
//!   wander: on the default receiver the estimate is 2.5-5 m from the
//!   truth at the end of the windy cycle (docs/wind-laws.md).
//! - **The receiver-error filter** (`"receiver_error"`, the default): the
//!   position is the integral of the velocity, which the GNSS velocity
//!   corrects (the same PI), and the GNSS position is taken for what a
//!   single-frequency receiver's is: the truth plus a slowly wandering
//!   error. A Kalman filter per horizontal axis on two states — the
//!   position's error δp (a random walk of `walk_m_per_sqrt_s`: the
//!   integrated velocity error) and the receiver's position error b (a
//!   first-order Gauss-Markov process of the receiver class's σ and τ,
//!   `receiver`) — with the fix as δp + b + white jitter. Why: the
//!   receiver's velocity (Doppler) error is white and independent of its
//!   position (pseudorange) wander, so the integrated velocity knows where
//!   the aircraft went relative to where it was armed (the local frame's
//!   origin, known exactly: δp starts at 0) far better than the fix does;
//!   the fix only tells the filter the receiver's present error, and over
//!   several τ pulls the position as the error's zero mean allows. A
//!   complementary filter with a long τ would do the same at one time
//!   constant, wrong for either the wander (too short a τ follows it) or
//!   a returning fix (too long a τ takes minutes); the Kalman gains come
//!   from the receiver's own σ/τ. A fix more than `gate_sigma` standard
//!   deviations of the position's and the receiver's whole error off the
//!   prediction (a filter started in the wrong place, a GNSS back after a
//!   loss flown on a drifting attitude) resets position and velocity onto
//!   it (`reset_to_fix`), as a fix after a dead reckoning does, with δp
//!   and b re-initialised as the gap left them. It lands the 8 m/s windy
//!   cycle 16/16 within 1.6 m of the pad on the default receiver, where
//!   the complementary filter lands 13/16 within 5 m (docs/wind-laws.md).
//!
//! Down: always the third-order filter on the baro (`vertical_tau_s`)
//! and the GNSS vertical velocity.
//!
//! Latency: the state is kept per control step for a couple of seconds;
//! a GNSS innovation is formed against the state at the fix's time of
//! validity and its correction added to the present state and to the
//! kept history (AP_InertialNav's and PX4 EKF2's delayed-horizon idea),
//! so 0.12 s at 15 m/s costs no 1.8 m of along-track error.

use crate::problem::{Problems, Validate};
use crate::sensors::gnss::GnssParams;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// `[estimator.nav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavParams {
    /// The horizontal law: `"complementary"` (the default) or
    /// `"receiver_error"`.
    pub horizontal: HorizontalNav,
    /// Horizontal GNSS-position time constant τ (s) of the complementary
    /// filter (2.5: AP_InertialNav TC_XY), and of the dead-reckoning aid's
    /// fusion with either law.
    pub horizontal_tau_s: f64,
    /// The receiver-error filter's model of the GNSS position error;
    /// absent: the class of the receiver flown (`[sensors.gnss]`), as an
    /// autopilot is configured for the receiver it carries.
    pub receiver: Option<ReceiverModel>,
    /// The receiver-error filter's random walk of the integrated velocity
    /// (m/√s): 0.05, an *estimate* (the GNSS velocity's 0.05 m/s white
    /// error integrated over its 0.2 s period is 0.02 m/√s; the rest for
    /// attitude and latency errors).
    pub walk_m_per_sqrt_s: f64,
    /// Innovation gate (standard deviations of the position's and the
    /// receiver's whole error) beyond which the receiver-error filter
    /// takes its position for lost: 5.
    pub gate_sigma: f64,
    /// Vertical baro time constant τ (s): 5, AP_InertialNav TC_Z.
    pub vertical_tau_s: f64,
    /// GNSS velocity gain on v (1/s).
    pub gnss_vel_gain: f64,
    /// GNSS velocity gain on the accelerometer bias (1/s²).
    pub gnss_vel_bias_gain: f64,
    /// The GNSS latency the estimator assumes (s): the time of validity is
    /// arrival − this. 0.12 as the sensor default (PX4 EKF2_GPS_DELAY is
    /// the same idea).
    pub gnss_delay_s: f64,
    /// Use the GNSS vertical velocity in the down channel.
    pub gnss_vertical_velocity: bool,
}

/// `[estimator.nav] horizontal`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HorizontalNav {
    /// AP_InertialNav's third-order filter on the GNSS position.
    Complementary,
    /// The integrated velocity, the receiver's position error modelled:
    /// the default, it lands within 5 m on a 2.5 m-CEP receiver.
    #[default]
    ReceiverError,
}

/// `[estimator.nav.receiver]`: the GNSS horizontal position error as the
/// autopilot models it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReceiverModel {
    /// Gauss-Markov σ per horizontal axis (m).
    pub sigma_m: f64,
    /// Gauss-Markov correlation time (s).
    pub tau_s: f64,
    /// White fix-to-fix jitter σ (m).
    pub noise_m: f64,
}

impl ReceiverModel {
    /// The horizontal model of a receiver class's parameters.
    pub fn of(g: &GnssParams) -> Self {
        Self {
            sigma_m: g.pos_markov_h_m,
            tau_s: g.pos_markov_tau_s,
            noise_m: g.pos_noise_m,
        }
    }
}

impl Validate for ReceiverModel {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; positive[tau_s], non_negative[sigma_m, noise_m]);
    }
}

impl Default for NavParams {
    fn default() -> Self {
        Self {
            horizontal: HorizontalNav::ReceiverError,
            horizontal_tau_s: 2.5,
            receiver: None,
            walk_m_per_sqrt_s: 0.05,
            gate_sigma: 5.0,
            vertical_tau_s: 5.0,
            gnss_vel_gain: 2.0,
            gnss_vel_bias_gain: 0.5,
            gnss_delay_s: 0.12,
            gnss_vertical_velocity: true,
        }
    }
}

impl Validate for NavParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        if let Some(r) = &self.receiver {
            r.validate(&crate::problem::join(path, "receiver"), out);
        }
        crate::check_fields!(out, path, self; positive[horizontal_tau_s, vertical_tau_s, gate_sigma], non_negative[walk_m_per_sqrt_s, gnss_vel_gain, gnss_vel_bias_gain, gnss_delay_s]);
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Kept {
    t_s: f64,
    p: Vector3<f64>,
    v: Vector3<f64>,
}

/// The receiver-error filter's state: the receiver's estimated position
/// error (north, east) and the covariance of [δp, b], shared by both
/// horizontal axes (same model, same fixes).
#[derive(Debug, Clone)]
struct ReceiverError {
    m: ReceiverModel,
    b: Vector2<f64>,
    pp: f64,
    pb: f64,
    bb: f64,
    last_s: Option<f64>,
}

impl ReceiverError {
    fn new(m: ReceiverModel) -> Self {
        Self {
            m,
            b: Vector2::zeros(),
            pp: 0.0,
            pb: 0.0,
            bb: m.sigma_m * m.sigma_m,
            last_s: None,
        }
    }

    /// Carries the model on to `t_s`.
    fn predict(&mut self, t_s: f64, walk: f64) {
        let gap = self.last_s.map_or(0.0, |t0| (t_s - t0).max(0.0));
        self.last_s = Some(t_s);
        let a = (-gap / self.m.tau_s).exp();
        let s2 = self.m.sigma_m * self.m.sigma_m;
        self.b *= a;
        self.bb = a * a * self.bb + s2 * (1.0 - a * a);
        self.pb *= a;
        self.pp += walk * walk * gap;
    }

    /// Whether the horizontal innovation `e` (fix − position at its time
    /// of validity) is beyond `gate` standard deviations of the position's
    /// and the receiver's whole error (not of its estimate's: the gate is
    /// for a state gone wrong, not for a fix off by more than the last
    /// ones).
    fn lost(&self, e: Vector2<f64>, gate: f64) -> bool {
        let bound = self.pp + self.m.sigma_m * self.m.sigma_m + self.m.noise_m * self.m.noise_m;
        (e - self.b).norm_squared() > gate * gate * bound
    }

    /// The position correction for the horizontal innovation `e`, the
    /// model updated.
    fn correct(&mut self, e: Vector2<f64>) -> Vector2<f64> {
        let r = self.m.noise_m * self.m.noise_m;
        let y = e - self.b;
        let s = self.pp + self.bb + 2.0 * self.pb + r;
        let kp = (self.pp + self.pb) / s;
        let kb = (self.pb + self.bb) / s;
        let (hp, hb) = (self.pp + self.pb, self.pb + self.bb);
        self.pp -= kp * hp;
        self.pb -= kp * hb;
        self.bb -= kb * hb;
        self.b += y * kb;
        y * kp
    }

    /// After a reset onto a fix at `t_s`: the position is the fix less the
    /// predicted receiver error, its error that error's.
    fn reset(&mut self, t_s: f64, walk: f64) -> Vector2<f64> {
        self.predict(t_s, walk);
        let r = self.m.noise_m * self.m.noise_m;
        self.pp = self.bb + r;
        self.pb = -self.bb;
        self.b
    }
}

/// The navigation filter's state.
#[derive(Debug, Clone)]
pub struct NavFilter {
    p: NavParams,
    /// Position estimate, NED (m).
    pub p_ned: Vector3<f64>,
    /// Velocity estimate, NED (m/s).
    pub v_ned: Vector3<f64>,
    /// Accelerometer bias estimate, NED (m/s²).
    pub accel_bias_ned: Vector3<f64>,
    /// Baro altitude minus true-altitude estimate at start (m): the
    /// reference that makes baro altitude relative to the start point.
    pub baro_offset_m: Option<f64>,
    /// Kept states, less the corrections applied up to when they were
    /// kept (`shift_*`): a correction moves the whole history by adding
    /// to the shift, not to every entry.
    hist: VecDeque<Kept>,
    shift_p: Vector3<f64>,
    shift_v: Vector3<f64>,
    last_gnss_s: Option<f64>,
    last_baro_s: Option<f64>,
    /// The receiver-error filter (`None`: the complementary one).
    rx: Option<ReceiverError>,
}

impl NavFilter {
    /// Starting at `p_ned` (m), `v_ned` (m/s), no bias and no history.
    pub fn new(p: &NavParams, p_ned: Vector3<f64>, v_ned: Vector3<f64>) -> Self {
        let rx = (p.horizontal == HorizontalNav::ReceiverError).then(|| {
            ReceiverError::new(
                p.receiver
                    .unwrap_or_else(|| ReceiverModel::of(&GnssParams::default())),
            )
        });
        Self {
            p: p.clone(),
            p_ned,
            v_ned,
            accel_bias_ned: Vector3::zeros(),
            baro_offset_m: None,
            hist: VecDeque::with_capacity(128),
            shift_p: Vector3::zeros(),
            shift_v: Vector3::zeros(),
            last_gnss_s: None,
            last_baro_s: None,
            rx,
        }
    }

    /// The receiver-error filter's estimate of the GNSS horizontal position
    /// error (north, east; m); `None` with the complementary filter.
    pub fn receiver_error_ne(&self) -> Option<Vector2<f64>> {
        self.rx.as_ref().map(|r| r.b)
    }

    /// Dead-reckons one IMU sample: `a_ned` = R̂ f + g (m/s²).
    #[inline]
    pub fn propagate(&mut self, a_ned: &Vector3<f64>, dt: f64) {
        let a = a_ned - self.accel_bias_ned;
        self.p_ned += self.v_ned * dt + a * (0.5 * dt * dt);
        self.v_ned += a * dt;
    }

    /// Keeps the state of this control step (call once per step, after
    /// the corrections).
    pub fn keep(&mut self, t_s: f64) {
        self.hist.push_back(Kept {
            t_s,
            p: self.p_ned - self.shift_p,
            v: self.v_ned - self.shift_v,
        });
        while self.hist.front().is_some_and(|k| k.t_s < t_s - 2.0) {
            self.hist.pop_front();
        }
    }

    /// The kept state at `t` (linear interpolation; the present state if
    /// `t` is newer than the history, the oldest if older).
    fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let h = &self.hist;
        let Some(last) = h.back() else {
            return (self.p_ned, self.v_ned);
        };
        if t >= last.t_s {
            return (self.p_ned, self.v_ned);
        }
        let i = h.partition_point(|k| k.t_s < t);
        let (sp, sv) = (self.shift_p, self.shift_v);
        if i == 0 {
            return (h[0].p + sp, h[0].v + sv);
        }
        let (a, b) = (h[i - 1], h[i]);
        let w = (t - a.t_s) / (b.t_s - a.t_s).max(1e-12);
        (a.p + (b.p - a.p) * w + sp, a.v + (b.v - a.v) * w + sv)
    }

    fn apply(&mut self, dp: Vector3<f64>, dv: Vector3<f64>) {
        self.p_ned += dp;
        self.v_ned += dv;
        self.shift_p += dp;
        self.shift_v += dv;
    }

    /// Moves the horizontal position and velocity onto a fix delivered at
    /// `t_arrival_s` (taken at its time of validity, as `fuse_gnss` does),
    /// the accelerometer bias kept: after a dead reckoning the error is
    /// tens to hundreds of metres, which the loop's gains would fly off as
    /// a jump in velocity (ArduPilot's and PX4's EKFs reset the same way
    /// when GNSS returns). The receiver-error filter puts the position on
    /// the fix less the receiver error it predicts over the gap (decayed
    /// towards 0), the position's variance that error's.
    pub fn reset_to_fix(&mut self, t_arrival_s: f64, p_meas: &Vector3<f64>, v_meas: &Vector3<f64>) {
        let (p_then, v_then) = self.at(t_arrival_s - self.p.gnss_delay_s);
        let (ep, ev) = (p_meas - p_then, v_meas - v_then);
        let walk = self.p.walk_m_per_sqrt_s;
        let b = self
            .rx
            .as_mut()
            .map_or(Vector2::zeros(), |r| r.reset(t_arrival_s, walk));
        self.apply(
            Vector3::new(ep.x - b.x, ep.y - b.y, 0.0),
            Vector3::new(ev.x, ev.y, 0.0),
        );
    }

    /// Fuses a GNSS fix delivered at `t_arrival_s`.
    pub fn fuse_gnss(&mut self, t_arrival_s: f64, p_meas: &Vector3<f64>, v_meas: &Vector3<f64>) {
        match self.p.horizontal {
            HorizontalNav::Complementary => self.fuse_complementary(t_arrival_s, p_meas, v_meas),
            HorizontalNav::ReceiverError => self.fuse_receiver_error(t_arrival_s, p_meas, v_meas),
        }
    }

    /// Fuses a dead-reckoned position and velocity standing in for a lost
    /// receiver, "delivered" at `t_arrival_s`: the complementary law at
    /// `horizontal_tau_s` with either horizontal law (the stand-in has no
    /// receiver error to model).
    pub fn fuse_aid(&mut self, t_arrival_s: f64, p_meas: &Vector3<f64>, v_meas: &Vector3<f64>) {
        self.fuse_complementary(t_arrival_s, p_meas, v_meas);
    }

    /// The fix's interval since the last one (s) and its position and
    /// velocity innovations against the state at its time of validity.
    fn innovations(
        &mut self,
        t_arrival_s: f64,
        p_meas: &Vector3<f64>,
        v_meas: &Vector3<f64>,
    ) -> (f64, Vector3<f64>, Vector3<f64>) {
        let t_m = t_arrival_s - self.p.gnss_delay_s;
        let dt = self
            .last_gnss_s
            .map_or(0.2, |t0| (t_arrival_s - t0).clamp(1e-3, 1.0));
        self.last_gnss_s = Some(t_arrival_s);
        let (p_then, v_then) = self.at(t_m);
        (dt, p_meas - p_then, v_meas - v_then)
    }

    fn fuse_complementary(
        &mut self,
        t_arrival_s: f64,
        p_meas: &Vector3<f64>,
        v_meas: &Vector3<f64>,
    ) {
        let (dt, ep, ev) = self.innovations(t_arrival_s, p_meas, v_meas);
        let tau = self.p.horizontal_tau_s;
        let (k1, k2, k3) = (3.0 / tau, 3.0 / (tau * tau), 1.0 / (tau * tau * tau));
        let (kv, kvb) = (self.p.gnss_vel_gain, self.p.gnss_vel_bias_gain);
        // Horizontal: position and velocity; down: velocity only (the baro
        // holds the altitude).
        let ep_h = Vector3::new(ep.x, ep.y, 0.0);
        let ev_h = self.velocity_innovation(&ev);
        let dp = ep_h * (k1 * dt);
        let dv = (ep_h * k2 + ev_h * kv) * dt;
        self.accel_bias_ned -= (ep_h * k3 + ev_h * kvb) * dt;
        self.apply(dp, dv);
    }

    fn fuse_receiver_error(
        &mut self,
        t_arrival_s: f64,
        p_meas: &Vector3<f64>,
        v_meas: &Vector3<f64>,
    ) {
        let (dt, ep, ev) = self.innovations(t_arrival_s, p_meas, v_meas);
        let ev_h = self.velocity_innovation(&ev);
        let (walk, gate) = (self.p.walk_m_per_sqrt_s, self.p.gate_sigma);
        let Some(rx) = self.rx.as_mut() else {
            return;
        };
        rx.predict(t_arrival_s, walk);
        if rx.lost(ep.xy(), gate) {
            // Velocity too: a position this far off came from a velocity
            // error (a dead reckoning on a drifting attitude), which the
            // velocity gain alone would integrate into tens of metres.
            self.reset_to_fix(t_arrival_s, p_meas, v_meas);
            return;
        }
        let dp = rx.correct(ep.xy());
        let (kv, kvb) = (self.p.gnss_vel_gain, self.p.gnss_vel_bias_gain);
        self.accel_bias_ned -= ev_h * (kvb * dt);
        self.apply(Vector3::new(dp.x, dp.y, 0.0), ev_h * (kv * dt));
    }

    /// The velocity innovation the filter uses: horizontal, and down if
    /// `gnss_vertical_velocity`.
    fn velocity_innovation(&self, ev: &Vector3<f64>) -> Vector3<f64> {
        let vz = if self.p.gnss_vertical_velocity {
            1.0
        } else {
            0.0
        };
        Vector3::new(ev.x, ev.y, ev.z * vz)
    }

    /// Fuses a baro altitude (m above the pad, uncorrected) at `t_s`. The
    /// first sample sets the reference against the present estimate.
    pub fn fuse_baro(&mut self, t_s: f64, baro_alt_m: f64) {
        let offset = *self
            .baro_offset_m
            .get_or_insert(baro_alt_m - (-self.p_ned.z));
        let dt = self
            .last_baro_s
            .map_or(0.0, |t0| (t_s - t0).clamp(0.0, 1.0));
        self.last_baro_s = Some(t_s);
        let e = -(baro_alt_m - offset) - self.p_ned.z;
        let tau = self.p.vertical_tau_s;
        let (k1, k2, k3) = (3.0 / tau, 3.0 / (tau * tau), 1.0 / (tau * tau * tau));
        self.accel_bias_ned.z -= k3 * e * dt;
        self.apply(
            Vector3::new(0.0, 0.0, k1 * e * dt),
            Vector3::new(0.0, 0.0, k2 * e * dt),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// A 15 m/s circle of 150 m radius at 60 m, flown `duration_s` by a
    /// filter of `params` started `start_off` (m, NED) from the truth, with
    /// the default receiver's errors (Gauss-Markov σ 2.1 m, τ 60 s, 0.1 m
    /// jitter, 0.05 m/s white velocity) at 5 Hz and an exact accelerometer:
    /// per fix (time, receiver's horizontal error, estimate's, estimate −
    /// fix) (m).
    fn fly_circle(
        params: &NavParams,
        start_off: Vector3<f64>,
        duration_s: f64,
        seed: u64,
    ) -> Vec<(f64, f64, f64, f64)> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
        let g = GnssParams::default();
        let (r, w) = (150.0, 0.1);
        let truth = |t: f64| {
            let (s, c) = (w * t).sin_cos();
            (
                Vector3::new(r * s, r * (1.0 - c), -60.0),
                Vector3::new(r * w * c, r * w * s, 0.0),
                Vector3::new(-r * w * w * s, r * w * w * c, 0.0),
            )
        };
        let (p0, v0, _) = truth(0.0);
        let mut f = NavFilter::new(params, p0 + start_off, v0);
        let a = (-0.2 / g.pos_markov_tau_s).exp();
        let mut markov = Vector2::new(n(), n()) * g.pos_markov_h_m;
        let (dt, mut out) = (0.01, Vec::new());
        for k in 1..=(duration_s / dt).round() as usize {
            let t = k as f64 * dt;
            let (_, _, acc) = truth(t - 0.5 * dt);
            f.propagate(&acc, dt);
            if k % 20 == 0 {
                let (p, v, _) = truth(t);
                markov =
                    markov * a + Vector2::new(n(), n()) * (g.pos_markov_h_m * (1.0 - a * a).sqrt());
                let z = p + Vector3::new(
                    markov.x + g.pos_noise_m * n(),
                    markov.y + g.pos_noise_m * n(),
                    0.0,
                );
                let zv = v + Vector3::new(n(), n(), n()) * g.vel_noise_h_m_s;
                f.fuse_gnss(t, &z, &zv);
                out.push((
                    t,
                    (z - p).xy().norm(),
                    (f.p_ned - p).xy().norm(),
                    (f.p_ned - z).xy().norm(),
                ));
            }
            f.keep(t);
        }
        out
    }

    fn no_delay(horizontal: HorizontalNav) -> NavParams {
        NavParams {
            horizontal,
            gnss_delay_s: 0.0,
            ..NavParams::default()
        }
    }

    fn rms(x: impl Iterator<Item = f64>) -> f64 {
        let v: Vec<f64> = x.collect();
        (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
    }

    #[test]
    fn the_receiver_error_filter_stays_well_inside_the_receivers_wander() {
        // Five minutes, three draws: the complementary filter at 2.5 s
        // follows the receiver (its error ≈ the receiver's); the default
        // keeps the integrated velocity and is a fraction of it.
        for seed in 1..=3 {
            let new = fly_circle(
                &no_delay(HorizontalNav::ReceiverError),
                Vector3::zeros(),
                300.0,
                seed,
            );
            let old = fly_circle(
                &no_delay(HorizontalNav::Complementary),
                Vector3::zeros(),
                300.0,
                seed,
            );
            let rx = rms(new.iter().map(|x| x.1));
            let (e_new, e_old) = (rms(new.iter().map(|x| x.2)), rms(old.iter().map(|x| x.2)));
            let worst = new.iter().map(|x| x.2).fold(0.0, f64::max);
            eprintln!("seed {seed}: receiver {rx:.2} m rms, τ 2.5 s {e_old:.2}, receiver-error {e_new:.2} (worst {worst:.2})");
            assert!(rx > 1.0, "seed {seed}: a receiver error to beat ({rx} m)");
            assert!(
                e_old > 0.7 * rx,
                "seed {seed}: τ 2.5 s {e_old} m vs receiver {rx} m"
            );
            assert!(
                e_new < 0.25 * rx && worst < 1.0,
                "seed {seed}: {e_new} m rms, {worst} m worst vs receiver {rx} m"
            );
        }
    }

    #[test]
    fn a_filter_started_20_m_off_is_on_the_fix_within_a_second() {
        let run = fly_circle(
            &no_delay(HorizontalNav::ReceiverError),
            Vector3::new(20.0, 0.0, 0.0),
            60.0,
            4,
        );
        // The first fix (0.2 s) is past the gate: position and velocity
        // reset onto it, so within a second the estimate is on the fix
        // (its jitter apart) and never again farther from the truth than
        // the receiver's wander (here 2.5-3.5 m) allows.
        let first: Vec<_> = run.iter().filter(|x| x.0 <= 1.0).collect();
        assert!(
            first[0].3 < 0.5 && first.iter().all(|x| x.3 < 0.5),
            "{first:?}"
        );
        let worst = run.iter().map(|x| x.2).fold(0.0, f64::max);
        let rx_worst = run.iter().map(|x| x.1).fold(0.0, f64::max);
        assert!(
            worst < rx_worst + 0.5 && worst < 5.0,
            "{worst} m, receiver {rx_worst} m"
        );
    }

    #[test]
    fn the_receiver_model_and_the_new_keys_are_checked_where_they_are() {
        let toml = "horizontal = \"receiver_error\"\ngate_sigma = 0.0\n[receiver]\nsigma_m = 2.1\ntau_s = 0.0\nnoise_m = 0.1\n";
        let p: NavParams = toml::from_str(toml).unwrap();
        assert_eq!(p.horizontal, HorizontalNav::ReceiverError);
        let mut out = Problems::new();
        p.validate("estimator.nav", &mut out);
        let paths: Vec<&str> = out.iter().map(|x| x.path.as_str()).collect();
        assert_eq!(
            paths,
            ["estimator.nav.receiver.tau_s", "estimator.nav.gate_sigma"]
        );
        assert!(toml::from_str::<NavParams>("horizontal = \"kalman\"").is_err());
    }

    #[test]
    fn a_reset_lands_the_horizontal_state_on_the_fix_and_keeps_the_rest() {
        let mut n = NavFilter::new(
            &NavParams::default(),
            Vector3::new(0.0, 0.0, -50.0),
            Vector3::new(20.0, 0.0, 0.5),
        );
        n.accel_bias_ned = Vector3::new(0.01, 0.02, 0.03);
        n.reset_to_fix(
            1.0,
            &Vector3::new(300.0, -40.0, -10.0),
            &Vector3::new(18.0, 3.0, 9.0),
        );
        assert_eq!(n.p_ned, Vector3::new(300.0, -40.0, -50.0));
        assert_eq!(n.v_ned, Vector3::new(18.0, 3.0, 0.5));
        assert_eq!(n.accel_bias_ned, Vector3::new(0.01, 0.02, 0.03));
    }
}
