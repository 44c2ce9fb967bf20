//! Sensor health (issue 21): checks of each aiding sensor against the
//! others and the inertial propagation, run on the period's readings
//! before the estimator fuses them, so that a failed sensor can be kept
//! out of the estimate. Thresholds in `autopilot::failsafe::FailsafeParams`.
//!
//! - **GNSS lost**: no fix for `gnss_timeout_s` (after the first).
//! - **Pitot blocked**: in wing-borne flight, the reading frozen
//!   (bit-identical Δp for `pitot_frozen_s`: a live sensor's noise never
//!   repeats), or its airspeed off the ground velocity less the wind
//!   estimate by more than `pitot_innovation_m_s`, integrated over
//!   `pitot_innovation_s`. The wind is an argument: the monitor's own
//!   estimate (ground velocity − pitot airspeed along the nose, low-passed
//!   while the pitot is trusted) unless the estimator gives one.
//! - **Magnetic disturbance**: the heading of the measured field, through
//!   a reference attitude propagated on the bias-corrected gyros and only
//!   slowly pulled to the estimator's (`mag_reference_tau_s`), off by more
//!   than `mag_innovation_deg` for `mag_persist_s`; the samples are then
//!   dropped until the innovation is back under half the gate for 2 s.
//! - **Baro step**: baro − GNSS altitude, fast (2 s) against slow
//!   (`wind_tau_s`) low-pass, beyond `baro_step_m` for `baro_persist_s`;
//!   reported only (the altitude loop flies the step): the GNSS altitude's
//!   own slow error reaches ~5 m in long sensor flights, too close to a
//!   real step to correct the baro on it.

use super::Estimate;
use crate::autopilot::failsafe::FailsafeParams;
use crate::detection::{Detected, Detection, Failsafe};
use crate::frames::wrap_pi;
use crate::sensors::Readings;
use nalgebra::{UnitQuaternion, Vector3};

/// Time the magnetic innovation must stay under half its gate to clear (s).
const MAG_CLEAR_S: f64 = 2.0;
/// Time constant of the fast baro − GNSS low-pass (s).
const BARO_FAST_TAU_S: f64 = 2.0;

/// The sensor checks' state.
#[derive(Debug, Clone)]
pub struct Health {
    p: FailsafeParams,
    field_h: f64,
    last_fix_s: Option<f64>,
    /// GNSS lost since (s).
    pub gnss_lost_since: Option<f64>,
    last_dp: Option<f64>,
    frozen_s: f64,
    innov_s: f64,
    /// The pitot is blocked: fly on the synthetic airspeed.
    pub pitot_blocked: bool,
    /// The monitor's wind estimate (m/s, NED), from the pitot while trusted.
    pub wind_ned: Option<Vector3<f64>>,
    q_ref: Option<UnitQuaternion<f64>>,
    mag_s: f64,
    mag_ok_s: f64,
    /// The magnetometer is ignored.
    pub mag_disturbed: bool,
    gnss_alt_m: Option<f64>,
    baro_last_s: Option<f64>,
    baro_fast: Option<f64>,
    baro_slow: Option<f64>,
    baro_s: f64,
    /// The baro step measured (m), once detected.
    pub baro_offset_m: Option<f64>,
}

/// What the checks need beside the readings.
#[derive(Debug, Clone, Copy)]
pub struct HealthInput<'a> {
    /// The control instant (s) and the period (s).
    pub t_s: f64,
    /// The control period (s).
    pub ts: f64,
    /// The estimate of the previous step.
    pub est: &'a Estimate,
    /// Wing-borne flight, where the pitot is read.
    pub wing_borne: bool,
    /// Air density the pitot is read at (kg/m³).
    pub rho: f64,
    /// A wind estimate from elsewhere (the estimator's), if any; else the
    /// monitor's own.
    pub wind_ned: Option<Vector3<f64>>,
}

impl Health {
    /// Checks with `p`; `field_ned_ut` is the reference Earth field.
    pub fn new(p: &FailsafeParams, field_ned_ut: &[f64; 3]) -> Self {
        Self {
            p: p.clone(),
            field_h: field_ned_ut[1].atan2(field_ned_ut[0]),
            last_fix_s: None,
            gnss_lost_since: None,
            last_dp: None,
            frozen_s: 0.0,
            innov_s: 0.0,
            pitot_blocked: false,
            wind_ned: None,
            q_ref: None,
            mag_s: 0.0,
            mag_ok_s: 0.0,
            mag_disturbed: false,
            gnss_alt_m: None,
            baro_last_s: None,
            baro_fast: None,
            baro_slow: None,
            baro_s: 0.0,
            baro_offset_m: None,
        }
    }

    /// The wind the failsafes use: given, else the monitor's own.
    pub fn wind(&self, given: Option<Vector3<f64>>) -> Vector3<f64> {
        given.or(self.wind_ned).unwrap_or_else(Vector3::zeros)
    }

    /// Checks the period's readings `r` (dropping or correcting a failed
    /// sensor's samples) and returns what changed.
    pub fn check(&mut self, x: &HealthInput, r: &mut Readings) -> Vec<Detection> {
        let mut out = Vec::new();
        self.gnss(x, r, &mut out);
        if x.est.valid {
            self.pitot(x, r, &mut out);
            self.mag(x, r, &mut out);
        }
        self.baro(x, r, &mut out);
        out
    }

    fn gnss(&mut self, x: &HealthInput, r: &Readings, out: &mut Vec<Detection>) {
        if let Some(g) = &r.gnss {
            self.last_fix_s = Some(g.t_s);
            if self.gnss_lost_since.take().is_some() {
                out.push(Detection {
                    cleared: true,
                    ..Detection::new(Detected::GnssLost, Failsafe::Resume)
                });
            }
        } else if let (Some(t0), None) = (self.last_fix_s, self.gnss_lost_since) {
            if x.t_s - t0 > self.p.gnss_timeout_s {
                self.gnss_lost_since = Some(x.t_s);
                let fs = if x.wing_borne {
                    Failsafe::DeadReckon
                } else {
                    Failsafe::HoldOnBaro
                };
                out.push(Detection {
                    value: Some(x.t_s - t0),
                    ..Detection::new(Detected::GnssLost, fs)
                });
            }
        }
    }

    fn pitot(&mut self, x: &HealthInput, r: &Readings, out: &mut Vec<Detection>) {
        let Some(p) = &r.pitot else { return };
        let frozen = self.last_dp == Some(p.dp_pa);
        self.last_dp = Some(p.dp_pa);
        if self.pitot_blocked || !x.wing_borne {
            self.frozen_s = 0.0;
            self.innov_s = 0.0;
            return;
        }
        let v_air = p.airspeed_m_s(x.rho);
        let nose = x.est.q * Vector3::x();
        let v_ned = x.est.v_ned;
        let wind = x.wind_ned.or(self.wind_ned);
        // Without GNSS the ground velocity is the dead reckoning's, which
        // rests on the pitot itself: only the frozen check is meaningful.
        let innovation = wind
            .filter(|_| self.gnss_lost_since.is_none())
            .map(|w| v_air - (v_ned - w).norm());
        self.frozen_s = if frozen { self.frozen_s + x.ts } else { 0.0 };
        self.innov_s = match innovation {
            Some(i) if i.abs() > self.p.pitot_innovation_m_s => self.innov_s + x.ts,
            _ => (self.innov_s - x.ts).max(0.0),
        };
        let is_frozen = self.frozen_s >= self.p.pitot_frozen_s - 1e-9;
        if is_frozen || self.innov_s >= self.p.pitot_innovation_s - 1e-9 {
            self.pitot_blocked = true;
            out.push(Detection {
                value: innovation,
                ..Detection::new(Detected::PitotBlocked, Failsafe::SyntheticAirspeed)
            });
            return;
        }
        // Trusted: the wind is what the ground velocity has beyond the
        // airspeed along the nose (the flow angles are small wing-borne).
        if x.est.airspeed_valid {
            let w = v_ned - nose * v_air;
            let k = (x.ts / self.p.wind_tau_s).min(1.0);
            let e = self.wind_ned.get_or_insert(w);
            *e += (w - *e) * k;
        }
    }

    fn mag(&mut self, x: &HealthInput, r: &mut Readings, out: &mut Vec<Detection>) {
        let q_est = x.est.q;
        let q = self.q_ref.get_or_insert(q_est);
        *q *= UnitQuaternion::from_scaled_axis(x.est.w_body * x.ts);
        let k = (x.ts / self.p.mag_reference_tau_s).min(1.0);
        *q = q.nlerp(&q_est, k);
        let q = *q;
        let Some(m) = &r.mag else { return };
        let f = q * m.field_body_ut;
        if f.xy().norm() < 1e-6 {
            return;
        }
        let innov = wrap_pi(f.y.atan2(f.x) - self.field_h).to_degrees();
        let gate = self.p.mag_innovation_deg;
        if self.mag_disturbed {
            self.mag_ok_s = if innov.abs() < 0.5 * gate {
                self.mag_ok_s + x.ts
            } else {
                0.0
            };
            if self.mag_ok_s >= MAG_CLEAR_S {
                self.mag_disturbed = false;
                self.mag_s = 0.0;
                out.push(Detection {
                    value: Some(innov),
                    cleared: true,
                    ..Detection::new(Detected::MagDisturbance, Failsafe::Resume)
                });
            } else {
                r.mag = None;
            }
            return;
        }
        self.mag_s = if innov.abs() > gate {
            self.mag_s + x.ts
        } else {
            0.0
        };
        if self.mag_s >= self.p.mag_persist_s - 1e-9 {
            self.mag_disturbed = true;
            self.mag_ok_s = 0.0;
            r.mag = None;
            out.push(Detection {
                value: Some(innov),
                ..Detection::new(Detected::MagDisturbance, Failsafe::MagIgnored)
            });
        }
    }

    fn baro(&mut self, x: &HealthInput, r: &Readings, out: &mut Vec<Detection>) {
        if self.baro_offset_m.is_some() {
            return;
        }
        if let Some(g) = &r.gnss {
            self.gnss_alt_m = Some(-g.p_ned.z);
        }
        if self.gnss_lost_since.is_some() {
            return;
        }
        let (Some(b), Some(g)) = (&r.baro, self.gnss_alt_m) else {
            return;
        };
        // The baro comes slower than the control steps: filter over the
        // time since its last sample.
        let dt = self.baro_last_s.map_or(x.ts, |t0| (b.t_s - t0).max(0.0));
        self.baro_last_s = Some(b.t_s);
        let d = b.altitude_m - g;
        let fast = self.baro_fast.get_or_insert(d);
        *fast += (d - *fast) * (dt / BARO_FAST_TAU_S).min(1.0);
        let slow = self.baro_slow.get_or_insert(d);
        let step = *fast - *slow;
        if step.abs() <= self.p.baro_step_m {
            *slow += (d - *slow) * (dt / self.p.wind_tau_s).min(1.0);
        }
        self.baro_s = if step.abs() > self.p.baro_step_m {
            self.baro_s + dt
        } else {
            0.0
        };
        if self.baro_s >= self.p.baro_persist_s - 1e-9 {
            // The step as the fast filter now has it (it settles within
            // ~3 τ of the step; the persistence keeps most of it).
            let off = d - *slow;
            self.baro_offset_m = Some(off);
            out.push(Detection {
                value: Some(off),
                ..Detection::new(Detected::BaroStep, Failsafe::FlyOn)
            });
        }
    }
}
