//! Back-transition: fixed-wing flight → nose-down hover.
//!
//! What the physics allows (vskye-model.md §2-3). In level flight below
//! the stall speed the wing cannot carry the weight, and the pulling
//! thrust (toward the tail, δ < 0) only lifts with the nose below the
//! horizon — where, flying level, the angle of attack is negative and the
//! wing pushes *down* (C_L ≈ −0.4 from −10° to −30°). Near the stall
//! speed no pitch between about −40° and the trim α holds the altitude
//! with the thrust available (2 k_T = 19.6 N). At −60° to −90° it is easy:
//! the broadside wing brakes at 20-30 m/s² (C_D90 = 1.2) with almost no
//! lift, and a hover-sized pull holds the weight. So the pitch is not
//! scheduled gradually on airspeed: once slow, the nose is pitched down
//! quickly (slewed at 120°/s) straight toward −60°…−90°, and then the pitch
//! is scheduled on the *ground* velocity, as the tilt that brakes it.
//!
//! Phases ([`BackTransitionPhase`]):
//!
//! 1. **Reverse** (only with a pulling deceleration and a finite
//!    `reversal_time_s`): the collective goes to pulling at cruise; the
//!    attitude at the start is held by a PD (no integrator to wind up
//!    while the rotors give no thrust and no tilt authority) for the
//!    reversal time + `reverse_settle_s`.
//! 2. **Decelerate**: the [`FixedWingController`] holds altitude and
//!    course, its throttle held at −`decelerate_pull_throttle` (−0.2: the
//!    reversed thrust is a 3.9 N brake, ≈ 7 m/s² with the drag) — or, with
//!    `decelerate_pull_throttle = 0`, its airspeed loop slows toward
//!    1.05 × stall on drag alone (throttle at its floor; 7× the distance).
//!    Until the airspeed is ≤ `brake_at_stall_ratio` × stall (1.1 × 9.5 m/s).
//! 3. **Brake**: attitude reference `q_nd ⊗ q_x(bearing) ⊗ q_y(θ_v) ⊗
//!    q_z(ψ_v)` (= yaw bearing, pitch θ_v − 90°: regular from level to
//!    nose-down), through the quaternion error, per-axis PD (ω 10 rad/s,
//!    ζ 0.8) and the fixed-wing [`Allocator`](crate::control::Allocator)
//!    at the current collective.
//!    The pitch reference slews from the measured pitch toward −90° + θ_v,
//!    where θ_v (and ψ_v, faded in once the nose is 45° down) come from a
//!    PI on the ground velocity along (across) the bearing, ±30°. The
//!    collective holds the altitude: pulling |u4| = (m(g + a_up) − the
//!    model's vertical aero force) / the upward thrust per unit |u4|
//!    (thrust axis tilted by the collective tilt), with a_up from an
//!    altitude PD (ω 2, ζ 0.9); with the nose at or above the horizon
//!    (thrust cannot lift) it pulls at `max_pull_throttle`, i.e. brakes.
//!    The heading is the bearing throughout: φ_v = bearing at the end.
//!
//! **Completion criterion** (checked every control step, in Brake): the
//! back-transition is **done** once all of these have held continuously
//! for `hold_s` (0.3 s): the nose within `max_tilt_deg` (10°) of straight
//! down ([`nose_tilt_from_down`], so |θ_v|, |ψ_v| ≲ 10°), horizontal ground
//! speed ≤ `max_ground_speed_m_s` (0.3 m/s), |vertical speed| ≤
//! `max_vertical_speed_m_s` (0.1 m/s) and |ω_B| ≤ `max_rate_rad_s`
//! (0.3 rad/s). The collective then is near hover (u4 ≈ −0.371 against
//! −0.3746) and the tilts near zero, so the VTOL cascade takes over without
//! a bump: preload its vertical-speed integrator with the last u4
//! (`VtolController::preload_collective`), hold the position where it
//! ended, heading = bearing. After `done` the controller keeps hovering
//! with the braking loops if called again.
//!
//! Measured (tests below; 15 m/s trim, 200 m, 1 ms RK4, 50 Hz): done at
//! 3.30 s, 0.48 m peak altitude deviation, 10.4 m from the start; with a
//! 0.3 s reversal gap 4.00 s, 1.26 m, 14.7 m; the VTOL hold afterwards
//! stays within 0.05 m.
//!
//! The wing's share of the vertical force is taken from the model with
//! the inertial velocity (no wind estimate); in wind the altitude loop
//! takes up the error (1.5 m/s steady wind: 0.54 m peak deviation). The
//! hover ends with the wing broadside to the flight direction, so into a
//! headwind it needs a lean of about atan(½ρV²S·C_D90 / mg): the default
//! `max_tilt_deg` allows headwinds up to ≈ 2.5 m/s, as does the VTOL
//! cascade's ±10° x/y tilt limit. Both are parameters
//! (`[controller.back_transition]`, `[controller.vtol.x]`); with 40° and
//! ±0.7 rad a 4 m/s headwind works (`tests/fixed_wing.rs`).

use crate::aerodynamics::aero_loads;
use crate::autopilot::fixed_wing::{FixedWingController, FixedWingGains, FwRefs};
use crate::autopilot::wind_laws::WindParams;
use crate::autopilot::{ControlLog, ControlStep, Controller, Refs};
use crate::control::shaping::{Dwell, PitchRamp};
use crate::control::{
    lag_limited_omega, AttitudeLoops, Estimate, Pid, PidGains, RotorHold, Virtual,
};
use crate::frames::{euler_from_quat, nose_tilt_from_down, quat_from_vertical, VerticalEuler};
use crate::params::Airframe;
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;

mod params;
pub use params::BackTransitionParams;

/// Where the back-transition is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackTransitionPhase {
    /// The rotors are reversing to pulling (finite reversal time only):
    /// attitude held, no thrust yet.
    Reverse,
    /// Fixed-wing loops hold altitude and course while the aircraft slows
    /// toward the stall speed (pulling thrust as a brake, or drag only).
    Decelerate,
    /// Nose pitched down toward the hover, pulling thrust holding the
    /// altitude, its tilt braking the ground speed to zero.
    Brake,
    /// The completion criterion has held: hand over to the VTOL cascade.
    Done,
}

/// What the back-transition commanded, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackTransitionLog {
    /// Where the back-transition is now.
    pub phase: BackTransitionPhase,
    /// Near nose-down the 3-2-1 references trade roll against yaw (gimbal
    /// lock); the vertical references below are regular there.
    pub attitude: AttitudeLoops,
    /// Braking: thrust-tilt references (vertical Euler θ_v, ψ_v, rad; the
    /// heading reference φ_v is the bearing).
    pub theta_v_ref: f64,
    /// The sideways tilt reference ψ_v (rad).
    pub psi_v_ref: f64,
    /// Measured airspeed (m/s) and whether the completion criterion holds now.
    pub airspeed_m_s: f64,
    /// The hover criterion holds now.
    pub settled: bool,
    /// Time since the start (s).
    pub t: f64,
}

/// The back-transition controller.
#[derive(Debug, Clone)]
pub struct BackTransitionController {
    params: BackTransitionParams,
    af: Airframe,
    fw: FixedWingController,
    ts: f64,
    stall_m_s: f64,
    hold: RotorHold,
    /// Ground velocity along and across the bearing → θ_v, ψ_v references.
    vel: [Pid; 2],
    phase: BackTransitionPhase,
    t: f64,
    /// Attitude held while the rotors reverse.
    q_hold: UnitQuaternion<f64>,
    brake_at: Option<f64>,
    pitch: PitchRamp,
    settled: Dwell,
    u_prev: Virtual,
    /// Wind-aware completion and brake limits (`[controller.wind]`).
    wind: Option<WindParams>,
    /// Thrust-axis reference of the last brake step (NED unit vector).
    nose_ref: Option<Vector3<f64>>,
}

impl BackTransitionController {
    /// `fw_gains` are the fixed-wing loops that fly the deceleration (e.g.
    /// `FixedWingGains::tuned(af)`); `ts` the control period.
    pub fn new(
        af: &Airframe,
        params: &BackTransitionParams,
        fw_gains: &FixedWingGains,
        ts: f64,
    ) -> Self {
        let tilt = params.max_brake_tilt_deg.to_radians();
        let vel = PidGains::new(
            params.velocity_gain_rad_per_m_s,
            params.velocity_ti_s,
            0.0,
            -tilt,
            tilt,
        );
        Self {
            params: params.clone(),
            af: af.clone(),
            fw: FixedWingController::new(af, fw_gains, ts),
            ts,
            stall_m_s: af.stall_speed_m_s(),
            hold: RotorHold::new(
                af,
                (params.attitude_omega_rad_s, params.attitude_zeta),
                (params.altitude_omega_rad_s, params.altitude_zeta),
                ts,
            ),
            vel: [Pid::new(vel, ts), Pid::new(vel, ts)],
            phase: BackTransitionPhase::Decelerate,
            t: 0.0,
            q_hold: UnitQuaternion::identity(),
            brake_at: None,
            pitch: PitchRamp::default(),
            settled: Dwell::default(),
            u_prev: Virtual::default(),
            wind: None,
            nose_ref: None,
        }
    }

    /// With the wind laws on: the brake may lean as far as the rotors can
    /// hold (not `max_brake_tilt_deg`), and the hover is reached when the
    /// attitude is within `max_tilt_deg` of the brake's own reference, i.e.
    /// of the lean that holds the aircraft still in the wind, not of the
    /// vertical; after `back_transition_max_brake_s` slow enough, the VTOL
    /// cascade (which leans for the wind itself) takes over anyway. Behind
    /// actuator lags the attitude loops are slowed
    /// ([`WindParams::rotor_hold_omega_lag_rad`]).
    pub fn with_wind(mut self, p: &WindParams) -> Self {
        if p.enabled {
            let tilt = p.lean_limit(&self.af);
            for pid in &mut self.vel {
                pid.gains.min = -tilt;
                pid.gains.max = tilt;
            }
            let lag = self.af.servo_tau_s + self.af.motor_tau_s;
            let omega = self.params.attitude_omega_rad_s;
            if let Some(w) = lag_limited_omega(omega, p.rotor_hold_omega_lag_rad, lag) {
                self.hold
                    .set_attitude((w, self.params.attitude_zeta), self.ts);
            }
            self.wind = Some(p.clone());
        }
        self
    }

    /// Where the back-transition is.
    pub fn phase(&self) -> BackTransitionPhase {
        self.phase
    }

    /// Time (s from the start) at which the braking (pitch-down) began.
    pub fn brake_at_s(&self) -> Option<f64> {
        self.brake_at
    }

    fn begin_decelerate(&mut self, u: &Virtual, m: &Estimate) {
        self.phase = BackTransitionPhase::Decelerate;
        self.fw.preload(u, m);
        let pull = self.params.decelerate_pull_throttle;
        self.fw.set_throttle_override((pull > 0.0).then_some(-pull));
    }

    /// Attitude PD toward `q_ref`, allocated at collective `u4`.
    fn attitude(
        &mut self,
        q: &UnitQuaternion<f64>,
        q_ref: &UnitQuaternion<f64>,
        u4: f64,
        log: &mut BackTransitionLog,
    ) -> Virtual {
        let (u, loops) = self
            .hold
            .attitude(q, q_ref, euler_from_quat(q_ref), u4, &self.u_prev);
        log.attitude = loops;
        u
    }

    /// The brake (and the hover once done): the pulling thrust tilted
    /// from the ground velocity, its collective holding the altitude.
    fn brake(
        &mut self,
        r: &FwRefs,
        m: &Estimate,
        p: &BackTransitionParams,
        log: &mut BackTransitionLog,
    ) -> Virtual {
        let (q, v_ned, h) = (m.q, m.v_ned, m.altitude_m());
        // Thrust tilt from the ground velocity in the heading frame:
        // +θ_v tilts the pulling thrust backwards, +ψ_v to the left,
        // so positive velocities ask for positive tilts.
        let (sb, cb) = r.bearing_rad.sin_cos();
        let v_fwd = cb * v_ned.x + sb * v_ned.y;
        let v_lat = -sb * v_ned.x + cb * v_ned.y;
        let theta_v_cmd = self.vel[0].update(v_fwd, 0.0);
        // The pitch (3-2-1) reference slews from the measured pitch
        // toward −90° + θ_v: fast, but slowing on the last degrees.
        let target = theta_v_cmd - FRAC_PI_2;
        let pitch_ref = self.pitch.step(
            target,
            target,
            p.pitch_rate_deg_s,
            p.pitch_approach_per_s,
            self.ts,
        );
        let theta_v_ref = pitch_ref + FRAC_PI_2;
        // Sideways tilt only once the nose is well down: near level
        // flight ψ_v is a yaw, i.e. sideslip.
        let w_lat = ((FRAC_PI_2 - theta_v_ref.abs()) / (FRAC_PI_2 / 2.0)).clamp(0.0, 1.0);
        let psi_v_ref = w_lat * self.vel[1].update(v_lat, 0.0);
        // φ_v = bearing: qz(bearing)·qy(pitch_ref)·qz(ψ_v), regular
        // everywhere, so one reference covers level to nose-down.
        let q_ref = quat_from_vertical(VerticalEuler {
            phi_v: r.bearing_rad,
            theta_v: theta_v_ref,
            psi_v: psi_v_ref,
        });

        // Collective: the pulling thrust (along −X_B, tilted by λ)
        // supplies what the wing does not of m(g + a_up). The wing's
        // share is the model's, from the inertial velocity (no wind
        // estimate: in wind the altitude loop takes up the error).
        // With the nose at or above the horizon the thrust cannot
        // lift, so it brakes as hard as allowed.
        let aero = aero_loads(&self.af, &m.v_body, &q, &Vector3::zeros());
        let aero_up = -(q * aero.force_body).z;
        let pull = match self
            .hold
            .pull_for_altitude(r.altitude_m, h, &q, &self.u_prev, aero_up)
        {
            Some(pull) => pull.clamp(p.min_pull_throttle, p.max_pull_throttle),
            None => p.max_pull_throttle,
        };
        log.theta_v_ref = theta_v_ref;
        log.psi_v_ref = psi_v_ref;
        self.nose_ref = Some(q_ref * Vector3::x());
        self.attitude(&q, &q_ref, -pull, log)
    }
}

impl Controller for BackTransitionController {
    /// Starts the back-transition from the measured state with the virtual
    /// inputs currently applied (e.g. the fixed-wing controller's last
    /// output). Call it once before the first
    /// [`BackTransitionController::update`].
    fn start(&mut self, u_now: &Virtual, m: &Estimate) {
        self.u_prev = *u_now;
        self.t = 0.0;
        self.brake_at = None;
        self.pitch.reset();
        self.settled.reset();
        self.hold.reset();
        self.vel.iter_mut().for_each(Pid::reset);
        self.q_hold = m.q;
        let pull = self.params.decelerate_pull_throttle;
        if pull > 0.0 && self.af.reversal_time_s > 0.0 && u_now.u4 > 0.0 {
            self.phase = BackTransitionPhase::Reverse;
        } else {
            self.begin_decelerate(u_now, m);
        }
    }

    /// One control step. Returns the virtual inputs, whether the
    /// back-transition is complete (hand over to the VTOL cascade) and what
    /// it did. After completion it keeps hovering with the braking loops.
    fn update(&mut self, refs: &Refs, m: &Estimate) -> ControlStep {
        let r = &refs.fw;
        let p = self.params.clone();
        let q = m.q;
        let v_ned = m.v_ned;

        if self.phase == BackTransitionPhase::Reverse
            && self.t >= self.af.reversal_time_s + p.reverse_settle_s - 1e-9
        {
            let u = self.u_prev;
            self.begin_decelerate(&u, m);
        }
        if matches!(
            self.phase,
            BackTransitionPhase::Reverse | BackTransitionPhase::Decelerate
        ) && (m.airspeed_m_s <= p.brake_at_stall_ratio * self.stall_m_s
            || self.t >= p.max_decelerate_s)
        {
            self.phase = BackTransitionPhase::Brake;
            self.brake_at = Some(self.t);
            self.pitch.start_at(m.euler.pitch);
            self.hold.reset();
            self.vel.iter_mut().for_each(Pid::reset);
        }

        let mut log = BackTransitionLog {
            phase: self.phase,
            attitude: AttitudeLoops {
                yaw_ref: r.bearing_rad,
                ..Default::default()
            },
            theta_v_ref: 0.0,
            psi_v_ref: 0.0,
            airspeed_m_s: m.airspeed_m_s,
            settled: false,
            t: self.t,
        };

        let u = match self.phase {
            BackTransitionPhase::Reverse => {
                let q_hold = self.q_hold;
                self.attitude(&q, &q_hold, -p.decelerate_pull_throttle, &mut log)
            }
            BackTransitionPhase::Decelerate => {
                let decelerate = Refs {
                    fw: FwRefs {
                        altitude_m: r.altitude_m,
                        airspeed_m_s: p.decelerate_to_stall_ratio * self.stall_m_s,
                        bearing_rad: r.bearing_rad,
                    },
                    ..*refs
                };
                let step = self.fw.update(&decelerate, m);
                if let Some(out) = step.log.fixed_wing() {
                    log.attitude = out.attitude;
                }
                step.u
            }
            BackTransitionPhase::Brake | BackTransitionPhase::Done => {
                self.brake(r, m, &p, &mut log)
            }
        };

        let braking = matches!(
            self.phase,
            BackTransitionPhase::Brake | BackTransitionPhase::Done
        );
        let tilt_ok = match (&self.wind, self.nose_ref) {
            (Some(_), Some(nose)) => (q * Vector3::x()).angle(&nose) <= p.max_tilt_deg.to_radians(),
            _ => nose_tilt_from_down(&q) <= p.max_tilt_deg.to_radians(),
        };
        if let (Some(w), Some(t0)) = (&self.wind, self.brake_at) {
            if braking
                && self.t - t0 >= w.back_transition_max_brake_s
                && v_ned.norm() <= w.back_transition_backstop_speed_m_s
            {
                self.phase = BackTransitionPhase::Done;
            }
        }
        let settled = braking
            && tilt_ok
            && v_ned.x.hypot(v_ned.y) <= p.max_ground_speed_m_s
            && v_ned.z.abs() <= p.max_vertical_speed_m_s
            && m.w_body.norm() <= p.max_rate_rad_s;
        if self.phase != BackTransitionPhase::Done && self.settled.held(settled, self.t, p.hold_s) {
            self.phase = BackTransitionPhase::Done;
        }
        log.settled = settled;
        log.phase = self.phase;
        self.u_prev = u;
        self.t += self.ts;
        ControlStep::new(
            u,
            self.phase == BackTransitionPhase::Done,
            ControlLog::BackTransition(log),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::fixed_wing::tests::{fly_period, periods, PERIOD_S};
    use crate::autopilot::vtol::{VtolController, VtolGains, VtolRefs};
    use crate::dynamics::{Plant, State};
    use crate::frames::{vertical_from_quat, wrap_pi};
    use crate::problem::Validate;
    use crate::trim::level_trim;

    /// Trimmed level flight at `airspeed` and 200 m, flying `bearing` (the
    /// north trim turned about the vertical), with the trim's virtual inputs.
    fn trimmed_plant(af: &Airframe, bearing: f64, airspeed: f64) -> (Plant, Virtual) {
        let trim = level_trim(af, airspeed).unwrap();
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), bearing);
        let state = State {
            p_ned: Vector3::new(0.0, 0.0, -200.0),
            v_body: trim.state.v_body,
            q: (rot * trim.state.attitude()).into_inner(),
            w_body: Vector3::zeros(),
        };
        (
            Plant::new(af.clone(), state, false, trim.actuators),
            trim.virtual_inputs(),
        )
    }

    /// One back-transition flight.
    struct Case {
        af: Airframe,
        params: BackTransitionParams,
        bearing: f64,
        airspeed: f64,
        wind_ned: Vector3<f64>,
        /// VTOL hover after the hand-over (s).
        hold_s: f64,
    }

    impl Case {
        fn new(reversal_time_s: f64, bearing: f64) -> Self {
            Self {
                af: Airframe {
                    reversal_time_s,
                    ..Airframe::default()
                },
                params: BackTransitionParams::default(),
                bearing,
                airspeed: 15.0,
                wind_ned: Vector3::zeros(),
                hold_s: 20.0,
            }
        }
    }

    /// What a back-transition flight measured.
    #[derive(Debug, Default)]
    struct Outcome {
        /// Brake start and completion (s from the start).
        brake_at: Option<f64>,
        done_at: Option<f64>,
        /// Up to completion: largest |altitude − 200 m| and lowest altitude
        /// (m), largest distance off the bearing line (m), largest angle of
        /// attack before the brake (rad).
        alt_dev: f64,
        min_alt: f64,
        lateral: f64,
        max_alpha_before_brake: f64,
        /// Horizontal distance (m) from the start and from the brake point
        /// to where the back-transition ended.
        dist_from_start: f64,
        dist_from_brake: f64,
        /// At completion: vertical Euler θ_v, ψ_v and heading error φ_v −
        /// bearing (rad), speed (m/s), |ω| (rad/s), collective u4.
        end_theta_v: f64,
        end_psi_v: f64,
        end_heading_err: f64,
        end_speed: f64,
        end_rate: f64,
        end_u4: f64,
        /// VTOL hover after the hand-over: largest distance from the end
        /// position (m), largest |θ_v| or |ψ_v| (rad) and |heading error|
        /// (rad), and the step of u4 at the first VTOL command.
        hold_dev: f64,
        hold_tilt: f64,
        hold_heading_err: f64,
        hold_u4_step: f64,
    }

    /// Flies `c` on the real Plant (1 ms RK4, 50 Hz control, actuators held
    /// in between): the back-transition for up to 20 s, then, once done, the
    /// tuned VTOL cascade holding the end position with heading = bearing,
    /// its vertical-speed integrator preloaded with the last u4.
    fn fly(c: &Case) -> Outcome {
        let af = &c.af;
        let (mut plant, u0) = trimmed_plant(af, c.bearing, c.airspeed);
        plant.wind_ned = c.wind_ned;
        let gains = FixedWingGains::tuned(af).unwrap();
        let mut bt = BackTransitionController::new(af, &c.params, &gains, 0.02);
        bt.start(&u0, &Estimate::of_plant(&plant));
        let refs = Refs {
            fw: FwRefs {
                altitude_m: 200.0,
                bearing_rad: c.bearing,
                airspeed_m_s: 0.0,
            },
            ..Default::default()
        };
        let across = Vector3::new(-c.bearing.sin(), c.bearing.cos(), 0.0);
        let mut o = Outcome {
            min_alt: f64::INFINITY,
            ..Default::default()
        };
        let mut brake_p = None;
        let mut u_end = None;
        let steps = periods(20.0);
        for k in 0..steps {
            let t = k as f64 * PERIOD_S;
            let m = Estimate::of_plant(&plant);
            let step = bt.update(&refs, &m);
            let (u, done) = (step.u, step.done);
            let ControlLog::BackTransition(log) = step.log else {
                panic!("a back-transition logs a back-transition step")
            };
            let s = plant.state;
            let h = -s.p_ned.z;
            o.alt_dev = o.alt_dev.max((h - 200.0).abs());
            o.min_alt = o.min_alt.min(h);
            o.lateral = o.lateral.max(s.p_ned.dot(&across).abs());
            if matches!(
                log.phase,
                BackTransitionPhase::Brake | BackTransitionPhase::Done
            ) {
                brake_p.get_or_insert(s.p_ned);
            } else {
                o.max_alpha_before_brake = o.max_alpha_before_brake.max(plant.loads().aero.alpha);
            }
            if done {
                o.done_at = Some(t);
                o.brake_at = bt.brake_at_s();
                let v = vertical_from_quat(&s.attitude());
                o.end_theta_v = v.theta_v;
                o.end_psi_v = v.psi_v;
                o.end_heading_err = wrap_pi(v.phi_v - c.bearing);
                o.end_speed = s.v_ned().norm();
                o.end_rate = s.w_body.norm();
                o.end_u4 = u.u4;
                o.dist_from_start = s.p_ned.xy().norm();
                o.dist_from_brake = (s.p_ned - brake_p.unwrap()).xy().norm();
                u_end = Some(u);
                break;
            }
            fly_period(&mut plant, &u, t);
        }
        let Some(u_end) = u_end else { return o };
        let mut vtol = VtolController::new(&VtolGains::tuned(af), 0.02);
        vtol.preload_collective(u_end.u4);
        let vrefs = VtolRefs {
            p_ned: plant.state.p_ned,
            vz_ff: 0.0,
            v_ff_ned: Vector3::zeros(),
            heading: c.bearing,
            weathervane: false,
        };
        let hold = Refs {
            vtol: vrefs,
            ..Default::default()
        };
        let steps = periods(c.hold_s);
        for k in 0..steps {
            let s = plant.state;
            let vertical = vertical_from_quat(&s.attitude());
            let out = vtol.update(&hold, &Estimate::of_plant(&plant));
            if k == 0 {
                o.hold_u4_step = (out.u.u4 - u_end.u4).abs();
            }
            o.hold_dev = o.hold_dev.max((s.p_ned - vrefs.p_ned).norm());
            o.hold_tilt = o
                .hold_tilt
                .max(vertical.theta_v.abs())
                .max(vertical.psi_v.abs());
            o.hold_heading_err = o
                .hold_heading_err
                .max(wrap_pi(vertical.phi_v - c.bearing).abs());
            fly_period(&mut plant, &out.u, k as f64 * PERIOD_S);
        }
        o
    }

    /// The brief's targets: done within 15 s, altitude within 5 m of the
    /// start (peak) and never below 190 m, ending nearly nose-down (|θ_v|,
    /// |ψ_v| < 10°) on the bearing (heading within 1°), slower than
    /// 1.5 m/s; then the VTOL cascade holds the end position within 1 m
    /// for 20 s. Plus the completion criterion itself (speed, rate).
    fn assert_targets(o: &Outcome) {
        let deg = f64::to_radians;
        assert!(o.done_at.is_some_and(|t| t <= 15.0), "{o:#?}");
        assert!(o.alt_dev <= 5.0 && o.min_alt >= 190.0, "{o:#?}");
        assert!(
            o.end_theta_v.abs() < deg(10.0) && o.end_psi_v.abs() < deg(10.0),
            "{o:#?}"
        );
        assert!(o.end_heading_err.abs() < deg(1.0), "{o:#?}");
        assert!(o.end_speed < 1.5 && o.end_rate <= 0.3, "{o:#?}");
        assert!(o.hold_dev <= 1.0, "{o:#?}");
        assert!(
            o.hold_tilt < deg(10.0) && o.hold_heading_err < deg(1.0),
            "{o:#?}"
        );
    }

    /// Default (pulling deceleration), ideal rotors. Measured: braking at
    /// 0.68 s (10.4 m/s), done at 3.30 s; peak altitude deviation 0.48 m
    /// (lowest 199.52 m); stopped 10.4 m from the start (1.8 m after the
    /// brake); α ≤ 6.4° before the brake; at the end θ_v 0.45°, ψ_v 0,
    /// heading = bearing, 0.18 m/s, |ω| 0.002 rad/s, u4 −0.3706 (hover
    /// −0.3746). VTOL hold: within 0.042 m for 20 s, tilt ≤ 3.2°, first u4
    /// step 0.021 (its P term on the 0.1 m/s residual climb). East and
    /// bearing −2 rad are the same manoeuvre turned (round-off, 1e-6).
    #[test]
    fn meets_the_targets_heading_north_and_east() {
        let north = fly(&Case::new(0.0, 0.0));
        assert_targets(&north);
        assert!(
            north.dist_from_start < 15.0 && north.alt_dev < 1.0,
            "{north:#?}"
        );
        assert!(
            north.max_alpha_before_brake < 8f64.to_radians(),
            "{north:#?}"
        );
        assert!(north.hold_u4_step < 0.05, "{north:#?}");
        for bearing in [FRAC_PI_2, -2.0] {
            let o = fly(&Case::new(0.0, bearing));
            assert_targets(&o);
            assert_eq!(o.done_at, north.done_at);
            assert!(
                (o.alt_dev - north.alt_dev).abs() < 1e-6
                    && (o.dist_from_start - north.dist_from_start).abs() < 1e-6
                    && o.lateral < 1e-6,
                "{o:#?}"
            );
        }
    }

    /// With a 0.3 s thrust-reversal gap the reversal happens at cruise, in
    /// the Reverse phase: the attitude is held, but with no thrust there is
    /// no tilt authority, the wing's nose-down moment (x_AC·L) drops the
    /// nose to about −4° and the aircraft sinks at up to about 1.7 m/s before the
    /// fixed-wing loops recover. Measured: peak deviation 1.26 m (lowest
    /// 198.74 m), brake at 0.98 s, done at 4.00 s, stopped 14.7 m from the
    /// start (1.8 m after the brake); α ≤ 7.0° before the brake; VTOL hold
    /// within 0.041 m. (0.6 s gap, not asserted: 2.97 m, done at 4.74 s.)
    #[test]
    fn meets_the_targets_with_a_0_3_s_reversal_time() {
        let o = fly(&Case::new(0.3, 0.0));
        assert_targets(&o);
        let ideal = fly(&Case::new(0.0, 0.0));
        // The gap costs altitude, time and distance.
        assert!(o.alt_dev > ideal.alt_dev + 0.3 && o.alt_dev < 2.0, "{o:#?}");
        assert!(o.done_at.unwrap() > ideal.done_at.unwrap(), "{o:#?}");
        assert!(
            o.dist_from_start > ideal.dist_from_start && o.dist_from_start < 20.0,
            "{o:#?}"
        );
        assert!(o.max_alpha_before_brake < 8f64.to_radians(), "{o:#?}");
        let east = fly(&Case::new(0.3, FRAC_PI_2));
        assert_targets(&east);
        assert!((east.alt_dev - o.alt_dev).abs() < 1e-6, "{east:#?}");
    }

    /// The brief's sequence (slow on drag alone toward 1.05× stall,
    /// throttle at its floor, then reverse at the brake) also meets the
    /// targets but takes 7× the distance. Measured: braking at 5.42 s
    /// (10.4 m/s), done at 8.08 s, 69.6 m from the start, 0.51 m peak
    /// deviation; with the 0.3 s gap (now at the brake, under the braking
    /// PD): done at 8.30 s, 73.0 m, 0.56 m.
    #[test]
    fn decelerating_on_drag_alone_also_works_but_takes_longer() {
        for rev in [0.0, 0.3] {
            let mut c = Case::new(rev, 0.0);
            c.params.decelerate_pull_throttle = 0.0;
            let o = fly(&c);
            assert_targets(&o);
            assert!(o.dist_from_start > 50.0 && o.alt_dev < 1.0, "{o:#?}");
            assert!(o.brake_at.is_some_and(|t| t > 4.0), "{o:#?}");
        }
    }

    /// Steady 1.5 m/s head-, tail- and crosswind: the velocity integrators
    /// find the tilt that cancels the wind's drag on the hovering wing
    /// (θ_v −4.0° to +3.7°), so the ground speed still goes to zero.
    /// Measured: done by 3.42 s, peak deviation ≤ 0.54 m, VTOL hold within
    /// 0.12 m.
    #[test]
    fn meets_the_targets_in_a_steady_wind() {
        for (bearing, wind) in [
            (0.0, Vector3::new(-1.5, 0.0, 0.0)),
            (0.0, Vector3::new(1.5, 0.0, 0.0)),
            (FRAC_PI_2, Vector3::new(-1.5, 0.0, 0.0)),
        ] {
            let mut c = Case::new(0.0, bearing);
            c.wind_ned = wind;
            let o = fly(&c);
            assert_targets(&o);
            assert!(o.done_at.is_some_and(|t| t < 5.0), "{o:#?}");
        }
    }

    /// From slower or faster cruise the same sequence works. Measured: from
    /// 11 / 20 / 25 m/s done at 2.66 / 3.96 / 4.50 s, 2.9 / 21.8 / 34.1 m
    /// from the start, peak deviation ≤ 0.48 m.
    #[test]
    fn works_from_other_cruise_speeds() {
        for v in [11.0, 20.0, 25.0] {
            let mut c = Case::new(0.0, 0.0);
            c.airspeed = v;
            c.hold_s = 5.0;
            let o = fly(&c);
            assert!(o.done_at.is_some_and(|t| t <= 15.0), "{v}: {o:#?}");
            assert!(o.alt_dev < 1.0 && o.hold_dev < 1.0, "{v}: {o:#?}");
            assert!(o.brake_at.is_some_and(|t| t < 10.0), "{v}: {o:#?}");
        }
    }

    /// Slow actuators: 50 ms servo and motor lags, tilt servos limited to
    /// 3 rad/s, 0.3 s reversal gap. The 120°/s pitch-over keeps the servos
    /// off their rate limit for long (at 240°/s this case limit-cycles in
    /// pitch and loses 12 m). Measured: 1.14 m peak deviation, done at
    /// 3.74 s, VTOL hold within 0.004 m.
    #[test]
    fn tolerates_slow_servos_and_motors() {
        let mut c = Case::new(0.3, 0.0);
        c.af.servo_tau_s = 0.05;
        c.af.motor_tau_s = 0.05;
        c.af.servo_rate_rad_s = 3.0;
        let o = fly(&c);
        assert_targets(&o);
        assert!(o.alt_dev < 2.0, "{o:#?}");
    }

    #[test]
    fn params_round_trip_validate_and_reject_unknown_keys() {
        let p = crate::params::test_support::assert_table_round_trips::<BackTransitionParams>();
        let partial: BackTransitionParams =
            toml::from_str("decelerate_pull_throttle = 0.0\nmax_tilt_deg = 12.0").unwrap();
        assert_eq!(partial.decelerate_pull_throttle, 0.0);
        assert_eq!(partial.max_tilt_deg, 12.0);
        assert_eq!(partial.hold_s, p.hold_s);
        for bad in [
            BackTransitionParams {
                decelerate_pull_throttle: 1.5,
                ..Default::default()
            },
            BackTransitionParams {
                brake_at_stall_ratio: 1.0,
                ..Default::default()
            },
            BackTransitionParams {
                min_pull_throttle: 0.99,
                ..Default::default()
            },
            BackTransitionParams {
                hold_s: f64::NAN,
                ..Default::default()
            },
        ] {
            assert!(bad.check("back_transition").is_err(), "{bad:?}");
        }
    }
}
