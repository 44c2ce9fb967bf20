//! Sensor health (issue 21): checks of each aiding sensor against the
//! others and the inertial propagation, run on the period's readings
//! before the estimator fuses them, so that a failed sensor can be kept
//! out of the estimate. Thresholds in `autopilot::failsafe::FailsafeParams`.
//!
//! - **GNSS lost**: no fix for `gnss_timeout_s` (after the first).
//! - **Pitot blocked**: in wing-borne flight, the reading frozen
//!   (bit-identical Δp for `pitot_frozen_s`: a live sensor's noise never
//!   repeats), or its airspeed off the ground velocity less the wind
//!   estimate by more than the gate, integrated over `pitot_innovation_s`.
//!   The gate is `pitot_innovation_m_s`, or `pitot_innovation_sigmas` ×
//!   the innovation's RMS while trusted when that is more: in turbulence
//!   the innovation is the gust along the path (the wind estimate is a
//!   20 s mean), σ 2–3 m/s in moderate turbulence, and a fixed 5 m/s gate
//!   declared a live pitot blocked in most moderate flights. The wind is
//!   an argument: the monitor's own estimate (ground velocity − pitot
//!   airspeed along the nose, low-passed while the pitot is trusted)
//!   unless the estimator gives one.
//! - **Magnetic disturbance**: the measured field against the expected
//!   one through a gyro-propagated reference attitude, as a whole vector
//!   (angle beyond `mag_innovation_deg`, or the norm 20 % off) for
//!   `mag_persist_s`; the samples are then dropped until the angle is back
//!   under half the gate for 2 s (`estimator::sensor_checks`).
//! - **Baro step**: a jump between two samples the estimated vertical
//!   speed cannot explain, beyond `baro_jump_m`: its size is taken off the
//!   later samples (`rebias`, `estimator::sensor_checks`). Slower offsets:
//!   baro − GNSS altitude, fast (2 s) against slow (`wind_tau_s`)
//!   low-pass, beyond `baro_step_m` for `baro_persist_s`, reported only:
//!   the GNSS altitude's own slow error reaches ~5 m in long sensor
//!   flights, too close to such an offset to correct the baro on it.

use super::sensor_checks::{BaroJump, MagReference, MAG_NORM_TOLERANCE, MAG_RATE_RAD_S};
use super::Estimate;
use crate::autopilot::failsafe::FailsafeParams;
use crate::detection::{Detected, Detection, Failsafe};
use crate::sensors::Readings;
use nalgebra::Vector3;

/// Time the magnetic innovation must stay under half its gate to clear (s).
const MAG_CLEAR_S: f64 = 2.0;
/// Time constant of the fast baro − GNSS low-pass (s).
const BARO_FAST_TAU_S: f64 = 2.0;

/// The sensor checks' state.
#[derive(Debug, Clone)]
pub struct Health {
    p: FailsafeParams,
    last_fix_s: Option<f64>,
    /// GNSS lost since (s).
    pub gnss_lost_since: Option<f64>,
    last_dp: Option<f64>,
    frozen_s: f64,
    innov_s: f64,
    /// Mean square of the pitot innovation while trusted ((m/s)²).
    innov_ms: Option<f64>,
    /// Wing-borne time the monitor's wind estimate has averaged (s).
    wind_age_s: f64,
    /// The pitot is blocked: fly on the synthetic airspeed.
    pub pitot_blocked: bool,
    /// The monitor's wind estimate (m/s, NED), from the pitot while trusted.
    pub wind_ned: Option<Vector3<f64>>,
    mag_ref: MagReference,
    mag_s: f64,
    mag_ok_s: f64,
    /// The magnetometer is ignored.
    pub mag_disturbed: bool,
    gnss_alt_m: Option<f64>,
    baro_last_s: Option<f64>,
    baro_fast: Option<f64>,
    baro_slow: Option<f64>,
    baro_s: f64,
    /// The baro offset against GNSS measured (m), once detected.
    pub baro_offset_m: Option<f64>,
    /// The baro's jump check and the offset it takes off.
    pub baro_jump: BaroJump,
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
            last_fix_s: None,
            gnss_lost_since: None,
            last_dp: None,
            frozen_s: 0.0,
            innov_s: 0.0,
            innov_ms: None,
            wind_age_s: 0.0,
            pitot_blocked: false,
            wind_ned: None,
            mag_ref: MagReference::new(field_ned_ut),
            mag_s: 0.0,
            mag_ok_s: 0.0,
            mag_disturbed: false,
            gnss_alt_m: None,
            baro_last_s: None,
            baro_fast: None,
            baro_slow: None,
            baro_s: 0.0,
            baro_offset_m: None,
            baro_jump: BaroJump::default(),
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
        if x.est.valid {
            self.baro_jump(x, r, &mut out);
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
        // Without GNSS the ground velocity is the dead reckoning's, which
        // rests on the pitot itself: only the frozen check is meaningful.
        let raw = x
            .wind_ned
            .or(self.wind_ned)
            .filter(|_| self.gnss_lost_since.is_none())
            .map(|w| v_air - (v_ned - w).norm());
        // Tested on the monitor's own wind only once it has averaged
        // `wind_tau_s` of flight: started on one sample it is that
        // instant's gust (two false alarms just after moderate-turbulence
        // transitions). The turbulence is measured from the start.
        let aged = x.wind_ned.is_some() || self.wind_age_s >= self.p.wind_tau_s - 1e-9;
        let innovation = raw.filter(|_| aged);
        self.frozen_s = if frozen { self.frozen_s + x.ts } else { 0.0 };
        let gate = self.pitot_gate();
        self.innov_s = match innovation {
            Some(i) if i.abs() > gate => self.innov_s + x.ts,
            _ => (self.innov_s - x.ts).max(0.0),
        };
        // The turbulence the innovation has while the pitot agrees (under
        // the gate: a failing pitot does not widen its own gate).
        if let Some(i) = raw.filter(|i| i.abs() <= gate) {
            let k = (x.ts / self.p.wind_tau_s).min(1.0);
            let ms = self.innov_ms.get_or_insert(i * i);
            *ms += (i * i - *ms) * k;
        }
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
            self.wind_age_s += x.ts;
        }
    }

    /// The pitot innovation's gate (m/s): the fixed one, or the
    /// turbulence's multiple when that is wider.
    fn pitot_gate(&self) -> f64 {
        let rms = self.innov_ms.map_or(0.0, f64::sqrt);
        self.p
            .pitot_innovation_m_s
            .max(self.p.pitot_innovation_sigmas * rms)
    }

    fn mag(&mut self, x: &HealthInput, r: &mut Readings, out: &mut Vec<Detection>) {
        self.mag_ref.propagate(
            &x.est.q,
            self.p.mag_reference_tau_s,
            self.mag_disturbed,
            &r.imu,
            &x.est.gyro_bias_body,
            &x.est.w_body,
            x.ts,
        );
        let Some(i) = r.mag.as_ref().and_then(|m| self.mag_ref.innovation(m)) else {
            return;
        };
        let gate = self.p.mag_innovation_deg;
        if self.mag_disturbed {
            self.mag_ok_s = if i.angle_deg < 0.5 * gate && i.norm_error.abs() < MAG_NORM_TOLERANCE {
                self.mag_ok_s + x.ts
            } else {
                0.0
            };
            if self.mag_ok_s >= MAG_CLEAR_S {
                self.mag_disturbed = false;
                self.mag_s = 0.0;
                out.push(Detection {
                    value: Some(i.heading_deg),
                    cleared: true,
                    ..Detection::new(Detected::MagDisturbance, Failsafe::Resume)
                });
            } else {
                r.mag = None;
            }
            return;
        }
        // Turning fast the sample's instant and the period's end differ by
        // degrees: the persistence holds.
        if self.mag_ref.rate_rad_s > MAG_RATE_RAD_S {
            return;
        }
        let off = i.angle_deg > gate || i.norm_error.abs() > MAG_NORM_TOLERANCE;
        self.mag_s = if off { self.mag_s + x.ts } else { 0.0 };
        if self.mag_s >= self.p.mag_persist_s - 1e-9 {
            self.mag_disturbed = true;
            self.mag_ok_s = 0.0;
            r.mag = None;
            out.push(Detection {
                value: Some(i.heading_deg),
                ..Detection::new(Detected::MagDisturbance, Failsafe::MagIgnored)
            });
        }
    }

    /// A baro jump the vertical speed cannot explain is taken off this and
    /// every later sample.
    fn baro_jump(&mut self, x: &HealthInput, r: &mut Readings, out: &mut Vec<Detection>) {
        let Some(b) = r.baro.as_mut() else { return };
        let Some(d) = self.baro_jump.check(b, -x.est.v_ned.z, self.p.baro_jump_m) else {
            return;
        };
        let cleared = self.baro_jump.offset_m.abs() < self.p.baro_jump_m;
        out.push(Detection {
            value: Some(d),
            cleared,
            ..Detection::new(
                Detected::BaroStep,
                if cleared {
                    Failsafe::Resume
                } else {
                    Failsafe::Rebias
                },
            )
        });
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
    use nalgebra::UnitQuaternion;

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
        // 25 s, once the monitor's wind has averaged its 20 s: 7 m/s off,
        // integrated for 2 s.
        let d = fly(
            1600,
            |k| if k < 1250 { live(k) } else { live(k) - 98.6 },
            |k| k % 10 == 0,
        );
        assert_eq!(d.len(), 1, "{d:?}");
        let (t, det) = d[0];
        assert_eq!(det.failsafe, Failsafe::SyntheticAirspeed);
        assert!((t - 27.0).abs() < 0.05, "{t}");
    }
}
