//! The fixed-wing cascade (paper §4.2), designed for this airframe.
//!
//! Inner loops act on the quaternion attitude error in body axes
//! ([`attitude_error_body`]), which is regular everywhere — the paper's
//! transition hands over from nose-down hover, where 3-2-1 angles are
//! singular. Each axis has an ISA PID that outputs an angular-acceleration
//! demand (rad/s²); [`Allocator`] turns the three demands into u1..u3 by
//! inverting the rotors' moment map at the current throttle:
//!
//! - roll (body x) → mainly differential tilt u3,
//! - pitch (body y) → collective tilt u2 (the rotors are the elevator),
//! - yaw (body z) → differential throttle u1.
//!
//! Inverting the map is the throttle schedule: the tilt moments scale with
//! thrust (q̇/u2 = +12.1 rad/s² at the 15 m/s trim δ = 0.075, −61.3 in hover
//! at δ = −0.375), so the demand is divided by the effectiveness of the
//! moment. It also removes the strong roll coupling of differential throttle
//! (at cruise, ṗ/u1 ≈ −40 rad/s² against ṗ/u3 ≈ −7.6): u3 is solved after u1
//! so that the roll moment of u1 is cancelled.
//!
//! Signs (from `trim::linearise` at 15 m/s): +u2 pitches the nose up,
//! +u3 rolls left (ṗ < 0), +u1 yaws right (ṙ > 0) and rolls left. With the
//! allocation in between, every PID has a positive gain: a positive error
//! about a body axis asks for a positive acceleration about it.
//!
//! Outer loops: collective throttle u4 holds the airspeed (with a floor, so
//! the tilt authority never vanishes and the motors never reverse); altitude
//! → pitch reference, about a feed-forward α_trim (V_trim/V)²; course
//! (bearing) → roll reference. A flying wing has no fin, so the yaw
//! reference is the current yaw plus the sideslip: the yaw loop turns the
//! nose into the air-relative velocity and β → 0. A stall guard caps the
//! pitch reference at γ + 0.8 α_stall·cos φ.
//!
//! Attitude authority comes before airspeed (vskye-model.md §4: the tilt
//! moments scale with thrust, and cruise thrust is small). With the old
//! floor at the motor floor (δ 0.03), an airspeed-reference step down or a
//! descent cut the collective to 0.03: no differential throttle left (yaw),
//! 40 % of the cruise tilt authority, tilts flipping from limit to limit in
//! `allocate`, and a descending turn spiralled into the ground. Now:
//!
//! - the airspeed loop's floor is `FwDesignSpec::min_throttle` (0.045),
//!   above the motor floor, so u1 keeps ±0.015 (≈ ±2 rad/s² of yaw);
//! - [`Allocator::allocate_prioritised`] serves pitch, then roll, then yaw
//!   within the limits, and when the demand still does not fit the
//!   collective is raised to the lowest value at which it does (at most
//!   `max_boost_throttle`), then released toward the airspeed loop's value
//!   (`boost_release_s`); the airspeed integral does not wind down on the
//!   overspeed a boost causes, nor an attitude integral on a demand the
//!   rotors could not give;
//! - the roll reference follows a rate- and acceleration-limited reference
//!   model (a turn entry asks ≈ 3 rad/s², within the cruise authority of
//!   ≈ 8), and the roll and pitch references are kept within
//!   `max_tracking_error_rad` of the aircraft, so an upset is flown back
//!   along the reference slew instead of with a saturated demand;
//! - speed protection (airspeed loop in control): above the airspeed
//!   reference + `speed_margin_m_s` the descent the altitude loop may ask
//!   for shrinks to none over `speed_band_m_s` (with the throttle at its
//!   floor a descent only speeds the aircraft up), and below the reference
//!   − margin the climb likewise. With a held throttle (the paper's
//!   transition, the back-transition's brake) the references are flown as
//!   commanded.
//!
//! Gains: [`FixedWingGains::tuned`] designs them from the airframe at run
//! time (pole placement on the linearised level-flight models of
//! `trim`); see [`FixedWingGains::design`] for the method.

use crate::autopilot::{ControlLog, ControlStep, Controller, Refs};
use crate::control::allocator::SHORT_TOL;
use crate::control::shaping::{fraction, shape, slew};
use crate::control::PidGains;
use crate::control::{Allocation, Allocator, AttitudeLoops, AttitudePids, Estimate, Pid, Virtual};
use crate::frames::{attitude_error_body, quat_from_euler, wrap_pi, Euler};
use crate::params::Airframe;
use crate::trim::{level_trim, linearise, Linearisation, Output, TransferFunction, NX};
use nalgebra::{Complex, SVector, Vector3};
use serde::{Deserialize, Serialize};

mod design;

pub use design::{
    attitude_plants, speed_model, FixedWingGains, FwDesignError, FwDesignReport, FwDesignSpec,
};

// ---------------------------------------------------------------------------
// The controller

/// References of the fixed-wing cascade.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FwRefs {
    /// Altitude above the ground plane (m, = −z).
    pub altitude_m: f64,
    /// Airspeed to hold (m/s).
    pub airspeed_m_s: f64,
    /// Desired course over the ground (rad from north, clockwise).
    pub bearing_rad: f64,
}

/// What the cascade commanded, for logging and metrics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FwOutput {
    /// Virtual inputs for the mixer.
    pub u: Virtual,
    /// The attitude loops' references and demands.
    pub attitude: AttitudeLoops,
    /// Measured course (rad) and its error to the bearing (rad).
    pub course: f64,
    /// The course error to the bearing (rad).
    pub bearing_error: f64,
}

/// The fixed-wing controller with its loop memories.
#[derive(Debug, Clone)]
pub struct FixedWingController {
    gains: FixedWingGains,
    alloc: Allocator,
    /// Roll, pitch and yaw loops (body x, y, z).
    att: AttitudePids,
    airspeed: Pid,
    altitude: Pid,
    bearing: Pid,
    u_prev: Virtual,
    /// Roll reference of the reference model (value, rate) and the slewed
    /// pitch reference.
    roll_ref: Option<(f64, f64)>,
    pitch_ref: Option<f64>,
    /// When set, u4 is held at this value (the paper's transition).
    throttle_override: Option<f64>,
    /// Collective raised for attitude authority (0: none), decaying.
    boost: f64,
    /// Whether the last u4 was above the airspeed loop's (boosted).
    boosted: bool,
    /// Angular-acceleration demand the last allocation could not give
    /// (rad/s², signed): the attitude integrators do not wind on it.
    shortfall: Vector3<f64>,
    /// Sign of the altitude loop's output clipped by the speed protection.
    altitude_clipped: f64,
}

impl FixedWingController {
    /// `af` provides the rotor geometry the allocation inverts.
    pub fn new(af: &Airframe, gains: &FixedWingGains, ts: f64) -> Self {
        let mut c = Self {
            gains: gains.clone(),
            alloc: Allocator::new(af),
            att: AttitudePids::new([gains.roll, gains.pitch, gains.yaw], ts),
            airspeed: Pid::new(gains.airspeed, ts),
            altitude: Pid::new(gains.altitude, ts),
            bearing: Pid::new(gains.bearing, ts),
            u_prev: Virtual::default(),
            roll_ref: None,
            pitch_ref: None,
            throttle_override: None,
            boost: 0.0,
            boosted: false,
            shortfall: Vector3::zeros(),
            altitude_clipped: 0.0,
        };
        c.reset();
        c
    }

    /// The gains the loops fly with.
    pub fn gains(&self) -> &FixedWingGains {
        &self.gains
    }

    /// Clears every loop memory. Until the first update the allocation
    /// linearises about zero tilt at the trim throttle.
    pub fn reset(&mut self) {
        self.att.reset();
        for p in [&mut self.airspeed, &mut self.altitude, &mut self.bearing] {
            p.reset();
        }
        self.u_prev = Virtual {
            u4: self.gains.airspeed.offset,
            ..Virtual::default()
        };
        self.roll_ref = None;
        self.pitch_ref = None;
        self.boost = 0.0;
        self.boosted = false;
        self.shortfall = Vector3::zeros();
        self.altitude_clipped = 0.0;
    }

    /// Holds the collective throttle at `u4` (None: airspeed loop). Going
    /// back to the airspeed loop starts its integral at the held value, so
    /// the release is bumpless.
    pub fn set_throttle_override(&mut self, u4: Option<f64>) {
        if let (Some(held), None) = (self.throttle_override, u4) {
            self.airspeed.preload(held);
        }
        self.throttle_override = u4;
    }

    /// Bumpless hand-over: starts the loops as if `u` had been commanded in
    /// the measured condition: the throttle integral at `u.u4`, the pitch
    /// integral at the level-flight trim moment (what the wing needs once
    /// level; from a trimmed start it equals the moment of `u`), roll and
    /// yaw integrals at zero, the altitude integral so that the pitch
    /// reference starts at the measured pitch, and the reference slews at
    /// the measured attitude; the allocation linearises about `u`.
    pub fn preload(&mut self, u: &Virtual, m: &Estimate) {
        self.reset();
        self.airspeed.preload(u.u4);
        self.att.axes[1].preload(self.gains.trim_pitch_accel_rad_s2);
        let e = m.euler;
        let ff = self.pitch_feed_forward(m.airspeed_m_s);
        self.altitude
            .preload((e.pitch - ff).clamp(self.gains.altitude.min, self.gains.altitude.max));
        self.u_prev = *u;
        self.roll_ref = Some((e.roll, 0.0));
        self.pitch_ref = Some(e.pitch);
    }

    /// Airspeed → collective (its floor keeps some authority). While a
    /// boost holds the throttle above it, the loop does not wind down on
    /// the overspeed the boost causes; the boost decays toward it.
    fn speed_loop(&mut self, r: &FwRefs, m: &Estimate, g: &FixedWingGains, ts: f64) -> f64 {
        let speed_loop = self.throttle_override.is_none();
        let u4_speed = match self.throttle_override {
            Some(u4) => u4,
            None => {
                let freeze = self.boosted && m.airspeed_m_s > r.airspeed_m_s;
                self.airspeed
                    .update_holding(r.airspeed_m_s, m.airspeed_m_s, freeze)
            }
        };
        let release = (-ts / g.boost_release_s).exp();
        self.boost = if speed_loop && self.boost > u4_speed {
            u4_speed + (self.boost - u4_speed) * release
        } else {
            0.0
        };
        u4_speed
    }

    /// Altitude → pitch command about the α feed-forward. Speed
    /// protection: no descent while too fast, no climb while too slow
    /// (only when the airspeed loop flies: a held throttle, as in the
    /// paper's transition, is flown as commanded); then the stall guard.
    fn pitch_command(&mut self, r: &FwRefs, m: &Estimate, g: &FixedWingGains) -> f64 {
        let speed_loop = self.throttle_override.is_none();
        let e = m.euler;
        let ff = self.pitch_feed_forward(m.airspeed_m_s);
        let h = m.altitude_m();
        let alt_raw = self.altitude.update_holding(
            r.altitude_m,
            h,
            self.altitude_clipped * (r.altitude_m - h) > 0.0,
        );
        let (lo, hi) = if speed_loop {
            let band = g.speed_band_m_s;
            let over = m.airspeed_m_s - (r.airspeed_m_s + g.speed_margin_m_s);
            let under = (r.airspeed_m_s - g.speed_margin_m_s) - m.airspeed_m_s;
            (
                g.altitude.min * fraction(1.0 - over / band),
                g.altitude.max * fraction(1.0 - under / band),
            )
        } else {
            (g.altitude.min, g.altitude.max)
        };
        let alt_out = alt_raw.clamp(lo.min(hi), hi.max(lo));
        let clip = alt_raw - alt_out;
        self.altitude_clipped = if clip.abs() > 1e-12 {
            clip.signum()
        } else {
            0.0
        };
        let mut pitch_cmd = ff + alt_out;
        // Stall guard (only with a defined flow: α ≈ (θ − γ)/cos φ).
        if m.airspeed_m_s > g.sideslip_min_airspeed_m_s {
            let v_path = air_path_velocity(m);
            let speed = v_path.norm().max(1e-6);
            let gamma = (-v_path.z / speed).clamp(-1.0, 1.0).asin();
            pitch_cmd = pitch_cmd.min(gamma + g.alpha_guard_rad * e.roll.cos().max(0.0));
        }
        pitch_cmd
    }

    /// Allocation; attitude authority has priority over airspeed: if the
    /// demand does not fit at the airspeed loop's throttle, find the
    /// lowest one (up to the boost ceiling) at which it does.
    fn allocate(
        &mut self,
        accel: &Vector3<f64>,
        u4_speed: f64,
        speed_loop: bool,
        g: &FixedWingGains,
    ) -> (f64, Allocation) {
        let mut u4 = if speed_loop {
            u4_speed.max(self.boost)
        } else {
            u4_speed
        };
        let floor = g.motor_floor;
        let mut a = self
            .alloc
            .allocate_prioritised(accel, u4, &self.u_prev, floor);
        if speed_loop && !a.is_met() && u4 < g.max_boost_throttle {
            let top =
                self.alloc
                    .allocate_prioritised(accel, g.max_boost_throttle, &self.u_prev, floor);
            if top.is_met() {
                let (mut lo, mut hi, mut best) = (u4, g.max_boost_throttle, top);
                for _ in 0..6 {
                    let mid = 0.5 * (lo + hi);
                    let am = self
                        .alloc
                        .allocate_prioritised(accel, mid, &self.u_prev, floor);
                    if am.is_met() {
                        (hi, best) = (mid, am);
                    } else {
                        lo = mid;
                    }
                }
                (u4, a) = (hi, best);
            } else {
                (u4, a) = (g.max_boost_throttle, top);
            }
            self.boost = u4;
        }
        (u4, a)
    }

    /// Pitch feed-forward: the trim α scaled as lift ∝ V² α, capped below stall.
    fn pitch_feed_forward(&self, airspeed: f64) -> f64 {
        let g = &self.gains;
        let v = airspeed.max(0.5 * g.trim_airspeed_m_s);
        (g.trim_alpha_rad * (g.trim_airspeed_m_s / v).powi(2)).min(4.0 * g.trim_alpha_rad.abs())
    }
}

/// The velocity (m/s, NED) whose flight path the stall guard limits α
/// against: the air-relative one from the air data. In a vertical gust the
/// ground path is not the air path: capping the pitch at the ground path
/// in a downdraft (worse in a headwind, at low ground speed) pitched the
/// nose down after the sinking air into a dive. In still air (air and
/// ground velocities within 5 cm/s) the ground velocity, as before. On
/// sensors α is the synthetic, air-relative one wing-borne
/// (`estimator::flow`) and the sideslip the ground velocity's.
fn air_path_velocity(m: &Estimate) -> Vector3<f64> {
    let (sa, ca) = m.alpha_rad.sin_cos();
    let (sb, cb) = m.sideslip_rad.sin_cos();
    let v_air = m.q * (m.airspeed_m_s * Vector3::new(ca * cb, sb, sa * cb));
    if (v_air - m.v_ned).norm() > STILL_AIR_M_S {
        v_air
    } else {
        m.v_ned
    }
}

/// Air and ground velocity closer than this (m/s): still air.
const STILL_AIR_M_S: f64 = 0.05;

impl Controller for FixedWingController {
    /// A level start or a hand-over: the integrators preloaded
    /// ([`FixedWingController::preload`]).
    fn start(&mut self, u_now: &Virtual, m: &Estimate) {
        self.preload(u_now, m);
    }

    fn update(&mut self, refs: &Refs, m: &Estimate) -> ControlStep {
        let r = &refs.fw;
        let g = self.gains.clone();
        let q = m.q;
        let e = m.euler;
        let v_ned = m.v_ned;
        let ts = self.airspeed.ts;
        let speed_loop = self.throttle_override.is_none();

        let u4_speed = self.speed_loop(r, m, &g, ts);
        let pitch_cmd = self.pitch_command(r, m, &g);
        // The references restart from the aircraft when it is far from
        // them (an upset), then slew toward the commands.
        let lim = g.max_tracking_error_rad;
        let pitch_prev = self
            .pitch_ref
            .map(|p| e.pitch + (p - e.pitch).clamp(-lim, lim));
        let pitch_ref = slew(pitch_prev, pitch_cmd, g.pitch_ref_rate_rad_s * ts);
        self.pitch_ref = Some(pitch_ref);

        // Course → roll reference. At low ground speed the course is
        // undefined: use the yaw instead.
        let ground = v_ned.x.hypot(v_ned.y);
        let course = if ground > 1.0 {
            v_ned.y.atan2(v_ned.x)
        } else {
            e.yaw
        };
        let bearing_error = wrap_pi(r.bearing_rad - course);
        let roll_cmd = self.bearing.update(bearing_error, 0.0);
        let roll_prev = self
            .roll_ref
            .map(|(p, rate)| (e.roll + wrap_pi(p - e.roll).clamp(-lim, lim), rate));
        let shaped = shape(
            roll_prev,
            roll_cmd,
            g.ref_omega_rad_s,
            g.roll_ref_rate_rad_s,
            g.roll_ref_accel_rad_s2,
            ts,
        );
        self.roll_ref = Some(shaped);
        let roll_ref = shaped.0;

        // Yaw reference: into the air-relative velocity (ψ + β) once there
        // is enough airflow, the bearing before.
        let vmin = g.sideslip_min_airspeed_m_s;
        let w = ((m.airspeed_m_s - vmin) / vmin.max(1e-6)).clamp(0.0, 1.0);
        let yaw_ref = e.yaw + w * m.sideslip_rad + (1.0 - w) * wrap_pi(r.bearing_rad - e.yaw);

        let q_ref = quat_from_euler(Euler {
            roll: roll_ref,
            pitch: pitch_ref,
            yaw: yaw_ref,
        });
        let err = attitude_error_body(&q, &q_ref);
        // An integrator does not wind while its axis is short of authority
        // in the direction it would wind.
        let short = self
            .shortfall
            .map(|x| if x.abs() > SHORT_TOL { x } else { 0.0 });
        let hold = [0, 1, 2].map(|i| short[i] * err[i] > 0.0);
        let accel = self.att.update(&err, hold);

        let (u4, a) = self.allocate(&accel, u4_speed, speed_loop, &g);
        self.boosted = u4 > u4_speed + 1e-9;
        self.shortfall = a.shortfall;
        let u = a.u;
        self.u_prev = u;
        let out = FwOutput {
            u,
            attitude: AttitudeLoops {
                roll_ref,
                pitch_ref,
                yaw_ref: wrap_pi(yaw_ref),
                attitude_error: err,
                accel_demand: accel,
            },
            course,
            bearing_error,
        };
        ControlStep::new(out.u, false, ControlLog::FixedWing(out))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    /// Physics step and control period of the closed-loop tests here and
    /// in the transitions' (the flight tests are in tests/fixed_wing_loops.rs):
    /// 1 ms RK4, control at 50 Hz, actuators held in between.
    pub(crate) const DT: f64 = 0.001;
    pub(crate) const SUBSTEPS: usize = 20;
    pub(crate) const PERIOD_S: f64 = DT * SUBSTEPS as f64;

    /// The control periods in `duration_s`.
    pub(crate) fn periods(duration_s: f64) -> usize {
        (duration_s / PERIOD_S).round() as usize
    }

    /// Flies one control period of `plant` with `u` mixed and held; the
    /// flight must not end (a non-finite state or a crash) at `t` (s).
    pub(crate) fn fly_period(
        plant: &mut crate::dynamics::Plant,
        u: &crate::control::Virtual,
        t: f64,
    ) {
        let cmd = crate::control::mix(u);
        for _ in 0..SUBSTEPS {
            plant.step(&cmd, DT);
        }
        assert!(
            plant.state.is_finite() && !plant.crashed,
            "flight ended at t = {t}"
        );
    }
}
