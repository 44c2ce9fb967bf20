//! Position and velocity (NED) from the accelerometer, corrected by the
//! GNSS (position and velocity, at their time of validity) and the
//! barometer (down axis): per axis the third-order complementary filter
//! of the legacy ArduPilot AP_InertialNav (states p, v and an
//! accelerometer bias b in NED, triple pole at −1/τ on the position
//! error: k1 = 3/τ, k2 = 3/τ², k3 = 1/τ³), plus a velocity correction
//! from the GNSS velocity (PI: k_v on v, k_vb on b).
//!
//! Latency: the state is kept per control step for a couple of seconds;
//! a GNSS innovation is formed against the state at the fix's time of
//! validity and its correction added to the present state and to the
//! kept history (AP_InertialNav's and PX4 EKF2's delayed-horizon idea),
//! so 0.12 s at 15 m/s costs no 1.8 m of along-track error.

use crate::problem::{Problems, Validate};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// `[estimator.nav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavParams {
    /// Horizontal GNSS-position time constant τ (s): 2.5, AP_InertialNav
    /// TC_XY.
    pub horizontal_tau_s: f64,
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

impl Default for NavParams {
    fn default() -> Self {
        Self {
            horizontal_tau_s: 2.5,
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
        crate::check_fields!(out, path, self; positive[horizontal_tau_s, vertical_tau_s], non_negative[gnss_vel_gain, gnss_vel_bias_gain, gnss_delay_s]);
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Kept {
    t_s: f64,
    p: Vector3<f64>,
    v: Vector3<f64>,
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
}

impl NavFilter {
    /// Starting at `p_ned` (m), `v_ned` (m/s), no bias and no history.
    pub fn new(p: &NavParams, p_ned: Vector3<f64>, v_ned: Vector3<f64>) -> Self {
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
        }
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
    /// when GNSS returns).
    pub fn reset_to_fix(&mut self, t_arrival_s: f64, p_meas: &Vector3<f64>, v_meas: &Vector3<f64>) {
        let (p_then, v_then) = self.at(t_arrival_s - self.p.gnss_delay_s);
        let (ep, ev) = (p_meas - p_then, v_meas - v_then);
        self.apply(Vector3::new(ep.x, ep.y, 0.0), Vector3::new(ev.x, ev.y, 0.0));
    }

    /// Fuses a GNSS fix delivered at `t_arrival_s`.
    pub fn fuse_gnss(&mut self, t_arrival_s: f64, p_meas: &Vector3<f64>, v_meas: &Vector3<f64>) {
        let t_m = t_arrival_s - self.p.gnss_delay_s;
        let dt = self
            .last_gnss_s
            .map_or(0.2, |t0| (t_arrival_s - t0).clamp(1e-3, 1.0));
        self.last_gnss_s = Some(t_arrival_s);
        let (p_then, v_then) = self.at(t_m);
        let ep = p_meas - p_then;
        let ev = v_meas - v_then;
        let tau = self.p.horizontal_tau_s;
        let (k1, k2, k3) = (3.0 / tau, 3.0 / (tau * tau), 1.0 / (tau * tau * tau));
        let (kv, kvb) = (self.p.gnss_vel_gain, self.p.gnss_vel_bias_gain);
        let vz = if self.p.gnss_vertical_velocity {
            1.0
        } else {
            0.0
        };
        // Horizontal: position and velocity; down: velocity only (the baro
        // holds the altitude).
        let ep_h = Vector3::new(ep.x, ep.y, 0.0);
        let ev_h = Vector3::new(ev.x, ev.y, ev.z * vz);
        let dp = ep_h * (k1 * dt);
        let dv = (ep_h * k2 + ev_h * kv) * dt;
        self.accel_bias_ned -= (ep_h * k3 + ev_h * kvb) * dt;
        self.apply(dp, dv);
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
