//! Actuator health from what the autopilot measures (issue 21): the
//! motor-out check on the yaw-moment residual against the design airframe's
//! rotor model, the stuck-servo check on the servos' position feedback, and
//! the allocation that flies on one servo. Used by
//! `autopilot::failsafe::ActuatorMonitor`.
//!
//! - **Motor out**: the yaw-axis moment the gyros measure
//!   (`Izz ṙ + (Iyy − Ixx) p q`, the rate differenced over one control
//!   period) less the one the rotor model gives for the command sent (its
//!   throttles through the design's motor lag), low-passed over
//!   `MOMENT_TAU_S`. A rotor that gives nothing leaves its own moment
//!   missing: the residual is minus that rotor's predicted moment, so
//!   `ρ = −residual / moment_i` is the fraction of rotor i's thrust
//!   missing (1 out, 0.3 for a motor at 70 %, ≤ 0.05 for the ±5 % build
//!   spread). The fraction is read beyond what the design's known
//!   uncertainty explains (`INERTIA_UNCERTAINTY` and the others: the
//!   robust campaign's build spread). The yaw axis is the
//!   differential-thrust axis in every mode and the airframe has almost no
//!   aerodynamic yaw moment there, so the model holds in hover, cruise and
//!   the landing alike; it does not in the transitions (thrust reversal,
//!   large flow angles), on the ground or in a wobble: the check is armed
//!   only after a calm in steady flight (see [`MotorResidual::update`]).
//!   On sensors the accelerometer confirms it: a rotor giving nothing also
//!   leaves its thrust missing from the specific force, where a gust's yaw
//!   moment (moderate turbulence in a hover) leaves the thrust as it is.
//! - **Servo stuck**: the tilt servos are read back (digital servos with
//!   position feedback, as Volz's or DroneCAN actuators report it to
//!   ArduPilot and PX4): a servo whose reported position has not moved by
//!   `STUCK_MOVE_DEG` while the commands sent since it last moved ranged
//!   over `servo_stuck_range_deg` is stuck, at the position it reports
//!   ([`ServoWatch`]). A healthy servo follows within its lag (10–50 ms);
//!   an offset servo moves with its command; a servo against its stop gets
//!   a clamped command that does not range.
//! - **One servo**: rotor-borne, [`one_servo`] keeps the collective tilt;
//!   wing-borne, [`three_moments`] gives the three moments asked from the
//!   free servo and both throttles.

use crate::faults::Side;
use crate::params::Airframe;
use crate::rotors::{Actuators, RotorLoads};
use nalgebra::Vector3;

/// Time constant of the yaw-moment residual and the rotor moments (s).
const MOMENT_TAU_S: f64 = 0.1;
/// A rotor's predicted yaw moment below this (N·m): too little thrust for
/// the fraction missing to mean anything (δ ≈ 0.03).
const MOMENT_MIN_NM: f64 = 0.1;
/// Steady flight this long before the motor check is armed (s): the
/// transient of a mode change (a thrust reversal, the pull-out) is over.
const ARM_SETTLE_S: f64 = 2.0;
/// Body rates under this (rad/s) ...
const ARM_RATE_RAD_S: f64 = 2.5;
/// ... for this long (s) arm the motor check (an aircraft that wobbles,
/// e.g. a slow-servo build in a gusty hover, is never calm that long: the
/// rotor model's lag and inertia errors are largest there) ...
const ARM_CALM_S: f64 = 0.5;
/// ... and it stays armed this long after they were last under it (s): a
/// rotor failing makes the rates grow, a tumble that began elsewhere does
/// not arm it.
const ARM_HOLD_S: f64 = 1.0;
/// The build's uncertainty the residual must exceed (the robust
/// campaign's spread about the design): inertia ±20 % (a moment of the
/// rates' change read 1/0.8 − 1 off), the motors' lag ±0.02 s (the
/// predicted moment that far behind or ahead), thrust ±5 %.
const INERTIA_UNCERTAINTY: f64 = 0.25;
/// See [`INERTIA_UNCERTAINTY`] (s).
const MOTOR_TAU_UNCERTAINTY_S: f64 = 0.02;
/// See [`INERTIA_UNCERTAINTY`].
const THRUST_UNCERTAINTY: f64 = 0.05;
/// The share of the missing fraction the accelerometer must confirm: the
/// specific force along the rotor short by at least this × `missing_min`
/// of its predicted thrust (the design mass ±10 % reads ±0.2 of one
/// rotor's thrust in a hover; a rotor giving nothing reads ≈ 1).
const THRUST_CONFIRM: f64 = 0.7;
/// A servo whose reported position moved less than this (°) ...
const STUCK_MOVE_DEG: f64 = 0.25;

/// The yaw-moment residual check of a rotor giving nothing.
#[derive(Debug, Clone)]
pub struct MotorResidual {
    design: Airframe,
    /// The throttles the motors have reached, by the design's motor lag.
    lag: Option<[f64; 2]>,
    /// The predicted yaw moments of the last step (N·m): right, left.
    predicted: Option<[f64; 2]>,
    last_w: Option<Vector3<f64>>,
    /// Low-passed residual and rotor moments (N·m).
    lp: [f64; 5],
    /// Low-passed fraction of each rotor's predicted thrust the measured
    /// specific force is short of: right, left.
    lp_short: [f64; 2],
    steady_s: f64,
    calm_s: f64,
    since_calm_s: f64,
    persist_s: f64,
    last_side: Option<Side>,
}

/// What the residual check saw at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorOutSeen {
    /// The rotor whose moment is missing.
    pub side: Side,
    /// The fraction of its thrust missing.
    pub missing: f64,
}

impl MotorResidual {
    /// A check against the `design` airframe's rotor model.
    pub fn new(design: &Airframe) -> Self {
        Self {
            design: design.clone(),
            lag: None,
            predicted: None,
            last_w: None,
            lp: [0.0; 5],
            lp_short: [0.0; 2],
            steady_s: 0.0,
            calm_s: 0.0,
            since_calm_s: f64::INFINITY,
            persist_s: 0.0,
            last_side: None,
        }
    }

    /// The airframe the rotor model is of.
    pub fn design(&self) -> &Airframe {
        &self.design
    }

    /// Forgets the history (on the ground, motors idle).
    pub fn reset(&mut self) {
        self.lag = None;
        self.predicted = None;
        self.last_w = None;
        self.lp = [0.0; 5];
        self.lp_short = [0.0; 2];
        self.steady_s = 0.0;
        self.calm_s = 0.0;
        self.since_calm_s = f64::INFINITY;
        self.persist_s = 0.0;
    }

    /// One control step of `ts`: `sent` is the command the motors get
    /// from now (after the allocation), `w_body` the measured rates,
    /// `steady` flight the rotor model holds in. Armed after
    /// `ARM_SETTLE_S` of it and `ARM_CALM_S` of rates under
    /// `ARM_RATE_RAD_S`, for `ARM_HOLD_S` after that calm. A rotor missing
    /// more than `missing_min` of its thrust (the same rotor) for
    /// `persist_s`: seen. With the measured specific force `f_body`
    /// (m/s², body), only if it is short of that rotor's thrust too
    /// (`THRUST_CONFIRM`).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        ts: f64,
        sent: &Actuators,
        w_body: Vector3<f64>,
        f_body: Option<Vector3<f64>>,
        steady: bool,
        missing_min: f64,
        persist_s: f64,
    ) -> Option<MotorOutSeen> {
        self.steady_s = if steady { self.steady_s + ts } else { 0.0 };
        if w_body.norm() < ARM_RATE_RAD_S {
            self.calm_s += ts;
        } else {
            self.calm_s = 0.0;
        }
        self.since_calm_s = if self.calm_s >= ARM_CALM_S {
            0.0
        } else {
            self.since_calm_s + ts
        };
        let armed = self.steady_s >= ARM_SETTLE_S && self.since_calm_s <= ARM_HOLD_S;
        let af = &self.design;
        // The residual of the step that ends now: the rates' change since
        // the last step against the moment the last command predicted.
        let residual = match (self.last_w, self.predicted) {
            (Some(w0), Some([m_r, m_l])) => {
                let r_dot = (w_body.z - w0.z) / ts;
                Some(af.izz * r_dot + (af.iyy - af.ixx) * w_body.x * w_body.y - (m_r + m_l))
            }
            _ => None,
        };
        self.last_w = Some(w_body);
        let k_lag = if af.motor_tau_s > 0.0 {
            (ts / af.motor_tau_s).min(1.0)
        } else {
            1.0
        };
        let lag = self.lag.get_or_insert([sent.delta_r, sent.delta_l]);
        lag[0] += k_lag * (sent.delta_r - lag[0]);
        lag[1] += k_lag * (sent.delta_l - lag[1]);
        let one = |delta_r: f64, delta_l: f64| {
            let a = Actuators {
                delta_r,
                delta_l,
                ..*sent
            };
            RotorLoads::new(af, &a).moment_body.z
        };
        let moments = [one(lag[0], 0.0), one(0.0, lag[1])];
        let k = (ts / MOMENT_TAU_S).min(1.0);
        if let Some(f) = f_body {
            let force = |delta_r: f64, delta_l: f64| {
                let a = Actuators {
                    delta_r,
                    delta_l,
                    ..*sent
                };
                RotorLoads::new(af, &a).force_body
            };
            let each = [force(lag[0], 0.0), force(0.0, lag[1])];
            let short = each[0] + each[1] - f * af.mass_kg;
            for (lp, fi) in self.lp_short.iter_mut().zip(each) {
                let n2 = fi.norm_squared();
                let x = if n2 > 0.0 { short.dot(&fi) / n2 } else { 0.0 };
                *lp += k * (x - *lp);
            }
        }
        let before = self.predicted.replace(moments);
        let (Some(e), Some([m_r, m_l])) = (residual, before) else {
            return None;
        };
        // The net moment asked and how fast it changes: what the design's
        // inertia and motor-lag errors make of it.
        let net = m_r + m_l;
        let net_rate = (moments[0] + moments[1] - net) / ts;
        let now = [e, m_r, m_l, net.abs(), net_rate.abs()];
        for (lp, x) in self.lp.iter_mut().zip(now) {
            *lp += k * (x - *lp);
        }
        let [e, m_r, m_l, net, net_rate] = self.lp;
        let unknown = INERTIA_UNCERTAINTY * net
            + MOTOR_TAU_UNCERTAINTY_S * net_rate
            + THRUST_UNCERTAINTY * (m_r.abs() + m_l.abs());
        // The rotor whose missing moment the residual is: the one whose
        // moment has the residual's opposite sign.
        let (side, m) = if e * m_r < 0.0 {
            (Side::Right, m_r)
        } else {
            (Side::Left, m_l)
        };
        // Beyond what the build's uncertainty explains.
        let missing = if m.abs() >= MOMENT_MIN_NM {
            (-e - unknown * (-e).signum()) / m
        } else {
            0.0
        };
        // The same rotor all along: a residual that changes sides is the
        // model's lag, not a rotor.
        let same = self.last_side.replace(side) == Some(side);
        let i = usize::from(side == Side::Left);
        let confirmed = f_body.is_none() || self.lp_short[i] >= THRUST_CONFIRM * missing_min;
        self.persist_s = if armed && same && confirmed && missing > missing_min {
            self.persist_s + ts
        } else {
            0.0
        };
        (self.persist_s >= persist_s - 1e-9).then_some(MotorOutSeen { side, missing })
    }
}

/// The stuck-servo check on the servos' reported positions.
#[derive(Debug, Clone, Default)]
pub struct ServoWatch {
    /// Per servo (right, left): the reported position when it last moved
    /// and the range of the commands sent after that (rad).
    anchor: [Option<(f64, f64, f64)>; 2],
    /// The commands of the last step: what the reported positions answer.
    last_cmd: Option<[f64; 2]>,
}

impl ServoWatch {
    /// One control step: `cmd` the tilts commanded now, `reported` the
    /// positions the servos report (after the last step's command). A
    /// servo that has not moved while the commands sent since it last did
    /// ranged over `range_deg`, the last one still half that away: (side,
    /// the position it is stuck at, rad). A healthy servo on its way to
    /// a command that comes back to it stops without being stuck: the
    /// commands it was chasing when it last moved do not count.
    pub fn update(
        &mut self,
        cmd: [f64; 2],
        reported: [f64; 2],
        range_deg: f64,
    ) -> Option<(Side, f64)> {
        let last = self.last_cmd.replace(cmd)?;
        let range = range_deg.to_radians();
        let mut out = None;
        for i in 0..2 {
            let fresh = (reported[i], f64::INFINITY, f64::NEG_INFINITY);
            let a = self.anchor[i].get_or_insert(fresh);
            if (reported[i] - a.0).abs() > STUCK_MOVE_DEG.to_radians() {
                *a = fresh;
                continue;
            }
            a.1 = a.1.min(last[i]);
            a.2 = a.2.max(last[i]);
            let away = (last[i] - reported[i]).abs();
            if out.is_none() && a.2 - a.1 > range && away > 0.5 * range {
                let side = if i == 0 { Side::Right } else { Side::Left };
                out = Some((side, reported[i]));
            }
        }
        out
    }
}

/// The command `cmd` flown with the `side` servo stuck at `stuck` (rad):
/// the free servo keeps the collective tilt (`keep_pitch`: hover, where it
/// holds the position; the heading is given up) or the differential tilt
/// (wing-borne, where it holds the roll, which the wing does not: the
/// pitch rides on the wing's static stability and the throttles).
pub fn one_servo(cmd: &Actuators, side: Side, stuck: f64, keep_pitch: bool) -> Actuators {
    let mut out = *cmd;
    let (want_stuck, free) = match side {
        Side::Right => (cmd.lambda_r, cmd.lambda_l),
        Side::Left => (cmd.lambda_l, cmd.lambda_r),
    };
    // What the stuck servo fails to give, made up on the free one: the sum
    // of the tilts (collective) or their difference (differential).
    let short = want_stuck - stuck;
    let free = if keep_pitch {
        free + short
    } else {
        free - short
    };
    match side {
        Side::Right => {
            out.lambda_r = stuck;
            out.lambda_l = free;
        }
        Side::Left => {
            out.lambda_l = stuck;
            out.lambda_r = free;
        }
    }
    out
}

/// Wing-borne with the `side` servo stuck at `stuck` (rad): the three
/// moments the controller's `cmd` asks of the `design` rotors, from the
/// free servo and both throttles (the rotor moments are linear in each
/// rotor's thrust along and across the body x axis, and the stuck rotor's
/// two are in the ratio of its tilt), the collective thrust given up: the
/// wing glides on it. `None` where that needs a reversed or saturated
/// rotor (a stuck tilt near zero leaves the pitch and roll moments to the
/// free rotor alone).
pub fn three_moments(af: &Airframe, cmd: &Actuators, side: Side, stuck: f64) -> Option<Actuators> {
    let m = RotorLoads::new(af, cmd).moment_body;
    let (k_t, k_q) = (af.k_thrust_n, af.k_torque_nm);
    let (x, y) = (af.rotor_x_m, af.rotor_y_m);
    // Unknowns: the stuck rotor's thrust along x (its z part is that ×
    // tan λ), the free rotor's along x and z; for the left rotor stuck the
    // roles of the y arm and of the reaction torque's sense swap.
    let s = if side == Side::Right { 1.0 } else { -1.0 };
    let t = stuck.tan();
    // Mx = y k_T (b_L − b_R) + k_Q (a_R − a_L)
    // My = −x k_T (b_R + b_L)
    // Mz = y k_T (a_L − a_R) − k_Q (b_R − b_L)
    // with (stuck, free) = (R, L) for s = +1; mirrored (y → −y, k_Q → −k_Q)
    // for s = −1.
    let a = nalgebra::Matrix3::new(
        s * (-y * k_t * t + k_q),
        -s * k_q,
        s * y * k_t,
        -x * k_t * t,
        0.0,
        -x * k_t,
        s * (-y * k_t - k_q * t),
        s * y * k_t,
        s * k_q,
    );
    let sol = a.lu().solve(&Vector3::new(m.x, m.y, m.z))?;
    let (a_stuck, a_free, b_free) = (sol[0], sol[1], sol[2]);
    let sense = (cmd.delta_r + cmd.delta_l).signum();
    let d_stuck = a_stuck / stuck.cos();
    let d_free = a_free.signum() * a_free.hypot(b_free);
    let l_free = (b_free / a_free).atan();
    let ok = |d: f64| d * sense > 0.0 && d.abs() <= 1.0;
    if !(ok(d_stuck) && ok(d_free) && l_free.abs() <= af.tilt_limit_rad) {
        return None;
    }
    Some(match side {
        Side::Right => Actuators {
            delta_r: d_stuck,
            delta_l: d_free,
            lambda_r: stuck,
            lambda_l: l_free,
        },
        Side::Left => Actuators {
            delta_r: d_free,
            delta_l: d_stuck,
            lambda_r: l_free,
            lambda_l: stuck,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::mixer::unmix;

    fn hover(af: &Airframe) -> Actuators {
        Actuators::hover(af)
    }

    /// Flies the residual check on a rigid body that turns as the rotors
    /// `plant` push it, the controller sending `sent`.
    fn fly(plant: impl Fn(&Actuators) -> Actuators, steps: u32) -> Option<(u32, MotorOutSeen)> {
        let af = Airframe::default();
        let mut m = MotorResidual::new(&af);
        let mut w = Vector3::zeros();
        let sent = hover(&af);
        for k in 0..steps {
            if let Some(s) = m.update(0.02, &sent, w, None, true, 0.6, 0.1) {
                return Some((k, s));
            }
            let mz = RotorLoads::new(&af, &plant(&sent)).moment_body.z;
            w.z += mz / af.izz * 0.02;
        }
        None
    }

    #[test]
    fn a_rotor_giving_nothing_is_its_missing_yaw_moment() {
        // Healthy, and 5 % weak (the build spread): nothing.
        assert_eq!(fly(|a| *a, 400), None);
        assert_eq!(
            fly(
                |a| Actuators {
                    delta_r: 0.95 * a.delta_r,
                    ..*a
                },
                400
            ),
            None
        );
        // The right rotor out after 3 s of healthy hover (the check is
        // armed after 2 s).
        let out = |a: &Actuators| Actuators { delta_r: 0.0, ..*a };
        let af = Airframe::default();
        let mut m = MotorResidual::new(&af);
        let sent = hover(&af);
        let mut w = Vector3::zeros();
        let mut seen = None;
        for k in 0..400 {
            if let Some(s) = m.update(0.02, &sent, w, None, true, 0.6, 0.1) {
                seen = Some((k, s));
                break;
            }
            let act = if k < 150 { sent } else { out(&sent) };
            let mz = RotorLoads::new(&af, &act).moment_body.z;
            w.z += mz / af.izz * 0.02;
        }
        let (k, s) = seen.expect("seen");
        assert_eq!(s.side, Side::Right);
        // The low-passed fraction when the persistence ends.
        assert!(s.missing > 0.7 && s.missing < 1.05, "{s:?}");
        // The residual's low-pass (0.1 s) reaches 0.6 within ~0.1 s, then
        // 0.1 s of persistence.
        assert!((150..=165).contains(&k), "{k}");
    }

    #[test]
    fn a_servo_that_does_not_move_while_its_command_ranges_is_stuck() {
        let mut w = ServoWatch::default();
        let sine = |k: u32| 5f64.to_radians() * (k as f64 * 0.05).sin();
        // Both follow a 5° sine (the left one 2° off its command): healthy.
        for k in 0..500 {
            let c = sine(k);
            let off = 2f64.to_radians();
            assert_eq!(w.update([c, c], [c, c + off], 3.0), None, "{k}");
        }
        // The right one stops where it is while its command goes on
        // rising: stuck once the command has ranged over 3° with it still.
        let at = sine(499);
        let mut found = None;
        for k in 0..200 {
            let c = at + 0.2f64.to_radians() * k as f64;
            if let Some(d) = w.update([c, c], [at, c], 3.0) {
                found = Some((k, d));
                break;
            }
        }
        let (k, (side, stuck)) = found.expect("stuck");
        assert_eq!((side, stuck), (Side::Right, at));
        // 3° at 0.2° a step, less what the command moved in the last
        // 0.25° the servo moved before it stopped.
        assert!((13..=17).contains(&k), "{k}");
    }

    #[test]
    fn a_slow_servo_chasing_a_command_that_comes_back_is_not_stuck() {
        // A 50 ms servo at 6 rad/s, the command jumping 6° away and back
        // every few steps (a take-off's first corrections): it stops short
        // of commands it no longer needs to reach, without being stuck.
        let mut w = ServoWatch::default();
        let mut pos = 0.0;
        for k in 0..500u32 {
            let c = if k % 7 < 2 { 0.1 } else { 0.0 };
            assert_eq!(w.update([c, c], [pos, pos], 3.0), None, "{k}");
            let next: f64 = pos + (c - pos) * (1.0 - (-0.02f64 / 0.05).exp());
            pos += (next - pos).clamp(-6.0 * 0.02, 6.0 * 0.02);
        }
    }

    #[test]
    fn one_servo_keeps_the_collective_or_the_differential_tilt() {
        let cmd = Actuators {
            delta_r: -0.4,
            delta_l: -0.4,
            lambda_r: 0.05,
            lambda_l: -0.02,
        };
        let want = unmix(&cmd);
        let a = one_servo(&cmd, Side::Right, 0.15, true);
        assert_eq!(a.lambda_r, 0.15);
        assert!((unmix(&a).u2 - want.u2).abs() < 1e-12);
        let a = one_servo(&cmd, Side::Left, -0.1, false);
        assert_eq!(a.lambda_l, -0.1);
        assert!((unmix(&a).u3 - want.u3).abs() < 1e-12);
    }

    #[test]
    fn one_servo_and_both_throttles_give_the_three_moments_asked() {
        let af = Airframe::default();
        // A cruise command (pushing rotors, tilted 8° down) and one a
        // little off it.
        for (side, stuck) in [(Side::Right, -0.14), (Side::Left, -0.12)] {
            let cmd = Actuators {
                delta_r: 0.08,
                delta_l: 0.07,
                lambda_r: -0.15,
                lambda_l: -0.12,
            };
            let a = three_moments(&af, &cmd, side, stuck).expect("solvable");
            let want = RotorLoads::new(&af, &cmd).moment_body;
            let got = RotorLoads::new(&af, &a).moment_body;
            assert!((got - want).norm() < 1e-9, "{side:?}: {got} vs {want}");
            let l = if side == Side::Right {
                a.lambda_r
            } else {
                a.lambda_l
            };
            assert_eq!(l, stuck);
        }
    }
}
