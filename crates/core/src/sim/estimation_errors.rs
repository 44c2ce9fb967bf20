//! The estimation error against the truth, accumulated per flight mode
//! for the report (the controllers never see it).

use crate::control::Estimate;
use crate::frames::wrap_pi;
use crate::metrics::RmsMax;
use crate::telemetry::Mode;
use serde::Serialize;

/// Sums of squares and worst values of the estimation errors.
#[derive(Debug, Clone, Default)]
pub(super) struct ErrorSums {
    n: u64,
    attitude: ErrorAcc,
    horizontal: ErrorAcc,
    altitude: ErrorAcc,
    velocity: ErrorAcc,
    n_air: u64,
    airspeed: ErrorAcc,
    alpha: ErrorAcc,
}

/// One error's sum of squares and largest magnitude, as it accumulates.
#[derive(Debug, Clone, Copy, Default)]
struct ErrorAcc {
    sum_sq: f64,
    max: f64,
}

impl ErrorAcc {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e.abs());
    }

    /// The statistics over `n` steps (RMS 0 over none).
    fn over(&self, n: u64) -> RmsMax {
        RmsMax {
            rms: if n == 0 {
                0.0
            } else {
                (self.sum_sq / n as f64).sqrt()
            },
            max: self.max,
        }
    }
}

impl ErrorSums {
    pub(super) fn add(&mut self, est: &Estimate, truth: &Estimate) {
        self.n += 1;
        self.attitude.add(est.q.angle_to(&truth.q));
        self.horizontal.add((est.p_ned - truth.p_ned).xy().norm());
        self.altitude.add(est.p_ned.z - truth.p_ned.z);
        self.velocity.add((est.v_ned - truth.v_ned).norm());
        if est.airspeed_valid {
            self.n_air += 1;
            self.airspeed.add(est.airspeed_m_s - truth.airspeed_m_s);
            self.alpha.add(wrap_pi(est.alpha_rad - truth.alpha_rad));
        }
    }

    pub(super) fn finish(&self, mode: Mode) -> EstimationErrors {
        let attitude = self.attitude.over(self.n);
        EstimationErrors {
            mode,
            steps: self.n,
            attitude_deg: RmsMax {
                rms: attitude.rms.to_degrees(),
                max: attitude.max.to_degrees(),
            },
            horizontal_m: self.horizontal.over(self.n),
            altitude_m: self.altitude.over(self.n),
            velocity_m_s: self.velocity.over(self.n),
            airspeed_valid_fraction: self.n_air as f64 / self.n.max(1) as f64,
            airspeed_m_s: (self.n_air > 0).then(|| self.airspeed.over(self.n_air)),
            alpha_deg: (self.n_air > 0).then(|| {
                let a = self.alpha.over(self.n_air);
                RmsMax {
                    rms: a.rms.to_degrees(),
                    max: a.max.to_degrees(),
                }
            }),
        }
    }
}

/// Estimate − truth over one flight mode (control steps with an aligned
/// estimator): attitude as the rotation angle between the two attitudes,
/// position as horizontal distance and altitude, velocity as the norm of
/// the NED difference, airspeed and angle of attack over the steps the
/// pitot was valid.
/// Serialized flat: `attitude_rms_deg`, `attitude_max_deg`, … (see
/// [`EstimationErrors::stats`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EstimationErrors {
    /// The flight mode the errors were taken in.
    pub mode: Mode,
    /// Control steps counted.
    pub steps: u64,
    /// Attitude error (deg).
    pub attitude_deg: RmsMax,
    /// Horizontal position error (m).
    pub horizontal_m: RmsMax,
    /// Altitude error (m).
    pub altitude_m: RmsMax,
    /// Velocity error (m/s).
    pub velocity_m_s: RmsMax,
    /// Share of the steps on a valid pitot reading.
    pub airspeed_valid_fraction: f64,
    /// Over the steps on a valid pitot reading; `None` without any.
    pub airspeed_m_s: Option<RmsMax>,
    /// The controllers' α − the true α (°), over the same steps.
    pub alpha_deg: Option<RmsMax>,
}

impl EstimationErrors {
    /// The always-present statistics with their report keys (RMS, worst),
    /// in report order.
    pub fn stats(&self) -> [(&'static str, &'static str, RmsMax); 4] {
        [
            ("attitude_rms_deg", "attitude_max_deg", self.attitude_deg),
            ("horizontal_rms_m", "horizontal_max_m", self.horizontal_m),
            ("altitude_rms_m", "altitude_max_m", self.altitude_m),
            ("velocity_rms_m_s", "velocity_max_m_s", self.velocity_m_s),
        ]
    }
}

impl Serialize for EstimationErrors {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut s = ser.serialize_struct("EstimationErrors", 15)?;
        s.serialize_field("mode", &self.mode)?;
        s.serialize_field("steps", &self.steps)?;
        for (rms_key, max_key, e) in self.stats() {
            s.serialize_field(rms_key, &e.rms)?;
            s.serialize_field(max_key, &e.max)?;
        }
        s.serialize_field("airspeed_valid_fraction", &self.airspeed_valid_fraction)?;
        s.serialize_field("airspeed_rms_m_s", &self.airspeed_m_s.map(|e| e.rms))?;
        s.serialize_field("airspeed_max_m_s", &self.airspeed_m_s.map(|e| e.max))?;
        s.serialize_field("alpha_rms_deg", &self.alpha_deg.map(|e| e.rms))?;
        s.serialize_field("alpha_max_deg", &self.alpha_deg.map(|e| e.max))?;
        s.end()
    }
}
