//! Attitude filters in quaternion form (body → NED), so nothing is
//! singular at the tail-sitter's ±90° pitch: the gyro is integrated as a
//! rotation, and the corrections are small rotations about NED axes built
//! from vector cross products (Mahony, Hamel, Pflimlin, IEEE TAC 2008).
//!
//! - `paper`: the complementary filter the paper's loops read (§4.1-4.2):
//!   gyro integration pulled toward the accelerometer's vertical with a
//!   fixed crossover k_acc and toward the magnetometer's heading with
//!   k_mag. No bias estimate, no gating: in a turn the accelerometer's
//!   apparent vertical tilts by atan(a_c / g) and the filter follows it.
//! - `aided`: Mahony PI with gyro-bias estimation whose tilt reference is
//!   the GNSS-measured acceleration: the IMU's NED specific-force integral
//!   over a window is compared with the GNSS velocity change over the same
//!   window minus g Δt, both at the fix's time of validity (so the
//!   latency is handled). Without fresh GNSS it falls back to gravity,
//!   gated off when |f| departs from g. Magnetometer: heading only (its
//!   error projected on NED z, as PX4 attitude_estimator_q) in both.

use crate::problem::{Problems, Validate};
use crate::sensors::GRAVITY_M_S2;
use nalgebra::{Quaternion, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Which attitude filter flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeFilterKind {
    /// The paper's complementary filter (accelerometer tilt, magnetometer
    /// heading, no bias estimate).
    Paper,
    /// Mahony with a gyro bias estimate, its tilt reference from the GNSS
    /// acceleration: right in turns and through the transition.
    Aided,
}

/// `[estimator.paper]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PaperParams {
    /// Accelerometer crossover (1/s): 1.0, the textbook α = 0.98 at 50 Hz
    /// (τ = α Ts / (1 − α) ≈ 1 s). The paper gives no figure.
    pub k_acc: f64,
    /// Magnetometer heading crossover (1/s).
    pub k_mag: f64,
}

impl Default for PaperParams {
    fn default() -> Self {
        Self {
            k_acc: 1.0,
            k_mag: 0.5,
        }
    }
}

/// `[estimator.aided]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AidedParams {
    /// Proportional tilt gain (1/s).
    pub k_p: f64,
    /// Integral (gyro bias) gain (1/s²); 0 = no bias estimate.
    pub k_i: f64,
    /// Magnetometer heading gain (1/s).
    pub k_mag: f64,
    /// GNSS acceleration window (s): longer is less noisy (0.05 m/s
    /// velocity noise is 0.12 m/s² ≈ 0.7° over 0.6 s) but slower.
    pub gnss_window_s: f64,
    /// GNSS aiding is used while its last fix is younger than this (s);
    /// otherwise gated gravity.
    pub gnss_timeout_s: f64,
    /// Gravity fallback: accelerometer weight falls linearly to 0 as
    /// ||f| − g| reaches this fraction of g.
    pub gravity_gate: f64,
    /// Bias estimate limit per axis (rad/s): 0.05, PX4 ATT_BIAS_MAX.
    pub bias_max_rad_s: f64,
    /// Bias learning only below this body rate (rad/s): 0.175, PX4.
    pub bias_learn_max_rate_rad_s: f64,
    /// Bias learning only while the tilt / heading error is below this
    /// (rad), so a large initial error does not wind the bias up.
    pub bias_learn_max_error_rad: f64,
}

impl Default for AidedParams {
    fn default() -> Self {
        Self {
            k_p: 1.0,
            k_i: 0.1,
            k_mag: 0.5,
            gnss_window_s: 0.6,
            gnss_timeout_s: 0.5,
            gravity_gate: 0.1,
            bias_max_rad_s: 0.05,
            bias_learn_max_rate_rad_s: 0.175,
            bias_learn_max_error_rad: 0.05,
        }
    }
}

impl Validate for PaperParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; non_negative[k_acc, k_mag]);
    }
}

impl Validate for AidedParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; non_negative[k_p, k_i, k_mag], positive[gnss_window_s, gnss_timeout_s, gravity_gate], non_negative[bias_max_rad_s, bias_learn_max_rate_rad_s], positive[bias_learn_max_error_rad]);
    }
}

/// q ⊗ exp(θ/2) for a small rotation vector θ (rad), by the series of
/// sin and cos to 4th order (|θ| < 0.1 per IMU sample: error < 1e-9).
#[inline]
pub fn rotate_body(q: &Quaternion<f64>, theta: &Vector3<f64>) -> Quaternion<f64> {
    q * small_rotation(theta)
}

#[inline]
fn small_rotation(theta: &Vector3<f64>) -> Quaternion<f64> {
    let h = theta * 0.5;
    let n2 = h.norm_squared();
    let w = 1.0 - n2 * 0.5 + n2 * n2 / 24.0;
    let s = 1.0 - n2 / 6.0;
    Quaternion::new(w, s * h.x, s * h.y, s * h.z)
}

/// The tilt error (rad, NED) that turns the estimated direction `est_ned`
/// of a vector toward its reference `ref_ned`: the cross product of the
/// unit vectors (sin of the angle). Zero when either is degenerate.
#[inline]
pub fn tilt_error(est_ned: &Vector3<f64>, ref_ned: &Vector3<f64>) -> Vector3<f64> {
    let n = est_ned.norm() * ref_ned.norm();
    if n < 1e-9 {
        return Vector3::zeros();
    }
    est_ned.cross(ref_ned) / n
}

/// Heading error (rad, about NED z) between a measured field direction in
/// NED and the reference field's horizontal direction.
#[inline]
pub fn heading_error(mag_ned: &Vector3<f64>, ref_h: &Vector2<f64>) -> f64 {
    let m = Vector2::new(mag_ned.x, mag_ned.y);
    let n = m.norm() * ref_h.norm();
    if n < 1e-9 {
        return 0.0;
    }
    (m.x * ref_h.y - m.y * ref_h.x) / n
}

/// Attitude from the mean specific force (body) and the field (body),
/// given the reference field's horizontal direction (TRIAD): down from
/// −f, east from down × field, then rotated by the declination.
pub fn attitude_from_vectors(
    f_body: &Vector3<f64>,
    mag_body: &Vector3<f64>,
    ref_h: &Vector2<f64>,
) -> Option<UnitQuaternion<f64>> {
    let d = -f_body.try_normalize(1e-6)?;
    let e = d.cross(mag_body).try_normalize(1e-6)?;
    let n = e.cross(&d);
    // Rows: the NED axes in body coordinates; R maps body to "magnetic" NED.
    let r = nalgebra::Matrix3::from_rows(&[n.transpose(), e.transpose(), d.transpose()]);
    let q_mag = UnitQuaternion::from_matrix(&r);
    let decl = ref_h.y.atan2(ref_h.x);
    Some(UnitQuaternion::from_axis_angle(&Vector3::z_axis(), decl) * q_mag)
}

/// A sample of the IMU's NED specific-force integral.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stamp {
    t_s: f64,
    value: Vector3<f64>,
}

/// Linear interpolation of a stamped history at `t` (None outside it).
fn interpolate(h: &VecDeque<Stamp>, t: f64) -> Option<Vector3<f64>> {
    let first = h.front()?;
    if t < first.t_s - 1e-9 || t > h.back()?.t_s + 1e-9 {
        return None;
    }
    let i = h.partition_point(|s| s.t_s < t);
    if i == 0 {
        return Some(first.value);
    }
    if i >= h.len() {
        return Some(h[h.len() - 1].value);
    }
    let (a, b) = (h[i - 1], h[i]);
    let w = if b.t_s > a.t_s {
        (t - a.t_s) / (b.t_s - a.t_s)
    } else {
        1.0
    };
    Some(a.value + (b.value - a.value) * w)
}

/// The attitude filter's state.
#[derive(Debug, Clone)]
pub struct AttitudeFilter {
    /// Which filter this is.
    pub kind: AttitudeFilterKind,
    paper: PaperParams,
    aided: AidedParams,
    ref_h: Vector2<f64>,
    /// Estimated attitude, body → NED (renormalised each control step).
    pub q: UnitQuaternion<f64>,
    /// Estimated gyro bias, body axes (rad/s).
    pub gyro_bias: Vector3<f64>,
    /// ∫ R̂ f dt (m/s, NED) since start, and its history per control step.
    d_sf: Vector3<f64>,
    d_hist: VecDeque<Stamp>,
    /// GNSS velocities at their times of validity.
    v_hist: VecDeque<Stamp>,
    last_gnss_corr_s: Option<f64>,
    /// Whether the last control step used the GNSS tilt reference.
    pub gnss_aided: bool,
    /// The airspeed along the nose (m/s) while the estimator dead-reckons
    /// wing-borne without GNSS: the gravity fallback then levels on the
    /// accelerometer less the centripetal ω × V (the "airspeed-aided"
    /// reference of PX4/ArduPilot), which in a turn is what the
    /// accelerometer reads on top of gravity. `None` otherwise.
    pub airspeed_aid_m_s: Option<f64>,
    /// No GNSS rotor-borne: the tilt is held on the gyros, the
    /// accelerometer not fused (`Estimator::hold_tilt_on_gyros`).
    pub gyro_tilt: bool,
}

impl AttitudeFilter {
    /// Starting at the attitude `q0`, zero bias; `field_ned` is the
    /// reference Earth field, NED (µT), of which only the horizontal
    /// direction is used.
    pub fn new(
        kind: AttitudeFilterKind,
        paper: &PaperParams,
        aided: &AidedParams,
        field_ned: &Vector3<f64>,
        q0: UnitQuaternion<f64>,
    ) -> Self {
        Self {
            kind,
            paper: paper.clone(),
            aided: aided.clone(),
            ref_h: Vector2::new(field_ned.x, field_ned.y),
            q: q0,
            gyro_bias: Vector3::zeros(),
            d_sf: Vector3::zeros(),
            d_hist: VecDeque::with_capacity(128),
            v_hist: VecDeque::with_capacity(16),
            last_gnss_corr_s: None,
            gnss_aided: false,
            airspeed_aid_m_s: None,
            gyro_tilt: false,
        }
    }

    /// The reference field's horizontal direction (N, E).
    pub fn ref_h(&self) -> Vector2<f64> {
        self.ref_h
    }

    /// Integrates one IMU sample; returns the specific force in NED.
    #[inline]
    pub fn propagate(
        &mut self,
        gyro: &Vector3<f64>,
        accel: &Vector3<f64>,
        dt: f64,
    ) -> Vector3<f64> {
        let w = gyro - self.gyro_bias;
        self.q = UnitQuaternion::new_unchecked(rotate_body(self.q.quaternion(), &(w * dt)));
        let f_ned = self.q * accel;
        self.d_sf += f_ned * dt;
        f_ned
    }

    /// The control-step correction. `f_mean_body`: mean specific force of
    /// the period (body); `mag_body`: a new field sample; `gnss_vel`: a new
    /// GNSS velocity with its time of validity; `w_body`: bias-corrected
    /// rate (for bias-learning gating).
    pub fn correct(
        &mut self,
        t_s: f64,
        ts: f64,
        f_mean_body: Option<&Vector3<f64>>,
        mag_body: Option<&Vector3<f64>>,
        gnss_vel: Option<(f64, Vector3<f64>)>,
        w_body: &Vector3<f64>,
    ) {
        self.q = UnitQuaternion::new_normalize(self.q.into_inner());
        self.d_hist.push_back(Stamp {
            t_s,
            value: self.d_sf,
        });
        let g_ned = Vector3::new(0.0, 0.0, GRAVITY_M_S2);
        let keep = self.aided.gnss_window_s + 2.0;
        while self.d_hist.front().is_some_and(|s| s.t_s < t_s - keep) {
            self.d_hist.pop_front();
        }
        // Raw errors × their time weight (rad): tilt and heading.
        let mut e_acc = Vector3::zeros();
        let mut e_mag = 0.0;
        // Largest error seen this step (sin of the angle), for bias gating.
        let mut err = 0.0_f64;
        let up = Vector3::new(0.0, 0.0, -1.0);
        match self.kind {
            AttitudeFilterKind::Paper => {
                if let Some(f) = f_mean_body {
                    e_acc = tilt_error(&(self.q * f), &up) * ts;
                }
            }
            AttitudeFilterKind::Aided => {
                if let Some((t_m, v)) = gnss_vel {
                    self.v_hist.push_back(Stamp { t_s: t_m, value: v });
                    while self.v_hist.len() > 64 {
                        self.v_hist.pop_front();
                    }
                    if let Some(e) = self.gnss_tilt_error(t_m, &v, &g_ned) {
                        err = err.max(e.norm());
                        let since = self
                            .last_gnss_corr_s
                            .map_or(ts, |t0| (t_s - t0).clamp(0.0, self.aided.gnss_timeout_s));
                        e_acc = e * since;
                        self.last_gnss_corr_s = Some(t_s);
                    }
                }
                self.gnss_aided = self
                    .last_gnss_corr_s
                    .is_some_and(|t0| t_s - t0 <= self.aided.gnss_timeout_s);
                if !self.gnss_aided && !self.gyro_tilt {
                    if let Some(f) = f_mean_body {
                        let f = match self.airspeed_aid_m_s {
                            Some(v) => f - w_body.cross(&Vector3::new(v, 0.0, 0.0)),
                            None => *f,
                        };
                        let dev = (f.norm() - GRAVITY_M_S2).abs() / GRAVITY_M_S2;
                        let w = (1.0 - dev / self.aided.gravity_gate).clamp(0.0, 1.0);
                        let e = tilt_error(&(self.q * f), &up);
                        err = err.max(e.norm() * w);
                        e_acc = e * (w * ts);
                    }
                }
            }
        }
        if let Some(m) = mag_body {
            let e = heading_error(&(self.q * m), &self.ref_h);
            err = err.max(e.abs());
            e_mag = e * ts;
        }
        let (k_acc, k_mag) = match self.kind {
            AttitudeFilterKind::Paper => (self.paper.k_acc, self.paper.k_mag),
            AttitudeFilterKind::Aided => (self.aided.k_p, self.aided.k_mag),
        };
        let eps_ned = e_acc * k_acc + Vector3::new(0.0, 0.0, e_mag * k_mag);
        self.q = UnitQuaternion::new_normalize(small_rotation(&eps_ned) * self.q.into_inner());
        if self.kind == AttitudeFilterKind::Aided
            && self.aided.k_i > 0.0
            && w_body.norm() < self.aided.bias_learn_max_rate_rad_s
            && err < self.aided.bias_learn_max_error_rad
        {
            let e_body = self
                .q
                .inverse_transform_vector(&(e_acc + Vector3::new(0.0, 0.0, e_mag)));
            let m = self.aided.bias_max_rad_s;
            self.gyro_bias = (self.gyro_bias - e_body * self.aided.k_i).map(|b| b.clamp(-m, m));
        }
    }

    /// Tilt error from the GNSS acceleration over the window ending at the
    /// fix's time of validity `t_m`.
    fn gnss_tilt_error(
        &self,
        t_m: f64,
        v_m: &Vector3<f64>,
        g_ned: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let w = self.aided.gnss_window_s;
        let old = self.v_hist.iter().rev().find(|s| t_m - s.t_s >= w - 1e-6)?;
        let dt = t_m - old.t_s;
        if dt > 2.0 * w + 0.5 {
            return None;
        }
        let d_imu = interpolate(&self.d_hist, t_m)? - interpolate(&self.d_hist, old.t_s)?;
        let reference = (v_m - old.value) - g_ned * dt;
        Some(tilt_error(&d_imu, &reference))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::q_nose_down;

    #[test]
    fn small_rotation_matches_the_exponential() {
        let th = Vector3::new(0.03, -0.02, 0.05);
        let a = UnitQuaternion::from_scaled_axis(th).into_inner();
        let b = small_rotation(&th);
        assert!((a.coords - b.coords).norm() < 1e-9);
    }

    #[test]
    fn triad_recovers_the_nose_down_hover_with_heading() {
        let field = Vector3::new(25.5, 0.5, 36.5);
        let ref_h = Vector2::new(field.x, field.y);
        for yaw in [0.0, 1.0, -2.5] {
            let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * q_nose_down();
            let f_body = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY_M_S2));
            let m_body = q.inverse_transform_vector(&field);
            let est = attitude_from_vectors(&f_body, &m_body, &ref_h).unwrap();
            assert!(est.angle_to(&q) < 1e-9, "yaw {yaw}: {}", est.angle_to(&q));
        }
    }

    #[test]
    fn tilt_error_turns_the_estimate_toward_the_reference() {
        let est = Vector3::new(0.1, 0.0, -1.0);
        let r = Vector3::new(0.0, 0.0, -1.0);
        let e = tilt_error(&est, &r);
        let turned = UnitQuaternion::from_scaled_axis(e * 0.5) * est;
        assert!(turned.x.abs() < est.x.abs());
    }

    /// A coordinated 15° banked turn at 20 m/s, nose north, the estimate
    /// right: the plain gravity fallback pulls it toward the level (the
    /// accelerometer also reads the centripetal acceleration), the
    /// airspeed-aided one leaves it where it is.
    #[test]
    fn the_airspeed_aided_fallback_holds_a_right_attitude_in_a_turn() {
        let (v, bank) = (20.0, 15.0_f64.to_radians());
        let omega = GRAVITY_M_S2 * bank.tan() / v;
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), bank);
        let f_ned = Vector3::new(0.0, omega * v, -GRAVITY_M_S2);
        let f_body = q.inverse_transform_vector(&f_ned);
        let w_body = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, omega));
        let moved = |aid: Option<f64>| {
            let mut a = AttitudeFilter::new(
                AttitudeFilterKind::Aided,
                &PaperParams::default(),
                &AidedParams::default(),
                &Vector3::new(25.5, 0.5, 36.5),
                q,
            );
            a.airspeed_aid_m_s = aid;
            a.correct(0.01, 0.01, Some(&f_body), None, None, &w_body);
            a.q.angle_to(&q)
        };
        assert!(moved(None) > 1e-4, "{}", moved(None));
        assert!(moved(Some(v)) < 1e-12, "{}", moved(Some(v)));
    }
}
