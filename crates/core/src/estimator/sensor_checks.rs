//! The magnetometer and barometer checks of `estimator::health` (issue 21):
//! each reading against what the inertial propagation predicts for it.
//!
//! - **Magnetometer**: the measured field against the reference field
//!   rotated into the body by a reference attitude, as a whole vector
//!   (the angle between the two and the ratio of their norms). The
//!   reference is propagated on this period's gyro samples (less the
//!   estimated bias) from the estimate of the period's start, and pulled
//!   to the estimate only slowly, so that a disturbance the estimator
//!   starts to follow is still seen. A tilt error of the reference moves
//!   the vector by at most the error itself, where the field's heading
//!   alone moves by the error × tan(inclination) (1.4× at 55°). The check
//!   is held while the body turns faster than `MAG_RATE_RAD_S`: there the
//!   magnetometer's own instant and the period's end differ by degrees of
//!   rotation. While the field is rejected the reference runs on the gyros
//!   alone: pulled to an estimate that has lost its heading aid it would
//!   follow the estimate's drift and never let the field back.
//! - **Barometer**: each sample against the previous one carried on by the
//!   estimated vertical speed. A jump beyond `baro_jump_m` (the noise is
//!   ~0.1 m at 50 Hz; no aircraft climbs metres in 20 ms) is a step of
//!   the sensor: its size is taken off every later sample (`offset_m`),
//!   so the height the estimator flies does not move. A step back (the
//!   fault clearing) is one more jump, which cancels the offset.

use crate::sensors::baro::isa_pressure_pa;
use crate::sensors::{BaroSample, ImuSample, MagSample};
use nalgebra::{UnitQuaternion, Vector3};

/// Body rate above which the magnetic check is held (rad/s).
pub const MAG_RATE_RAD_S: f64 = 1.5;
/// Relative change of the field's norm taken as a disturbance.
pub const MAG_NORM_TOLERANCE: f64 = 0.2;

/// The rotation vector (rad) from `a` to `b` in `a`'s axes, the short way
/// round (`q` and `−q` are the same attitude).
fn rotation_to(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> Vector3<f64> {
    let d = a.inverse() * b;
    let d = if d.w < 0.0 {
        UnitQuaternion::new_unchecked(-d.into_inner())
    } else {
        d
    };
    d.scaled_axis()
}

/// What the magnetic check found in one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagInnovation {
    /// Angle between the measured and the expected field (°).
    pub angle_deg: f64,
    /// |measured| / |expected| − 1.
    pub norm_error: f64,
    /// Heading of the measured field through the reference attitude less
    /// the reference field's heading (°): the size a user reads.
    pub heading_deg: f64,
}

/// The magnetometer's reference attitude.
#[derive(Debug, Clone)]
pub struct MagReference {
    field_ned_ut: Vector3<f64>,
    q_ref: Option<UnitQuaternion<f64>>,
    /// The gyro bias the reference has learnt beyond the estimator's
    /// (rad/s, body).
    bias_body: Vector3<f64>,
    /// The mean body rate of the last period (rad/s).
    pub rate_rad_s: f64,
}

impl MagReference {
    /// For the reference Earth field `field_ned_ut` (NED, µT).
    pub fn new(field_ned_ut: &[f64; 3]) -> Self {
        Self {
            field_ned_ut: Vector3::from(*field_ned_ut),
            q_ref: None,
            bias_body: Vector3::zeros(),
            rate_rad_s: 0.0,
        }
    }

    /// One period: the reference pulled toward `q_est` (the estimate at
    /// the period's start) with the time constant `tau_s` unless `hold`,
    /// then carried over the period on the gyro samples `imu` less `bias`
    /// and its own bias estimate; without samples on `w_fallback` (rad/s)
    /// for `ts`. The pull is proportional and integral (the integral at
    /// twice the time constant: critically damped): the estimator learns
    /// the gyro bias only in calm flight, and a proportional pull alone
    /// would leave the reference the remaining bias × `tau_s` behind
    /// (0.8°/s × 30 s in a dispersed take-off: a false alarm).
    #[allow(clippy::too_many_arguments)]
    pub fn propagate(
        &mut self,
        q_est: &UnitQuaternion<f64>,
        tau_s: f64,
        hold: bool,
        imu: &[ImuSample],
        bias: &Vector3<f64>,
        w_fallback: &Vector3<f64>,
        ts: f64,
    ) {
        let q = self.q_ref.get_or_insert(*q_est);
        if !hold {
            let e = rotation_to(q, q_est);
            *q *= UnitQuaternion::from_scaled_axis(e * (ts / tau_s).min(1.0));
            self.bias_body -= e * (ts / (4.0 * tau_s * tau_s));
        }
        let bias = bias + self.bias_body;
        let mut angle = Vector3::zeros();
        let mut dt = 0.0;
        for s in imu {
            let d = (s.gyro_rad_s - bias) * s.dt_s;
            *q *= UnitQuaternion::from_scaled_axis(d);
            angle += d;
            dt += s.dt_s;
        }
        if imu.is_empty() {
            angle = (w_fallback - self.bias_body) * ts;
            *q *= UnitQuaternion::from_scaled_axis(angle);
            dt = ts;
        }
        self.rate_rad_s = if dt > 0.0 { angle.norm() / dt } else { 0.0 };
    }

    /// The sample `m` against the field expected through the reference.
    pub fn innovation(&self, m: &MagSample) -> Option<MagInnovation> {
        let q = self.q_ref?;
        let expected = q.inverse_transform_vector(&self.field_ned_ut);
        let measured = m.field_body_ut;
        if measured.norm() < 1e-6 || expected.norm() < 1e-6 {
            return None;
        }
        let f = q * measured;
        let heading =
            crate::frames::wrap_pi(f.y.atan2(f.x) - self.field_ned_ut.y.atan2(self.field_ned_ut.x));
        Some(MagInnovation {
            angle_deg: expected.angle(&measured).to_degrees(),
            norm_error: measured.norm() / expected.norm() - 1.0,
            heading_deg: heading.to_degrees(),
        })
    }
}

/// The barometer's jump check and the offset it takes off.
#[derive(Debug, Clone, Default)]
pub struct BaroJump {
    /// The last sample as corrected: time (s), altitude (m).
    last: Option<(f64, f64)>,
    /// The steps found so far, summed (m): taken off each sample.
    pub offset_m: f64,
}

impl BaroJump {
    /// Corrects `b` by the offset found so far and checks it against the
    /// last sample carried on by `climb_m_s` (up positive); a jump beyond
    /// `gate_m` is added to the offset (and taken off `b`) and returned.
    pub fn check(&mut self, b: &mut BaroSample, climb_m_s: f64, gate_m: f64) -> Option<f64> {
        let raw = b.altitude_m;
        let mut jump = None;
        if let Some((t0, h0)) = self.last {
            let predicted = h0 + climb_m_s * (b.t_s - t0).max(0.0);
            let d = raw - self.offset_m - predicted;
            if d.abs() > gate_m {
                self.offset_m += d;
                jump = Some(d);
            }
        }
        if self.offset_m != 0.0 {
            let h = raw - self.offset_m;
            // The pressure moved with the altitude as the ISA relates them
            // (the reference pressure cancels in the ratio).
            b.pressure_pa *= isa_pressure_pa(h, 1.0) / isa_pressure_pa(raw, 1.0);
            b.altitude_m = h;
        }
        self.last = Some((b.t_s, b.altitude_m));
        jump
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baro(t_s: f64, h: f64) -> BaroSample {
        BaroSample {
            t_s,
            pressure_pa: isa_pressure_pa(h, 101_325.0),
            altitude_m: h,
        }
    }

    #[test]
    fn a_baro_jump_is_taken_off_and_its_return_cancels_it() {
        let mut j = BaroJump::default();
        // Climbing at 2 m/s, samples at 50 Hz, a 5 m step at 1 s and back
        // at 2 s.
        let mut found = Vec::new();
        for k in 0..150 {
            let t = k as f64 * 0.02;
            let step = if (50..100).contains(&k) { 5.0 } else { 0.0 };
            let mut b = baro(t, 10.0 + 2.0 * t + step);
            if let Some(d) = j.check(&mut b, 2.0, 2.0) {
                found.push((k, d));
            }
            // The corrected reading is the true altitude, its pressure the
            // ISA one of it.
            assert!((b.altitude_m - (10.0 + 2.0 * t)).abs() < 1e-9, "{k}");
            let p = isa_pressure_pa(b.altitude_m, 101_325.0);
            assert!((b.pressure_pa - p).abs() < 1e-6, "{k}");
        }
        assert_eq!(found.len(), 2, "{found:?}");
        assert_eq!(found[0].0, 50);
        assert!((found[0].1 - 5.0).abs() < 1e-9);
        assert!((found[1].1 + 5.0).abs() < 1e-9);
        assert!(j.offset_m.abs() < 1e-9);
    }

    #[test]
    fn the_field_turned_30_degrees_about_the_vertical_is_17_degrees_off_as_a_vector() {
        let field = [25.5, 0.5, 36.5];
        let mut m = MagReference::new(&field);
        let q = UnitQuaternion::from_euler_angles(0.1, 1.4, 0.7);
        m.propagate(
            &q,
            1.0,
            false,
            &[],
            &Vector3::zeros(),
            &Vector3::zeros(),
            0.02,
        );
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (-30f64).to_radians());
        let f = q.inverse_transform_vector(&(turn * Vector3::from(field)));
        let i = m
            .innovation(&MagSample {
                t_s: 0.0,
                field_body_ut: f,
            })
            .unwrap();
        // 2 asin(cos 55° sin 15°): the horizontal part's chord.
        assert!((i.angle_deg - 17.1).abs() < 0.2, "{i:?}");
        assert!(i.norm_error.abs() < 1e-12);
        assert!((i.heading_deg + 30.0).abs() < 1e-9, "{i:?}");
    }

    #[test]
    fn the_reference_learns_a_gyro_bias_the_estimate_does_not_have() {
        let field = [25.5, 0.5, 36.5];
        let mut m = MagReference::new(&field);
        // Hovering still, nose up; the gyro reads 0.8°/s about body x (the
        // vertical) that the estimator's bias does not know.
        let q = UnitQuaternion::from_euler_angles(0.0, 1.5, 0.3);
        let imu = [ImuSample {
            t_s: 0.0,
            dt_s: 0.02,
            gyro_rad_s: Vector3::new(0.8f64.to_radians(), 0.0, 0.0),
            accel_m_s2: Vector3::zeros(),
        }];
        let f = q.inverse_transform_vector(&Vector3::from(field));
        let sample = MagSample {
            t_s: 0.0,
            field_body_ut: f,
        };
        let mut worst: f64 = 0.0;
        for k in 0..5000 {
            // The estimate on the far sign every other step: the same
            // attitude.
            let qe = if k % 2 == 0 {
                q
            } else {
                UnitQuaternion::new_unchecked(-q.into_inner())
            };
            m.propagate(
                &qe,
                5.0,
                false,
                &imu,
                &Vector3::zeros(),
                &Vector3::zeros(),
                0.02,
            );
            if k > 4000 {
                worst = worst.max(m.innovation(&sample).unwrap().angle_deg);
            }
        }
        // After 80 s the bias is learnt: no lag left (a proportional pull
        // alone would stay 0.8°/s × 5 s = 4° off).
        assert!(worst < 0.1, "{worst}");
    }
}
