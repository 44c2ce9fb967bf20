//! VTOL → fixed-wing transition from nose-down hover (paper §4.2, §6.2).
//!
//! Two strategies:
//!
//! - [`Strategy::Paper`]: what the paper does — switch straight to the
//!   fixed-wing loops with the collective throttle held at its fixed-wing
//!   trim value. The thrust reverses at once (pushing, 1.5 N against a
//!   7.3 N weight) and the aircraft dives nose first until the wing pulls it
//!   out. Measured here: 24.8 m lost (26.6 m with a 0.3 s reversal time),
//!   then, throttle still held, it cannot regain 13 m/s while climbing back
//!   and mushes at the fixed-wing stall guard's α ≈ 8°; without that guard
//!   it ends in the stable deep stall of the reference study (α ≈ 100°).
//! - [`Strategy::PitchUp`] (default): keep the thrust reversed (pulling,
//!   δ < 0, so the tilt and differential-tilt authority is large) and
//!   rotate the nose up toward level along a fast pitch ramp, with a
//!   quaternion attitude error (regular at θ = −90°), while the collective
//!   holds the altitude. Reverse the thrust (δ sign change to pushing) once
//!   the pitch passes `reverse_at_pitch_deg` (−10°), accelerate at high
//!   throttle with the nose 15° up, and hand over to the
//!   [`FixedWingController`] at the hand-over airspeed. Pulling thrust
//!   tilts backwards as the nose comes up (and the collective saturates
//!   near −20°), so the rotation is fast (240°/s) and the aircraft drifts
//!   only a little tail-first. The ramp slows down on the last few degrees
//!   so that, if the reversal takes time (no thrust and no tilt authority
//!   meanwhile), the nose does not coast far past level. Measured: 0.72 m
//!   lost and level at 2.2 s; 1.83 m and 3.0 s with a 0.3 s reversal time.
//!
//! Completion (both strategies), checked every control step: the
//! transition is **done** once |θ| < `max_pitch_deg` (15°), |φ| <
//! `max_pitch_deg`, |γ| < `max_gamma_deg` (5°, flight-path angle
//! asin(−v_down/|v|)) and airspeed ≥ `handover_airspeed_m_s` (13 m/s) have
//! held continuously for `hold_s` (0.5 s) — with PitchUp, while the
//! fixed-wing controller is flying. "Level flight" is reached at the start
//! of that window.
//!
//! With the wind laws on ([`TransitionController::with_wind`]) PitchUp has
//! a backstop (the paper's recipe is flown as the paper flew it): after `transition_max_wingborne_s` (5 s) of fixed-wing loops
//! without that window, the transition is done at the first step with a
//! valid airspeed at or above the hand-over speed and |θ|, |φ| within
//! `max_pitch_deg` (no γ, no hold). Measured on sensors in 8 m/s and
//! moderate turbulence: γ, taken from the ground velocity, swings ±30-60°
//! when a gusting headwind leaves 1-2 m/s of ground speed at 15 m/s of
//! airspeed, and the roll ±25° as the course loop chases that slow ground
//! track, so 2 of 16 cycles flew wing-borne to the 30 s phase limit. The
//! loops flying after the transition are the ones flying now, so the
//! backstop only ends the phase; `level_at_s` stays the strict window's.

use crate::autopilot::fixed_wing::{FixedWingController, FixedWingGains, FwRefs};
use crate::autopilot::wind_laws::WindParams;
use crate::autopilot::{ControlLog, ControlStep, Controller, Refs};
use crate::control::shaping::{Dwell, PitchRamp};
use crate::control::{lag_limited_omega, AttitudeLoops, Estimate, RotorHold, Virtual};
use crate::frames::{quat_from_euler, Euler};
use crate::params::Airframe;
use crate::problem::{Problems, Validate};
use serde::{Deserialize, Serialize};

/// How the transition is flown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// Fixed-wing loops at once, throttle at its fixed-wing trim value.
    Paper,
    /// Rotate with the thrust reversed, reverse near level, then fixed wing.
    #[default]
    PitchUp,
}

/// The pitches (deg) the thrust may be reversed at: from well into the
/// rotation to just past level.
pub const REVERSE_AT_PITCH_RANGE_DEG: std::ops::RangeInclusive<f64> = -80.0..=10.0;

/// Parameters of the transition (defaults designed for the V-Skye).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransitionParams {
    /// How to get from hover to wing-borne flight (see the module doc).
    pub strategy: Strategy,
    /// PitchUp: reverse the thrust once the pitch passes this (deg).
    pub reverse_at_pitch_deg: f64,
    /// PitchUp: top rate of the pitch reference from hover (deg/s).
    pub pitch_rate_deg_s: f64,
    /// PitchUp: the rotation aims this far past the reversal pitch (deg),
    /// approaching it at `pitch_approach_per_s` × the remaining angle, so the
    /// nose arrives at the reversal with a small rate: during a reversal
    /// gap (no thrust, no tilt authority) it would otherwise coast on.
    pub rotate_past_reversal_deg: f64,
    /// PitchUp: the pitch reference's approach rate (1/s × the remaining
    /// angle).
    pub pitch_approach_per_s: f64,
    /// PitchUp: reverse anyway after rotating this long (s), in case the
    /// nose stalls short of the reversal pitch.
    pub max_rotate_s: f64,
    /// PitchUp: pitch reference while accelerating after the reversal (deg).
    pub accelerate_pitch_deg: f64,
    /// PitchUp: collective throttle while accelerating (pushing).
    pub accelerate_throttle: f64,
    /// Attitude loops of the rotation and acceleration (per body axis, on
    /// the allocated plant θ̈ = a): closed-loop ω (rad/s).
    pub attitude_omega_rad_s: f64,
    /// Damping ζ of the attitude loops.
    pub attitude_zeta: f64,
    /// Altitude hold by the collective while rotating: ω (rad/s).
    pub altitude_omega_rad_s: f64,
    /// Damping ζ of the altitude hold.
    pub altitude_zeta: f64,
    /// Airspeed (m/s, valid pitot) at which PitchUp hands over to the
    /// fixed-wing loops; also part of the completion criterion (see the
    /// module doc).
    pub handover_airspeed_m_s: f64,
    /// Completion: |θ| and |φ| within this (deg).
    pub max_pitch_deg: f64,
    /// Completion: |flight-path angle γ| within this (deg).
    pub max_gamma_deg: f64,
    /// Completion: all of the criterion held this long (s).
    pub hold_s: f64,
}

impl Default for TransitionParams {
    fn default() -> Self {
        Self {
            strategy: Strategy::PitchUp,
            reverse_at_pitch_deg: -10.0,
            pitch_rate_deg_s: 240.0,
            rotate_past_reversal_deg: 5.0,
            pitch_approach_per_s: 8.0,
            max_rotate_s: 1.5,
            accelerate_pitch_deg: 15.0,
            accelerate_throttle: 0.95,
            attitude_omega_rad_s: 10.0,
            attitude_zeta: 0.8,
            altitude_omega_rad_s: 2.0,
            altitude_zeta: 0.9,
            handover_airspeed_m_s: 13.0,
            max_pitch_deg: 15.0,
            max_gamma_deg: 5.0,
            hold_s: 0.5,
        }
    }
}

impl Validate for TransitionParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[pitch_rate_deg_s, rotate_past_reversal_deg, pitch_approach_per_s,
                max_rotate_s, attitude_omega_rad_s, attitude_zeta, altitude_omega_rad_s,
                altitude_zeta, handover_airspeed_m_s, max_pitch_deg, max_gamma_deg],
            non_negative[hold_s],
        );
        crate::require!(
            out,
            path,
            self.reverse_at_pitch_deg,
            |v| REVERSE_AT_PITCH_RANGE_DEG.contains(&v),
            "must be in [-80, 10], got {v}"
        );
        crate::require!(
            out,
            path,
            self.accelerate_throttle,
            |v| v > 0.0 && v <= 1.0,
            "must be in (0, 1], got {v}"
        );
        crate::require!(
            out,
            path,
            self.accelerate_pitch_deg,
            |v| v.is_finite() && v.abs() < 30.0,
            "must be within ±30, got {v}"
        );
    }
}

/// Where the transition is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransitionPhase {
    /// PitchUp: nose coming up, thrust still reversed (pulling).
    Rotate,
    /// PitchUp: thrust reversed to pushing, building airspeed.
    Accelerate,
    /// The fixed-wing loops fly (Paper from the start).
    FixedWing,
    /// The completion criterion has held: hand over.
    Done,
}

/// References of the transition: the fixed-wing ones it ends in.
pub type TransitionRefs = FwRefs;

/// What the transition commanded, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitionLog {
    /// Where the transition is now.
    pub phase: TransitionPhase,
    /// The attitude loops' references and demands.
    pub attitude: AttitudeLoops,
    /// Flight-path angle (rad) and whether the completion criterion holds now.
    pub gamma: f64,
    /// The level-flight criterion holds now.
    pub level: bool,
    /// Time since the start (s).
    pub t: f64,
}

/// The transition controller.
#[derive(Debug, Clone)]
pub struct TransitionController {
    params: TransitionParams,
    fw: FixedWingController,
    ts: f64,
    hold: RotorHold,
    /// The design airframe's servo + motor time constants (s).
    lag_s: f64,
    phase: TransitionPhase,
    t: f64,
    pitch: PitchRamp,
    level: Dwell,
    u_prev: Virtual,
    /// The wind laws' backstop (s of fixed-wing loops), `None` without them.
    backstop_s: Option<f64>,
    /// When PitchUp handed over to the fixed-wing loops (s from the start).
    wingborne_at: Option<f64>,
}

impl TransitionController {
    /// `fw_gains` are the gains the fixed-wing loops use during and after
    /// the transition; `ts` the control period.
    pub fn new(
        af: &Airframe,
        params: &TransitionParams,
        fw_gains: &FixedWingGains,
        ts: f64,
    ) -> Self {
        let mut fw = FixedWingController::new(af, fw_gains, ts);
        if params.strategy == Strategy::Paper {
            fw.set_throttle_override(Some(fw_gains.airspeed.offset));
        }
        Self {
            params: params.clone(),
            fw,
            ts,
            hold: RotorHold::new(
                af,
                (params.attitude_omega_rad_s, params.attitude_zeta),
                (params.altitude_omega_rad_s, params.altitude_zeta),
                ts,
            ),
            lag_s: af.servo_tau_s + af.motor_tau_s,
            phase: match params.strategy {
                Strategy::Paper => TransitionPhase::FixedWing,
                Strategy::PitchUp => TransitionPhase::Rotate,
            },
            t: 0.0,
            pitch: PitchRamp::default(),
            level: Dwell::default(),
            u_prev: Virtual::default(),
            backstop_s: None,
            wingborne_at: None,
        }
    }

    /// The wind-aware autopilot's completion backstop (see the module
    /// doc), and the rotation's attitude loops slowed behind the actuator
    /// lags ([`WindParams::rotor_hold_omega_lag_rad`]); nothing changes
    /// when the wind laws are off.
    pub fn with_wind(mut self, p: &WindParams) -> Self {
        if p.enabled {
            self.backstop_s = Some(p.transition_max_wingborne_s);
            let omega = self.params.attitude_omega_rad_s;
            if let Some(w) = lag_limited_omega(omega, p.rotor_hold_omega_lag_rad, self.lag_s) {
                self.hold
                    .set_attitude((w, self.params.attitude_zeta), self.ts);
            }
        }
        self
    }

    /// Where the transition is.
    pub fn phase(&self) -> TransitionPhase {
        self.phase
    }

    /// The fixed-wing controller to continue with after `done` (its loop
    /// memories carry on, so the hand-over is bumpless; once done, the
    /// Paper strategy's held throttle is released to the airspeed loop).
    pub fn fixed_wing(&self) -> &FixedWingController {
        &self.fw
    }

    /// The fixed-wing loops, to fly on after `done` (bumpless).
    pub fn into_fixed_wing(self) -> FixedWingController {
        self.fw
    }

    /// Time (s from the start) at which level flight was reached, once the
    /// transition is done.
    pub fn level_at_s(&self) -> Option<f64> {
        if self.phase == TransitionPhase::Done {
            self.level.since()
        } else {
            None
        }
    }

    /// The rotor-borne phases (rotate, accelerate): the pitch slewed up
    /// on the rotors, then the hand-over to the fixed-wing loops.
    fn rotor_borne(
        &mut self,
        r: &FwRefs,
        m: &Estimate,
        p: &TransitionParams,
        log: &mut TransitionLog,
    ) -> Virtual {
        let (q, e, h) = (m.q, m.euler, m.altitude_m());
        let rev = p.reverse_at_pitch_deg.to_radians();
        if self.phase == TransitionPhase::Rotate && (e.pitch >= rev || self.t >= p.max_rotate_s) {
            self.phase = TransitionPhase::Accelerate;
        }
        let u4 = if self.phase == TransitionPhase::Rotate {
            // Collective holds the altitude with pulling thrust; with
            // the nose at or above the horizon that would push down,
            // so it pulls as little as allowed.
            match self
                .hold
                .pull_for_altitude(r.altitude_m, h, &q, &self.u_prev, 0.0)
            {
                Some(pull) => -pull.clamp(0.05, 1.0),
                None => -0.05,
            }
        } else {
            p.accelerate_throttle
        };
        let target = if self.phase == TransitionPhase::Rotate {
            rev + p.rotate_past_reversal_deg.to_radians()
        } else {
            p.accelerate_pitch_deg.to_radians()
        };
        let pitch_ref = self.pitch.step(
            e.pitch,
            target,
            p.pitch_rate_deg_s,
            p.pitch_approach_per_s,
            self.ts,
        );
        let euler_ref = Euler {
            roll: 0.0,
            pitch: pitch_ref,
            yaw: r.bearing_rad,
        };
        let (u, loops) =
            self.hold
                .attitude(&q, &quat_from_euler(euler_ref), euler_ref, u4, &self.u_prev);
        log.attitude = loops;
        if self.phase == TransitionPhase::Accelerate
            && m.airspeed_valid
            && m.airspeed_m_s >= p.handover_airspeed_m_s
        {
            // Hand over: the fixed-wing loops start from what is
            // applied now, the throttle integral at its trim value
            // (not at the acceleration throttle, which would wind
            // the airspeed loop up).
            self.fw.preload(
                &Virtual {
                    u4: self.fw.gains().airspeed.offset,
                    ..u
                },
                m,
            );
            self.phase = TransitionPhase::FixedWing;
            self.wingborne_at = Some(self.t);
        }
        u
    }
}

impl Controller for TransitionController {
    /// Starts the transition from the measured state with the virtual
    /// inputs currently applied (e.g. the hover trim). Call it once before
    /// the first [`TransitionController::update`].
    fn start(&mut self, u_now: &Virtual, m: &Estimate) {
        self.u_prev = *u_now;
        self.t = 0.0;
        self.level.reset();
        self.pitch.reset();
        self.hold.reset();
        self.wingborne_at = None;
        match self.params.strategy {
            Strategy::Paper => {
                self.phase = TransitionPhase::FixedWing;
                // Integrators of the fixed-wing loops as the paper's: the
                // altitude/pitch ones at the measured attitude, the throttle held.
                self.fw.preload(u_now, m);
                self.fw
                    .set_throttle_override(Some(self.fw.gains().airspeed.offset));
            }
            Strategy::PitchUp => self.phase = TransitionPhase::Rotate,
        }
    }

    /// One control step. Returns the virtual inputs, whether the transition
    /// is complete (hand over to [`TransitionController::fixed_wing`]) and
    /// what it did.
    fn update(&mut self, refs: &Refs, m: &Estimate) -> ControlStep {
        let r = &refs.fw;
        let e = m.euler;
        let v_ned = m.v_ned;
        let speed = v_ned.norm();
        let gamma = if speed > 0.1 {
            (-v_ned.z / speed).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        };
        let p = self.params.clone();

        let mut log = TransitionLog {
            phase: self.phase,
            attitude: AttitudeLoops {
                yaw_ref: r.bearing_rad,
                ..Default::default()
            },
            gamma,
            level: false,
            t: self.t,
        };

        let u = match self.phase {
            TransitionPhase::Rotate | TransitionPhase::Accelerate => {
                self.rotor_borne(r, m, &p, &mut log)
            }
            TransitionPhase::FixedWing | TransitionPhase::Done => {
                let step = self.fw.update(refs, m);
                if let Some(out) = step.log.fixed_wing() {
                    log.attitude = out.attitude;
                }
                step.u
            }
        };

        let max_att = p.max_pitch_deg.to_radians();
        let level = e.pitch.abs() < max_att
            && e.roll.abs() < max_att
            && gamma.abs() < p.max_gamma_deg.to_radians()
            && m.airspeed_valid
            && m.airspeed_m_s >= p.handover_airspeed_m_s
            && matches!(
                self.phase,
                TransitionPhase::FixedWing | TransitionPhase::Done
            );
        // Once done the window is kept: it dates the level flight.
        if self.phase != TransitionPhase::Done && self.level.held(level, self.t, p.hold_s) {
            self.phase = TransitionPhase::Done;
            self.fw.set_throttle_override(None);
        }
        if let (TransitionPhase::FixedWing, Some(limit), Some(t0)) =
            (self.phase, self.backstop_s, self.wingborne_at)
        {
            if self.t - t0 >= limit - 1e-9
                && m.airspeed_valid
                && m.airspeed_m_s >= p.handover_airspeed_m_s
                && e.pitch.abs() < max_att
                && e.roll.abs() < max_att
            {
                self.phase = TransitionPhase::Done;
                self.fw.set_throttle_override(None);
            }
        }
        log.level = level;
        log.phase = self.phase;
        self.u_prev = u;
        self.t += self.ts;
        ControlStep::new(
            u,
            self.phase == TransitionPhase::Done,
            ControlLog::Transition(log),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::fixed_wing::tests::{fly_period, periods};
    use crate::control::unmix;
    use crate::dynamics::{Plant, State};
    use crate::frames::{euler_from_quat, quat_from_vertical, VerticalEuler};
    use crate::rotors::Actuators;
    use nalgebra::Vector3;

    /// What a transition run measured.
    #[derive(Debug)]
    struct Outcome {
        done_at: Option<f64>,
        level_at: Option<f64>,
        /// Largest altitude below the start (m), over the whole run.
        alt_loss: f64,
        /// Largest distance from the start's bearing line (m).
        lateral: f64,
        /// Largest |α| after completion (rad).
        max_alpha_after: f64,
        max_pitch: f64,
        /// Pitch (rad) at the first pushing throttle command.
        pitch_at_reversal: Option<f64>,
        /// Whether the throttle command was pulling (< 0) before that.
        pulling_before: bool,
        final_alt: f64,
        final_v: f64,
        final_alpha: f64,
        /// Time of the lowest altitude (s).
        lowest_at: f64,
        /// Vertical speed at the end (m/s, down +).
        final_sink: f64,
    }

    /// Nose-down hover at 200 m with heading `heading` (vertical φ_v),
    /// transition toward that bearing, `duration` s on the real Plant
    /// (1 ms RK4, 50 Hz control, actuators held in between).
    fn run(
        af: &Airframe,
        params: &TransitionParams,
        duration: f64,
        heading: f64,
        kick: bool,
    ) -> Outcome {
        run_with(
            af,
            params,
            &FixedWingGains::tuned(af).unwrap(),
            duration,
            heading,
            kick,
        )
    }

    fn run_with(
        af: &Airframe,
        params: &TransitionParams,
        gains: &FixedWingGains,
        duration: f64,
        heading: f64,
        kick: bool,
    ) -> Outcome {
        let hover = Actuators::hover(af);
        let q0 = quat_from_vertical(VerticalEuler {
            phi_v: heading,
            ..Default::default()
        });
        let mut state = State {
            p_ned: Vector3::new(0.0, 0.0, -200.0),
            v_body: Vector3::zeros(),
            q: q0.into_inner(),
            w_body: Vector3::zeros(),
        };
        if kick {
            // Sideways drift and heading/sideways rates: 0.3 m/s along the
            // wing, 0.2 rad/s about the (vertical) nose and belly axes.
            state.v_body.y = 0.3;
            state.w_body = Vector3::new(0.2, 0.0, 0.2);
        }
        let mut plant = Plant::new(af.clone(), state, false, hover);
        let mut tc = TransitionController::new(af, params, gains, 0.02);
        tc.start(&unmix(&hover), &Estimate::of_plant(&plant));
        let refs = Refs {
            fw: FwRefs {
                altitude_m: 200.0,
                airspeed_m_s: 15.0,
                bearing_rad: heading,
            },
            ..Default::default()
        };
        let across = Vector3::new(-heading.sin(), heading.cos(), 0.0);
        let mut o = Outcome {
            done_at: None,
            level_at: None,
            alt_loss: 0.0,
            lateral: 0.0,
            max_alpha_after: 0.0,
            max_pitch: f64::NEG_INFINITY,
            pitch_at_reversal: None,
            pulling_before: true,
            final_alt: 0.0,
            final_v: 0.0,
            final_alpha: 0.0,
            lowest_at: 0.0,
            final_sink: 0.0,
        };
        let steps = periods(duration);
        for k in 0..steps {
            let t = k as f64 * 0.02;
            let m = Estimate::of_plant(&plant);
            let step = tc.update(&refs, &m);
            let (u, done) = (step.u, step.done);
            let e = euler_from_quat(&plant.state.attitude());
            if done && o.done_at.is_none() {
                o.done_at = Some(t);
                o.level_at = tc.level_at_s();
            }
            if o.pitch_at_reversal.is_none() {
                if u.u4 > 0.0 {
                    o.pitch_at_reversal = Some(e.pitch);
                } else {
                    o.pulling_before &= u.u4 < 0.0;
                }
            }
            let a = plant.loads().aero;
            let loss = 200.0 + plant.state.p_ned.z;
            if loss > o.alt_loss {
                o.alt_loss = loss;
                o.lowest_at = t;
            }
            o.lateral = o.lateral.max(plant.state.p_ned.dot(&across).abs());
            o.max_pitch = o.max_pitch.max(e.pitch);
            if o.done_at.is_some() {
                o.max_alpha_after = o.max_alpha_after.max(a.alpha.abs());
            }
            o.final_alpha = a.alpha;
            fly_period(&mut plant, &u, t);
        }
        o.final_alt = -plant.state.p_ned.z;
        o.final_v = Estimate::of_plant(&plant).airspeed_m_s;
        o.final_sink = plant.state.v_ned().z;
        o
    }

    /// The PitchUp design targets: altitude loss ≤ 5 m, level flight within
    /// 4 s, lateral deviation ≤ 1 m (with a sideways kick), thrust reversed
    /// only once the pitch passes the reversal pitch, then steady fixed-wing
    /// flight (15 s after the start: altitude within 1 m, airspeed within
    /// 0.5 m/s of the references, never near stall after completion).
    fn assert_pitch_up_targets(o: &Outcome) {
        assert!(o.alt_loss <= 5.0, "{o:?}");
        assert!(o.level_at.is_some_and(|t| t <= 4.0), "{o:?}");
        assert!(o.lateral <= 1.0, "{o:?}");
        assert!(o.pulling_before, "{o:?}");
        // The switch happens on the first control step past −10°: at the
        // ramp's end rate (≤ 2.5° per step) it is before −5°.
        let rev = o.pitch_at_reversal.expect("thrust reversed").to_degrees();
        assert!((-10.0..-5.0).contains(&rev), "{rev}");
        assert!(
            (o.final_alt - 200.0).abs() < 1.0 && (o.final_v - 15.0).abs() < 0.5,
            "{o:?}"
        );
        assert!(o.max_alpha_after < 10f64.to_radians(), "{o:?}");
    }

    /// Measured: 0.72 m lost (lowest at 1.06 s), level at 2.22 s, done
    /// (criterion held 0.5 s) at 2.72 s; 0.52 m sideways with the kick;
    /// reversal at θ = −7.5°; peak pitch 17.5°.
    #[test]
    fn pitch_up_meets_the_targets_without_reversal_time() {
        let af = Airframe::default();
        let o = run(&af, &TransitionParams::default(), 15.0, 0.0, true);
        assert_pitch_up_targets(&o);
        assert!(o
            .done_at
            .is_some_and(|t| (t - o.level_at.unwrap() - 0.5).abs() < 1e-9));
    }

    /// Measured with a 0.3 s thrust-reversal gap: 1.83 m lost (lowest at
    /// 1.46 s), level at 3.00 s, done at 3.50 s; 0.49 m sideways with the
    /// kick; peak pitch 26.9° (the nose coasts while there is no thrust).
    #[test]
    fn pitch_up_meets_the_targets_with_a_0_3_s_reversal_time() {
        let af = Airframe {
            reversal_time_s: 0.3,
            ..Airframe::default()
        };
        let o = run(&af, &TransitionParams::default(), 15.0, 0.0, true);
        assert_pitch_up_targets(&o);
        // The gap costs altitude: more than without it.
        let no_gap = run(
            &Airframe::default(),
            &TransitionParams::default(),
            15.0,
            0.0,
            true,
        );
        assert!(
            o.alt_loss > no_gap.alt_loss + 0.5,
            "{} vs {}",
            o.alt_loss,
            no_gap.alt_loss
        );
    }

    /// Physics and controller are invariant under a rotation about the
    /// vertical: the transition toward east or any bearing is the same
    /// manoeuvre (to integration round-off, 1e-6 m).
    #[test]
    fn pitch_up_is_the_same_manoeuvre_toward_any_bearing() {
        let af = Airframe::default();
        let north = run(&af, &TransitionParams::default(), 6.0, 0.0, true);
        for heading in [std::f64::consts::FRAC_PI_2, -2.0] {
            let o = run(&af, &TransitionParams::default(), 6.0, heading, true);
            assert!(
                (o.alt_loss - north.alt_loss).abs() < 1e-6
                    && (o.lateral - north.lateral).abs() < 1e-6,
                "{o:?}"
            );
            assert_eq!(o.level_at, north.level_at);
        }
    }

    /// The paper's recipe, as measured here (the bounds bracket the
    /// measurement by about ±20 %, enough to flag a change of outcome class:
    /// a PitchUp-like pull-out loses < 2 m, the deep stall below keeps
    /// sinking): the throttle reverses to its 15 m/s trim at once, the
    /// aircraft dives nose first and pulls out after 24.8 m (26.6 m with
    /// the 0.3 s gap), lowest at 3.3 s; with the throttle held it then
    /// cannot climb back at 15 m/s, mushes at the stall guard's α ≈ 8° at
    /// 9.7 m/s, and never meets the completion criterion.
    #[test]
    fn paper_strategy_runs_and_loses_about_25_m() {
        let paper = TransitionParams {
            strategy: Strategy::Paper,
            ..Default::default()
        };
        for (rev, loss) in [(0.0, 24.84), (0.3, 26.56)] {
            let af = Airframe {
                reversal_time_s: rev,
                ..Airframe::default()
            };
            let o = run(&af, &paper, 30.0, 0.0, false);
            assert!((o.alt_loss - loss).abs() < 0.2 * loss, "{o:?}");
            assert!((2.6..4.0).contains(&o.lowest_at), "{o:?}");
            assert!(o.done_at.is_none(), "{o:?}");
            assert!(
                o.final_v < 13.0 && o.final_alpha.abs() < 10f64.to_radians(),
                "{o:?}"
            );
            // Pushing from the first step, in nose-down hover (θ = −90° to
            // the round-off of the Euler extraction).
            assert!(
                o.pitch_at_reversal
                    .is_some_and(|p| (p + std::f64::consts::FRAC_PI_2).abs() < 1e-9),
                "{o:?}"
            );
        }
    }

    /// Without the fixed-wing stall guard the same recipe ends as the
    /// reference study found (vskye-model.md §4: a stable deep stall at
    /// α ≈ 97°, sinking 5.7 m/s). Measured: α 100.1°, sinking 5.62 m/s,
    /// 166 m lost in 40 s; bounds ±10° and ±1 m/s bracket the study's figures.
    #[test]
    fn paper_strategy_without_the_stall_guard_ends_in_a_deep_stall() {
        let af = Airframe::default();
        let mut gains = FixedWingGains::tuned(&af).unwrap();
        gains.alpha_guard_rad = std::f64::consts::PI;
        let paper = TransitionParams {
            strategy: Strategy::Paper,
            ..Default::default()
        };
        let o = run_with(&af, &paper, &gains, 40.0, 0.0, false);
        assert!((o.final_alpha.to_degrees() - 97.0).abs() < 10.0, "{o:?}");
        assert!((o.final_sink - 5.7).abs() < 1.0, "{o:?}");
        assert!(o.alt_loss > 100.0 && o.done_at.is_none(), "{o:?}");
    }

    /// The wind laws' backstop: with a γ limit no flight meets the level
    /// window never holds; without the laws the transition never ends,
    /// with them it ends 5 s after the hand-over to the fixed-wing loops
    /// (calm air: the attitude is level then).
    #[test]
    fn with_the_wind_laws_a_window_that_never_holds_ends_at_the_backstop() {
        let af = Airframe::default();
        let gains = FixedWingGains::tuned(&af).unwrap();
        let params = TransitionParams {
            max_gamma_deg: 1e-9,
            ..Default::default()
        };
        let fly = |wind: &WindParams| {
            let hover = Actuators::hover(&af);
            let state = State {
                p_ned: Vector3::new(0.0, 0.0, -200.0),
                v_body: Vector3::zeros(),
                q: quat_from_vertical(VerticalEuler::default()).into_inner(),
                w_body: Vector3::zeros(),
            };
            let mut plant = Plant::new(af.clone(), state, false, hover);
            let mut tc = TransitionController::new(&af, &params, &gains, 0.02).with_wind(wind);
            tc.start(&unmix(&hover), &Estimate::of_plant(&plant));
            let refs = Refs {
                fw: FwRefs {
                    altitude_m: 200.0,
                    airspeed_m_s: 15.0,
                    bearing_rad: 0.0,
                },
                ..Default::default()
            };
            let (mut handover, mut done) = (None, None);
            for k in 0..periods(12.0) {
                let t = k as f64 * 0.02;
                let step = tc.update(&refs, &Estimate::of_plant(&plant));
                if handover.is_none() && tc.phase() == TransitionPhase::FixedWing {
                    handover = Some(t);
                }
                if step.done && done.is_none() {
                    done = Some(t);
                }
                fly_period(&mut plant, &step.u, t);
            }
            (handover, done)
        };
        let off = fly(&WindParams {
            enabled: false,
            ..Default::default()
        });
        assert!(off.0.is_some() && off.1.is_none(), "{off:?}");
        let (handover, done) = fly(&WindParams::default());
        let (h, d) = (handover.unwrap(), done.expect("the backstop ends it"));
        assert!((d - h - 5.0).abs() < 0.021, "hand-over {h} s, done {d} s");
    }

    #[test]
    fn params_round_trip_validate_and_reject_unknown_keys() {
        crate::params::test_support::assert_table_round_trips::<TransitionParams>();
        let partial: TransitionParams =
            toml::from_str("strategy = \"paper\"\nreverse_at_pitch_deg = -20.0").unwrap();
        assert_eq!(partial.strategy, Strategy::Paper);
        assert_eq!(partial.reverse_at_pitch_deg, -20.0);
        let bad = TransitionParams {
            accelerate_throttle: 1.5,
            ..Default::default()
        };
        assert!(bad.check("transition").is_err());
    }
}
