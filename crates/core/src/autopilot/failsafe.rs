//! Fault detection and failsafes (issue 21, second layer): what the
//! autopilot notices from what it measures — never from the mission's
//! `[[faults]]` — and what it does about it.
//!
//! The sensor checks (GNSS fixes, pitot, magnetometer, barometer) live in
//! `estimator::health`, beside the estimator whose inputs they gate; this
//! module holds the parameters (`[controller.failsafe]`), the names of what
//! is detected and of the failsafes, and the actuator checks, which read
//! only the controller's own command and the measured body rates:
//!
//! - **Weak motor**: in steady flight the loops' integrators settle where
//!   the two rotors give equal thrust, so the low-passed ratio of the two
//!   throttle commands is the weak rotor's thrust fraction (healthy
//!   flights stay within 0.94–1.06 outside the lift-off). Below
//!   `weak_motor_ratio` for `weak_motor_persist_s`: detected.
//! - **Motor out**: the yaw-moment residual against the design airframe's
//!   rotor model says a rotor gives less than `1 − motor_out_missing` of
//!   its thrust, for `motor_out_persist_s`, in steady flight
//!   (`autopilot::actuator_health`).
//! - **Servo stuck**: a servo's reported position has not moved while its
//!   command ranged over `servo_stuck_range_deg` (the servos report their
//!   position: `autopilot::actuator_health`); flown on the other servo.
//! - **Servo offset**: a servo's reported position, low-passed over 1 s,
//!   off the tilt it was sent by more than `servo_offset_deg` for
//!   `servo_persist_s` in steady flight: its command is shifted by the
//!   offset from then on. (A build's zero error, a horn off its spline, is
//!   after the feedback: the servo cannot see it, the loops' integrators
//!   make up for it.)

pub use crate::detection::{Detected, Detection, Failsafe};

use super::actuator_health::{one_servo, three_moments, MotorResidual, ServoWatch};
use crate::faults::Side;
use crate::params::Airframe;
use crate::problem::{Problems, Validate};
use crate::rotors::Actuators;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Steady flight this long before the throttle ratio is read (s): the
/// loops settle after a mode change.
const STEADY_SETTLE_S: f64 = 5.0;
/// Time constant of the servos' reported − sent tilt (s): their lag
/// (10–50 ms) averages out over it.
const SERVO_OFFSET_TAU_S: f64 = 1.0;
/// Body rates above this (rad/s): manoeuvring, the ratio is not read.
const STEADY_RATE_RAD_S: f64 = 0.5;

/// `[controller.failsafe]`: the detection thresholds and the failsafe
/// limits. Times in seconds, angles in degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FailsafeParams {
    /// Detection and failsafes run (off: faults are flown as the loops
    /// manage, as before detection existed).
    pub enabled: bool,
    /// No GNSS fix for this long: GNSS lost (s; fixes come at 5–10 Hz).
    pub gnss_timeout_s: f64,
    /// GNSS lost this long in rotor-borne flight: land where it is (s).
    pub gnss_land_after_s: f64,
    /// GNSS lost this long in wing-borne flight: head home on the dead
    /// reckoning (s).
    pub gnss_return_after_s: f64,
    /// Identical pitot readings for this long in wing-borne flight: the
    /// reading is frozen (s; a live sensor's noise never repeats).
    pub pitot_frozen_s: f64,
    /// |pitot airspeed − (ground velocity − wind estimate)| beyond this
    /// (m/s) ...
    pub pitot_innovation_m_s: f64,
    /// ... integrated for this long (s): the pitot disagrees.
    pub pitot_innovation_s: f64,
    /// The pitot gate widens to this many RMS of the innovation seen while
    /// the pitot agreed, when that is more (turbulence: the innovation is
    /// the gust along the path).
    pub pitot_innovation_sigmas: f64,
    /// Time constant of the autopilot's own wind estimate from the pitot
    /// and the ground velocity, while both are trusted (s).
    pub wind_tau_s: f64,
    /// Angle between the measured field and the one expected through the
    /// gyro-propagated attitude beyond this (°; a 30° heading disturbance
    /// at 55° inclination is 17°) ...
    pub mag_innovation_deg: f64,
    /// ... for this long (s): magnetic disturbance.
    pub mag_persist_s: f64,
    /// How fast the gyro-propagated reference follows the estimator (s).
    pub mag_reference_tau_s: f64,
    /// A jump between two baro samples the estimated vertical speed does
    /// not explain beyond this (m): a step, taken off the later samples.
    pub baro_jump_m: f64,
    /// |baro offset against the GNSS altitude| beyond this (m) ...
    pub baro_step_m: f64,
    /// ... for this long (s): baro step.
    pub baro_persist_s: f64,
    /// Time constant of the throttle ratio (s).
    pub motor_ratio_tau_s: f64,
    /// Throttle ratio below this (weak/strong): weak motor.
    pub weak_motor_ratio: f64,
    /// ... for this long (s).
    pub weak_motor_persist_s: f64,
    /// A weak motor giving at least this fraction: the mission continues;
    /// below it, rotor-borne flight lands at once (the transition needs
    /// full thrust on both rotors).
    pub weak_motor_continue: f64,
    /// Motor out: a rotor missing more than this fraction of its thrust
    /// by the yaw-moment residual (a motor at 70 % misses 0.3) ...
    pub motor_out_missing: f64,
    /// ... for this long (s).
    pub motor_out_persist_s: f64,
    /// Servo offset: the reported position off the tilt sent, low-passed,
    /// by more than this (°) ...
    pub servo_offset_deg: f64,
    /// ... for this long (s), low-passed with this time constant (s).
    pub servo_persist_s: f64,
    /// Servo stuck: its reported position still while its command ranged
    /// over more than this (°).
    pub servo_stuck_range_deg: f64,
}

impl Default for FailsafeParams {
    fn default() -> Self {
        Self {
            enabled: true,
            gnss_timeout_s: 1.0,
            gnss_land_after_s: 45.0,
            gnss_return_after_s: 90.0,
            pitot_frozen_s: 0.5,
            pitot_innovation_m_s: 5.0,
            pitot_innovation_s: 2.0,
            pitot_innovation_sigmas: 3.5,
            wind_tau_s: 20.0,
            mag_innovation_deg: 10.0,
            mag_persist_s: 0.5,
            mag_reference_tau_s: 5.0,
            baro_jump_m: 2.0,
            baro_step_m: 5.0,
            baro_persist_s: 1.0,
            motor_ratio_tau_s: 1.0,
            weak_motor_ratio: 0.85,
            weak_motor_persist_s: 1.5,
            weak_motor_continue: 0.6,
            motor_out_missing: 0.5,
            motor_out_persist_s: 0.1,
            servo_offset_deg: 2.0,
            servo_persist_s: 3.0,
            servo_stuck_range_deg: 3.0,
        }
    }
}

impl Validate for FailsafeParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[gnss_timeout_s, gnss_land_after_s, gnss_return_after_s, pitot_frozen_s,
                pitot_innovation_m_s, pitot_innovation_s, wind_tau_s, mag_innovation_deg,
                mag_persist_s, mag_reference_tau_s, baro_step_m, baro_persist_s,
                motor_ratio_tau_s, weak_motor_persist_s, motor_out_persist_s,
                servo_offset_deg, servo_persist_s, servo_stuck_range_deg],
        );
        crate::check_fields!(out, path, self;
            positive[pitot_innovation_sigmas, baro_jump_m],
        );
        for (name, v) in [
            ("weak_motor_ratio", self.weak_motor_ratio),
            ("weak_motor_continue", self.weak_motor_continue),
            ("motor_out_missing", self.motor_out_missing),
        ] {
            if !(v > 0.0 && v < 1.0) {
                out.push(
                    crate::problem::join(path, name),
                    format!("must be in (0, 1), got {v}"),
                );
            }
        }
    }
}

/// What the actuator checks see at one control step.
#[derive(Debug, Clone, Copy)]
pub struct ActuatorInput {
    /// The controller's command (before any compensation).
    pub cmd: Actuators,
    /// Measured (estimated) body rates (rad/s).
    pub w_body: Vector3<f64>,
    /// Measured specific force (m/s², body), on sensors: the motor check's
    /// confirmation (none on the true state).
    pub f_body: Option<Vector3<f64>>,
    /// Rotors spinning in flight (not on the ground, not idle).
    pub flying: bool,
    /// Steady flight (hover or cruise, not a manoeuvre), where the loops
    /// settle and the throttle ratio means the thrust ratio.
    pub steady: bool,
    /// The tilts the servos report (rad): right, left.
    pub reported: [f64; 2],
    /// Hover, cruise or the landing's descent: flight the motor check's
    /// rotor model holds in (not the transitions, with their thrust
    /// reversals and large flow angles).
    pub rotor_model_holds: bool,
}

/// The actuator checks' state: low-passed commands and persistence timers.
#[derive(Debug, Clone)]
pub struct ActuatorMonitor {
    p: FailsafeParams,
    /// Low-passed throttle commands: right, left.
    lp_delta: Option<[f64; 2]>,
    residual: MotorResidual,
    servos: ServoWatch,
    /// A servo found stuck, and where (rad).
    pub stuck: Option<(Side, f64)>,
    /// Rotor-borne at the last step: one servo keeps the collective tilt.
    rotor_borne: bool,
    tilt_limit_rad: f64,
    /// Low-passed tilt-command difference right − left (rad).
    /// Low-passed reported − sent tilt per servo (rad), and the tilts sent
    /// at the last step.
    lp_offset: [f64; 2],
    last_sent_tilt: Option<[f64; 2]>,
    /// The servo offsets compensated (rad): right, left.
    pub offset: [f64; 2],
    weak_s: f64,
    servo_s: f64,
    steady_s: f64,
    /// The compensation applied: the thrust fraction believed per side.
    pub fraction: [f64; 2],
    /// Motors cut after a motor out.
    pub cut: bool,
    servo_seen: bool,
}

impl ActuatorMonitor {
    /// Checks with `p` against the `design` airframe (the autopilot's),
    /// nothing seen yet.
    pub fn new(p: &FailsafeParams, design: &Airframe) -> Self {
        Self {
            p: p.clone(),
            lp_delta: None,
            residual: MotorResidual::new(design),
            servos: ServoWatch::default(),
            stuck: None,
            rotor_borne: true,
            tilt_limit_rad: design.tilt_limit_rad,
            lp_offset: [0.0; 2],
            last_sent_tilt: None,
            offset: [0.0; 2],
            weak_s: 0.0,
            servo_s: 0.0,
            steady_s: 0.0,
            fraction: [1.0; 2],
            cut: false,
            servo_seen: false,
        }
    }

    /// One control step of `ts` seconds; a new detection, if any.
    /// `rotor_borne`: hover-type flight, where a weak motor below
    /// `weak_motor_continue` means landing.
    pub fn update(&mut self, ts: f64, x: &ActuatorInput, rotor_borne: bool) -> Option<Detection> {
        self.rotor_borne = rotor_borne;
        if self.cut || !x.flying {
            self.lp_delta = None;
            self.weak_s = 0.0;
            self.residual.reset();
            return None;
        }
        let d = [x.cmd.delta_r, x.cmd.delta_l];
        let k = (ts / self.p.motor_ratio_tau_s).min(1.0);
        let lp = self.lp_delta.get_or_insert(d);
        for i in 0..2 {
            lp[i] += k * (d[i] - lp[i]);
        }
        let lp = *lp;
        if let Some(det) = self.motor_out(ts, x) {
            return Some(det);
        }
        if let Some(det) = self.servo_stuck(x) {
            return Some(det);
        }
        self.servo_offsets(ts, x);
        // The ratio means the thrust ratio only once the loops have settled
        // in steady flight and while nothing turns (a heading change in
        // hover is flown on the differential).
        self.steady_s = if x.steady { self.steady_s + ts } else { 0.0 };
        if self.steady_s < STEADY_SETTLE_S {
            self.weak_s = 0.0;
            self.servo_s = 0.0;
            return None;
        }
        // Turning: the persistences pause.
        if x.w_body.norm() > STEADY_RATE_RAD_S {
            return None;
        }
        if let Some(det) = self.weak(ts, lp, rotor_borne) {
            return Some(det);
        }
        self.servo(ts)
    }

    /// Motor out from the yaw-moment residual of the command as sent (the
    /// believed fractions and a stuck servo included).
    fn motor_out(&mut self, ts: f64, x: &ActuatorInput) -> Option<Detection> {
        let mut sent = self.allocate(&x.cmd);
        sent.delta_r *= self.fraction[0];
        sent.delta_l *= self.fraction[1];
        let seen = self.residual.update(
            ts,
            &sent,
            x.w_body,
            x.f_body,
            x.rotor_model_holds,
            self.p.motor_out_missing,
            self.p.motor_out_persist_s,
        )?;
        self.cut = true;
        Some(Detection {
            side: Some(seen.side),
            value: Some(seen.missing),
            ..Detection::new(Detected::MotorOut, Failsafe::CutMotors)
        })
    }

    /// A servo stuck: flown on the other one from now on; rotor-borne it
    /// lands.
    fn servo_stuck(&mut self, x: &ActuatorInput) -> Option<Detection> {
        if self.stuck.is_some() {
            return None;
        }
        // The tilts the servos are sent: within their range.
        let l = self.tilt_limit_rad;
        let cmd = [x.cmd.lambda_r.clamp(-l, l), x.cmd.lambda_l.clamp(-l, l)];
        let (side, at) = self
            .servos
            .update(cmd, x.reported, self.p.servo_stuck_range_deg)?;
        self.stuck = Some((side, at));
        // The tilt-difference check would only find it again.
        self.servo_seen = true;
        let failsafe = if self.rotor_borne {
            Failsafe::OneServoLand
        } else {
            Failsafe::OneServo
        };
        Some(Detection {
            side: Some(side),
            value: Some(at.to_degrees()),
            ..Detection::new(Detected::ServoStuck, failsafe)
        })
    }

    fn weak(&mut self, ts: f64, lp: [f64; 2], rotor_borne: bool) -> Option<Detection> {
        let (big, small) = if lp[0].abs() >= lp[1].abs() {
            (0, 1)
        } else {
            (1, 0)
        };
        // Too little throttle for the ratio to mean anything.
        if lp[big].abs() < 0.1 || lp[0] * lp[1] <= 0.0 {
            self.weak_s = 0.0;
            return None;
        }
        let ratio = lp[small] / lp[big];
        self.weak_s = if ratio < self.p.weak_motor_ratio {
            self.weak_s + ts
        } else {
            0.0
        };
        if self.weak_s < self.p.weak_motor_persist_s - 1e-9 {
            return None;
        }
        self.weak_s = 0.0;
        if self.fraction[small] < 1.0 {
            // The other rotor was found weak before: the ratios contradict
            // each other, so neither is believed any longer.
            self.fraction = [1.0; 2];
            self.lp_delta = None;
            return None;
        }
        self.fraction[big] = (self.fraction[big] * ratio).max(0.2);
        // The commands' ratio starts again from the compensated command.
        self.lp_delta = None;
        let f = self.fraction[big];
        let failsafe = if rotor_borne && f < self.p.weak_motor_continue {
            Failsafe::CompensateAndLand
        } else {
            Failsafe::Compensate
        };
        Some(Detection {
            side: Some(if big == 0 { Side::Right } else { Side::Left }),
            value: Some(f),
            ..Detection::new(Detected::WeakMotor, failsafe)
        })
    }

    /// The reported positions against the tilts sent a step before (what
    /// they answer), low-passed over `SERVO_OFFSET_TAU_S`: a servo's lag
    /// averages out, an offset stays.
    fn servo_offsets(&mut self, ts: f64, x: &ActuatorInput) {
        let l = self.tilt_limit_rad;
        let sent = self.allocate(&x.cmd);
        let sent = [sent.lambda_r.clamp(-l, l), sent.lambda_l.clamp(-l, l)];
        if let Some(last) = self.last_sent_tilt.replace(sent) {
            let k = (ts / SERVO_OFFSET_TAU_S).min(1.0);
            for ((lp, reported), sent) in self.lp_offset.iter_mut().zip(x.reported).zip(last) {
                *lp += k * ((reported - sent) - *lp);
            }
        }
    }

    /// A servo off what it is sent, in steady flight: compensated.
    fn servo(&mut self, ts: f64) -> Option<Detection> {
        let [r, l] = self.lp_offset;
        let (i, off) = if r.abs() >= l.abs() { (0, r) } else { (1, l) };
        self.servo_s = if off.abs().to_degrees() > self.p.servo_offset_deg {
            self.servo_s + ts
        } else {
            0.0
        };
        if self.servo_seen || self.servo_s < self.p.servo_persist_s - 1e-9 {
            return None;
        }
        self.servo_seen = true;
        self.offset[i] = off;
        Some(Detection {
            side: Some(if i == 0 { Side::Right } else { Side::Left }),
            value: Some(off.to_degrees()),
            ..Detection::new(Detected::ServoFault, Failsafe::Compensate)
        })
    }

    /// The controller's command as the allocation sends it: a weak
    /// rotor's throttle divided by its believed fraction (clamped), both
    /// throttles 0 once the motors are cut, the tilts on one servo when
    /// the other is stuck.
    pub fn allocate(&self, cmd: &Actuators) -> Actuators {
        let shifted;
        let cmd = if self.offset == [0.0; 2] {
            cmd
        } else {
            shifted = Actuators {
                lambda_r: cmd.lambda_r - self.offset[0],
                lambda_l: cmd.lambda_l - self.offset[1],
                ..*cmd
            };
            &shifted
        };
        let mut out = match self.stuck {
            // Wing-borne the thrust can be given up to the moments.
            Some((side, at)) if !self.rotor_borne => {
                three_moments(self.residual.design(), cmd, side, at)
                    .unwrap_or_else(|| one_servo(cmd, side, at, false))
            }
            Some((side, at)) => one_servo(cmd, side, at, true),
            None => *cmd,
        };
        if self.cut {
            out.delta_r = 0.0;
            out.delta_l = 0.0;
            return out;
        }
        if self.fraction == [1.0; 2] {
            return out;
        }
        // Thrusts in units of a healthy rotor's full thrust, as the
        // controller asked them; a rotor gives at most its fraction. When
        // one asks more, both give up the excess: the differential (the
        // moment) is kept, the collective pays.
        let mut t = [cmd.delta_r, cmd.delta_l];
        let excess = (0..2)
            .map(|i| t[i].abs() - self.fraction[i])
            .fold(0.0, f64::max);
        if excess > 0.0 {
            for (i, ti) in t.iter_mut().enumerate() {
                let s = [cmd.delta_r, cmd.delta_l][i].signum();
                *ti -= s * excess;
            }
        }
        out.delta_r = (t[0] / self.fraction[0]).clamp(-1.0, 1.0);
        out.delta_l = (t[1] / self.fraction[1]).clamp(-1.0, 1.0);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(dr: f64, dl: f64, r: f64) -> ActuatorInput {
        ActuatorInput {
            cmd: Actuators {
                delta_r: dr,
                delta_l: dl,
                lambda_r: 0.0,
                lambda_l: 0.0,
            },
            w_body: Vector3::new(0.0, 0.0, r),
            f_body: None,
            flying: true,
            steady: true,
            reported: [0.0; 2],
            rotor_model_holds: true,
        }
    }

    fn monitor() -> ActuatorMonitor {
        ActuatorMonitor::new(&FailsafeParams::default(), &Airframe::default())
    }

    #[test]
    fn defaults_validate_and_bad_values_are_located() {
        assert!(FailsafeParams::default().problems("f").is_empty());
        let p = FailsafeParams {
            weak_motor_ratio: 1.2,
            gnss_timeout_s: 0.0,
            ..Default::default()
        };
        let probs = p.problems("controller.failsafe");
        let text = format!("{probs:?}");
        assert!(
            text.contains("controller.failsafe.weak_motor_ratio"),
            "{text}"
        );
        assert!(
            text.contains("controller.failsafe.gnss_timeout_s"),
            "{text}"
        );
    }

    #[test]
    fn a_steady_ratio_of_commands_is_a_weak_motor_and_its_fraction() {
        let mut m = monitor();
        let mut seen = None;
        for k in 0..900 {
            // Hover: the right rotor at 70 %, so the loops command 1/0.7.
            let det = m.update(0.02, &input(-0.4 / 0.7, -0.4, 0.0), true);
            if let Some(d) = det {
                seen = Some((k, d));
                break;
            }
        }
        let (k, d) = seen.expect("detected");
        // 5 s of settling in steady flight, then the ratio (low-passed
        // with τ = 1 s from the start) is below 0.85: 1.5 s of persistence.
        assert!((320..340).contains(&k), "{k}");
        assert_eq!(d.side, Some(Side::Right));
        // 70 % is above `weak_motor_continue`: the mission goes on.
        assert_eq!(d.failsafe, Failsafe::Compensate);
        let f = d.value.unwrap();
        assert!((f - 0.7).abs() < 0.05, "{f}");
        let a = m.allocate(&input(-0.4, -0.4, 0.0).cmd);
        assert!((a.delta_r - (-0.4 / f)).abs() < 1e-12);
        assert_eq!(a.delta_l, -0.4);
        // Asked more than it has: both give up the excess, the
        // differential stays.
        let a = m.allocate(&input(-0.9, -0.8, 0.0).cmd);
        assert!((a.delta_r * f - (-f)).abs() < 1e-12, "{a:?}");
        assert!((a.delta_l - (-f + 0.1)).abs() < 1e-12, "{a:?}");
        // At half thrust a hover lands.
        let mut m = monitor();
        let d = (0..900)
            .find_map(|_| m.update(0.02, &input(-0.4 / 0.5, -0.4, 0.0), true))
            .expect("detected");
        assert_eq!(d.failsafe, Failsafe::CompensateAndLand);
        // Wing-borne it flies on.
        let mut m = monitor();
        let d = (0..900)
            .find_map(|_| m.update(0.02, &input(0.4 / 0.5, 0.4, 0.0), false))
            .expect("detected");
        assert_eq!(d.failsafe, Failsafe::Compensate);
    }

    #[test]
    fn equal_commands_are_healthy_and_a_rotor_missing_its_yaw_moment_is_a_motor_out() {
        let af = Airframe::default();
        let mut m = ActuatorMonitor::new(&FailsafeParams::default(), &af);
        // The rates follow the rotors' yaw moment (right rotor out from
        // 20 s); the controller keeps sending the hover command.
        let cmd = input(-0.4, -0.4, 0.0).cmd;
        let mut r = 0.0;
        let mut t = 0.0;
        let det = loop {
            let x = input(cmd.delta_r, cmd.delta_l, r);
            if let Some(d) = m.update(0.02, &x, true) {
                break d;
            }
            let mut act = m.allocate(&cmd);
            if t >= 20.0 {
                act.delta_r = 0.0;
            }
            r += crate::rotors::RotorLoads::new(&af, &act).moment_body.z / af.izz * 0.02;
            t += 0.02;
            assert!(t < 25.0);
        };
        assert_eq!(det.detected, Detected::MotorOut);
        assert_eq!(det.side, Some(Side::Right));
        assert!(t > 20.0 && t - 20.0 <= 0.25, "{t}");
        assert!(m.cut);
        assert_eq!(m.allocate(&cmd).delta_l, 0.0);
    }

    #[test]
    fn a_stuck_servo_is_found_by_its_feedback_and_flown_on_the_other() {
        let mut m = monitor();
        let mut found = None;
        for k in 0..200 {
            // The controller works the tilts; the right servo reports 0.05.
            let c = 0.1 * (k as f64 * 0.1).sin();
            let mut x = input(-0.4, -0.4, 0.0);
            x.cmd.lambda_r = c;
            x.cmd.lambda_l = -c;
            x.reported = [0.05, -c];
            if let Some(d) = m.update(0.02, &x, true) {
                found = Some(d);
                break;
            }
        }
        let d = found.expect("found");
        assert_eq!(
            (d.detected, d.side, d.failsafe),
            (
                Detected::ServoStuck,
                Some(Side::Right),
                Failsafe::OneServoLand
            )
        );
        assert!((d.value.unwrap() - 0.05f64.to_degrees()).abs() < 1e-9);
        // Rotor-borne the free servo keeps the collective tilt.
        let mut cmd = input(-0.4, -0.4, 0.0).cmd;
        cmd.lambda_r = 0.1;
        let a = m.allocate(&cmd);
        assert_eq!((a.lambda_r, a.lambda_l), (0.05, 0.1 - 0.05));
    }
}
