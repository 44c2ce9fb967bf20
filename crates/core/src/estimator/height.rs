//! Height above the ground from the downward rangefinder (issue 20): the
//! reading less the sensor's ground clearance, times the cosine of the
//! beam's angle from the vertical in the *estimated* attitude — what an
//! autopilot has (ArduPilot's `RNGFND1_GNDCLEAR`, PX4 EKF2's range tilt
//! correction).
//!
//! A reading is used when the estimated tilt is within `max_tilt_deg`
//! (the cosine's error grows with tan θ · the attitude error). Between
//! readings, and for `hold_s` after the last usable one (a lost return, a
//! tilt past the limit), the height is carried on by the estimated
//! vertical speed; after that it is `None` and the landing falls back to
//! the navigation altitude. Over flat ground only: the terrain is the
//! plane of the pad.

use crate::problem::{Problems, Validate};
use crate::sensors::rangefinder::beam_ned;
use crate::sensors::RangeSample;
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// `[estimator.height]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeightParams {
    /// The sensor's distance to the ground standing on the pad (m), as
    /// configured in the autopilot: 0.25, the sensor default's.
    pub ground_clearance_m: f64,
    /// Largest estimated tilt of the beam from the vertical with a reading
    /// used (deg): 40, inside the sensor's 45° return cone.
    pub max_tilt_deg: f64,
    /// How long the height is carried on by the estimated vertical speed
    /// after the last usable reading (s): 0.3 (15 control periods), a
    /// choice: a gust's tilt past the limit lasts less, a lost sensor is
    /// given up on soon.
    pub hold_s: f64,
}

impl Default for HeightParams {
    fn default() -> Self {
        Self {
            ground_clearance_m: 0.25,
            max_tilt_deg: 40.0,
            hold_s: 0.3,
        }
    }
}

impl Validate for HeightParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; non_negative[ground_clearance_m, hold_s]);
        crate::require!(
            out,
            path,
            self.max_tilt_deg,
            |v| v > 0.0 && v < 90.0,
            "must be in (0, 90) degrees, got {v}"
        );
    }
}

/// The height filter's state.
#[derive(Debug, Clone)]
pub struct HeightFilter {
    p: HeightParams,
    cos_max_tilt: f64,
    /// (time of the last usable reading (s), height now (m)).
    last: Option<(f64, f64)>,
    t_s: f64,
}

impl HeightFilter {
    /// No height until the first usable reading.
    pub fn new(p: &HeightParams) -> Self {
        Self {
            p: p.clone(),
            cos_max_tilt: p.max_tilt_deg.to_radians().cos(),
            last: None,
            t_s: 0.0,
        }
    }

    /// The height of one reading at estimated attitude `q`, when usable.
    pub fn of_reading(&self, range_m: f64, q: &UnitQuaternion<f64>) -> Option<f64> {
        let cos_tilt = beam_ned(q).z;
        (cos_tilt >= self.cos_max_tilt)
            .then(|| ((range_m - self.p.ground_clearance_m) * cos_tilt).max(0.0))
    }

    /// The control step at `t_s` with the period's reading (`None`: none
    /// arrived), the estimated attitude and velocity (NED): the height
    /// above the ground (m), `None` once `hold_s` has passed without a
    /// usable reading.
    pub fn update(
        &mut self,
        t_s: f64,
        sample: Option<&RangeSample>,
        q: &UnitQuaternion<f64>,
        v_ned: &Vector3<f64>,
    ) -> Option<f64> {
        let dt = t_s - self.t_s;
        self.t_s = t_s;
        let fresh = sample
            .and_then(|s| s.range_m)
            .and_then(|r| self.of_reading(r, q));
        self.last = match (fresh, self.last) {
            (Some(h), _) => Some((t_s, h)),
            (None, Some((t0, h))) if t_s - t0 <= self.p.hold_s + 1e-9 => {
                Some((t0, (h - v_ned.z * dt).max(0.0)))
            }
            _ => None,
        };
        self.last.map(|(_, h)| h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::q_nose_down;

    fn sample(t_s: f64, range_m: Option<f64>) -> RangeSample {
        RangeSample { t_s, range_m }
    }

    #[test]
    fn a_tilted_reading_is_corrected_by_the_estimated_attitude() {
        let f = HeightFilter::new(&HeightParams::default());
        let tilt = 30f64.to_radians();
        let q = q_nose_down() * UnitQuaternion::from_euler_angles(0.0, tilt, 0.0);
        let h = f.of_reading(2.0 / tilt.cos() + 0.25, &q).unwrap();
        assert!((h - 2.0).abs() < 1e-12, "{h}");
        let too_much = q_nose_down() * UnitQuaternion::from_euler_angles(0.0, 0.0, 0.8);
        assert_eq!(f.of_reading(2.0, &too_much), None);
    }

    #[test]
    fn the_height_is_held_for_hold_s_then_dropped() {
        let mut f = HeightFilter::new(&HeightParams::default());
        let q = q_nose_down();
        let down = Vector3::new(0.0, 0.0, 0.5);
        assert_eq!(f.update(0.0, None, &q, &down), None);
        let h = f.update(0.02, Some(&sample(0.02, Some(1.25))), &q, &down);
        assert_eq!(h, Some(1.0));
        // No return: carried on by the vertical speed, 1 cm per period.
        let h = f
            .update(0.04, Some(&sample(0.04, None)), &q, &down)
            .unwrap();
        assert!((h - 0.99).abs() < 1e-12, "{h}");
        let mut t = 0.04;
        let mut last = None;
        while t < 0.5 {
            t += 0.02;
            last = f.update(t, None, &q, &down).map(|h| (t, h));
            if last.is_none() {
                break;
            }
        }
        assert!((t - 0.34).abs() < 1e-9, "dropped at {t}");
        assert_eq!(last, None);
    }
}
