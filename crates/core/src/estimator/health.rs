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
            // Past the timeout by more than the tolerance on instants
            // (times are sums of steps).
            if x.t_s - t0 > self.p.gnss_timeout_s + crate::faults::TIME_EPS_S {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::{GnssFix, PitotSample};

    /// Level cruise north at 15 m/s in still air.
    fn cruise() -> Estimate {
        Estimate {
            t_s: 0.0,
            valid: true,
            q: UnitQuaternion::identity(),
            w_body: Vector3::zeros(),
            p_ned: Vector3::new(0.0, 0.0, -60.0),
            v_ned: Vector3::new(15.0, 0.0, 0.0),
            airspeed_m_s: 15.0,
            airspeed_valid: true,
            f_body: Vector3::zeros(),
            gyro_bias_body: Vector3::zeros(),
            accel_bias_ned: Vector3::zeros(),
            gnss_aided: true,
            height_agl_m: None,
        }
    }

    fn fix(t_s: f64) -> GnssFix {
        GnssFix {
            t_s,
            t_meas_s: t_s,
            p_ned: Vector3::new(15.0 * t_s, 0.0, -60.0),
            v_ned: Vector3::new(15.0, 0.0, 0.0),
            eph_m: 1.0,
            epv_m: 1.0,
        }
    }

    /// Flies `steps` periods of 20 ms; `pitot(k)` the Δp of step k,
    /// `gnss(k)` whether a fix comes. The detections with their times.
    fn fly(
        steps: u32,
        pitot: impl Fn(u32) -> f64,
        gnss: impl Fn(u32) -> bool,
    ) -> Vec<(f64, Detection)> {
        let mut h = Health::new(&FailsafeParams::default(), &[20.0, 0.0, 40.0]);
        let est = cruise();
        let mut out = Vec::new();
        for k in 0..steps {
            let t_s = k as f64 * 0.02;
            let mut r = Readings {
                pitot: Some(PitotSample {
                    t_s,
                    dp_pa: pitot(k),
                }),
                gnss: gnss(k).then(|| fix(t_s)),
                ..Default::default()
            };
            let x = HealthInput {
                t_s,
                ts: 0.02,
                est: &est,
                wing_borne: true,
                rho: 1.225,
                wind_ned: None,
            };
            out.extend(h.check(&x, &mut r).into_iter().map(|d| (t_s, d)));
        }
        out
    }

    /// ½ ρ v² at 15 m/s with a little noise that never repeats.
    fn live(k: u32) -> f64 {
        137.8 + 0.3 * ((k as f64) * 0.7).sin()
    }

    #[test]
    fn fixes_at_5_hz_and_a_live_pitot_are_healthy() {
        assert!(fly(1000, live, |k| k % 10 == 0).is_empty());
    }

    #[test]
    fn missing_fixes_are_gnss_lost_after_the_timeout_and_the_next_fix_ends_it() {
        // Fixes until 2 s, none to 5 s.
        let d = fly(400, live, |k| k % 10 == 0 && !(100..250).contains(&k));
        assert_eq!(d.len(), 2, "{d:?}");
        let (t, lost) = d[0];
        assert_eq!(
            (lost.detected, lost.failsafe),
            (Detected::GnssLost, Failsafe::DeadReckon)
        );
        // The last fix at 1.8 s, the timeout 1 s: the first step past 2.8 s.
        assert!((t - 2.82).abs() < 1e-9, "{t}");
        let (t, back) = d[1];
        assert!(back.cleared && (t - 5.0).abs() < 1e-9, "{t}");
    }

    #[test]
    fn a_frozen_pitot_is_blocked_after_half_a_second() {
        let d = fly(
            300,
            |k| if k < 100 { live(k) } else { live(100) },
            |k| k % 10 == 0,
        );
        assert_eq!(d.len(), 1, "{d:?}");
        let (t, det) = d[0];
        assert_eq!(det.detected, Detected::PitotBlocked);
        assert!((t - 2.5).abs() < 0.03, "{t}");
    }

    #[test]
    fn a_pitot_off_the_ground_speed_less_the_wind_is_blocked() {
        // Reads 8 m/s (39 Pa, live) in a 15 m/s cruise in still air from
        // 10 s: 7 m/s off, integrated for 2 s.
        let d = fly(
            800,
            |k| if k < 500 { live(k) } else { live(k) - 98.6 },
            |k| k % 10 == 0,
        );
        assert_eq!(d.len(), 1, "{d:?}");
        let (t, det) = d[0];
        assert_eq!(det.failsafe, Failsafe::SyntheticAirspeed);
        assert!((t - 12.0).abs() < 0.05, "{t}");
    }
}
