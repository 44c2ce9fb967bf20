//! Landing: the descent and the touch-down as one controller.
//!
//! The [`LandingController`] takes over the VTOL cascade when a landing
//! starts (a `land` phase, or the `land` command) — the cascade itself,
//! with every loop memory, so the hand-over is bumpless by construction —
//! and flies the descending reference guidance gives (`climb_rate_m_s`
//! down, the reference going on to 1 m below the ground so the aircraft
//! keeps pressing down). It reads the [`Estimate`] only, never the
//! plant, and owns the touch-down:
//!
//! - **Collective limit near the ground.** Within `near_ground_m` of the
//!   ground (estimated height), the collective may not lift more than the
//!   weight: the two rotors' thrust along their axes (tilted by λ, in the
//!   estimated attitude, credited `tilt_margin_deg` less tilt — an
//!   attitude estimate off by that much cannot let them lift more than
//!   the weight)
//!   has an upward share of at most m g. The descent then is no longer
//!   slowed, so the aircraft touches down at about the descent rate, and
//!   the rotors cannot lift it off again once the ground holds it. The
//!   limit yields while the estimate sinks faster than the reference's
//!   descent rate by more than `sink_excess_m_s` (a gust pushing down is
//!   still arrested). Without the limit a flight on sensors touched down
//!   while the collective, with the estimate's noise, lifted a little more
//!   than the weight, and hopped (`missions/paper-sensors.toml`, seeds 1, 3
//!   and 4: touch-down, lift-off in the same control period, touch-down
//!   again).
//! - **Land detector**, on the estimate: *landed* once
//!   - the estimate's contact switch (`Estimate::on_ground`: weight on
//!     the feet) reads contact, when `contact_switch` (the default); or
//!   - at rest near the ground: estimated height ≤ `near_ground_m`,
//!     |estimated vertical speed| ≤ `max_vertical_speed_m_s` and the
//!     collective's lift ≤ `max_collective_ratio` × the hover throttle (on
//!     the ground the vertical-speed loop, still asked to descend, winds
//!     the thrust down), all held for `hold_s` (a [`Dwell`]).
//!
//!   Then `done`: the simulation cuts the motors, sets `Mode::Ground` and
//!   reports "landed" with the reason ([`LandReason`]), and the phase (or
//!   the command) is complete.
//! - **Final descent on the rangefinder** (with the wind laws, on a
//!   rangefinder reading, i.e. a height known to centimetres): the
//!   weathervane holds the heading side-in down to
//!   `ranged_weathervane_min_height_m` (0.15 m) instead of the wind laws'
//!   `weathervane_min_height_m` (1 m, chosen for a baro height that can be
//!   1 m off), and below `final_height_m` (0.5 m) the descent goes on at
//!   `final_descent_m_s` (1 m/s) when the phase's is slower.
//!
//! Decisions:
//!
//! - The contact switch lands at once because the calm-air missions must
//!   fly bit-identically: they completed one control step after the
//!   plant's contact, motors cut, and do so still. The kinematic criteria
//!   with their dwell are for an airframe without a switch
//!   (`contact_switch = false`); `tests/sensors_flight.rs` flies the paper
//!   mission on sensors that way.
//! - Near the ground is judged on the estimated height
//!   (`Estimate::height_m`): the downward rangefinder's while it has a
//!   valid reading (centimetres), else the navigation altitude, whose
//!   error on sensors is the barometer's drift (≈ 0.5 m σ; the seeds of
//!   `paper-sensors`, flown without the rangefinder, touch down with the
//!   estimate between −0.14 and +1.31 m): `near_ground_m` is 2 m, 4 σ of
//!   that fallback. In the calm-air missions the
//!   steady descent needs less than the weight (the descent's drag helps),
//!   so the limit never acts there (|u4| ≤ 0.9998 × hover within 2 m).
//! - In turbulence (`missions/windy-cycle.toml`, 8 m/s, 6 seeds × 8
//!   directions) the limit alone made touch-downs harder (worst 1.6 m/s
//!   against 1.26 m/s without it): hence the yield to a fast sink (worst
//!   1.05 m/s). A gust can still lift the broadside wing off after the
//!   contact there — the aerodynamics, not the rotors (left as it was).
//! - The limit acts on the collective after the cascade; the cascade's
//!   vertical-speed integrator does not see it. It is a ceiling on lift that
//!   only matters for the last metres, where a wound-up integrator is
//!   unwound by the contact (the loop then asks to descend).
//! - Why the final descent (issue 20, the windy cycle on RTK, 8 m/s from
//!   8 directions, light turbulence): the misses came from the last metre.
//!   Below 1 m the heading was held where the weathervane left it, the
//!   gusts turned the wind off the wing's edge (edge-on is a knife edge in
//!   this model: a degree of yaw is newtons of side force) and the lean cap
//!   (20° below 0.5 m) then let the aircraft drift downwind at 2-3 m/s
//!   (2.2 m in the last 1.5 s). Weathervaning on to 0.15 m and 1 m/s over
//!   the last 0.5 m took the worst of 16 from 2.19 to 1.41 m (seeds 1-8:
//!   1.41 m), touch-downs ≤ 1.2 m/s. Tried and not kept: waiting at 1 m
//!   until the estimate is over the pad (6 of 16 tipped over in moderate
//!   turbulence: a gust in the wait leaned the aircraft 58°, past the
//!   rangefinder's cone); a lean cap following the observer's wind lean
//!   (per axis, up to 25-30°: tip-overs at 35-37°).
//! - [`LandingLog`] logs as [`Flying::Vtol`](crate::telemetry::Flying):
//!   the VTOL cascade flies the descent, and recordings and plots gate
//!   the VTOL loops on it, as before landings were a controller of their
//!   own.

use crate::autopilot::vtol::{VtolController, VtolOutput, VtolRefs};
use crate::autopilot::{ControlLog, ControlStep, Controller, Refs};
use crate::control::shaping::Dwell;
use crate::control::{mix, Estimate};
use crate::params::Airframe;
use crate::problem::{Problems, Validate};
use crate::rotors::rotor_axis_body;
use serde::{Deserialize, Serialize};

/// Parameters of the landing (`[controller.landing]`); the descent rate
/// is the `land` phase's `climb_rate_m_s` (default
/// [`LAND_RATE_M_S`](crate::mission::LAND_RATE_M_S)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LandingParams {
    /// Estimated height (m) at or below which the aircraft is near the
    /// ground: the collective limit acts and the detector may fire.
    pub near_ground_m: f64,
    /// Of the estimated tilt of the thrust axis, this much (deg) is not
    /// credited to the collective limit: an attitude estimate tilted more
    /// than the aircraft would otherwise let the rotors lift the weight.
    pub tilt_margin_deg: f64,
    /// The limit yields while the estimated sink is faster than the
    /// reference's descent rate by more than this (m/s): a gust pushing
    /// the aircraft down is still arrested.
    pub sink_excess_m_s: f64,
    /// Detector: |estimated vertical speed| at most this (m/s).
    pub max_vertical_speed_m_s: f64,
    /// Detector: the collective's lift |u4| · cos(tilt) at most this ×
    /// the hover throttle.
    pub max_collective_ratio: f64,
    /// Detector: the three held this long (s).
    pub hold_s: f64,
    /// The estimate's contact switch (weight on the feet) lands at once.
    pub contact_switch: bool,
    /// With the wind laws, on a rangefinder reading, the weathervane keeps
    /// the heading side-in down to this height (m) instead of the wind
    /// laws' `weathervane_min_height_m` (module doc).
    pub ranged_weathervane_min_height_m: f64,
    /// With the wind laws, on a rangefinder reading at or below this
    /// height (m), the descent goes on at `final_descent_m_s` (module doc).
    pub final_height_m: f64,
    /// The final descent's rate (m/s), when faster than the phase's.
    pub final_descent_m_s: f64,
}

impl Default for LandingParams {
    fn default() -> Self {
        Self {
            near_ground_m: 2.0,
            tilt_margin_deg: 2.0,
            sink_excess_m_s: 0.3,
            max_vertical_speed_m_s: 0.3,
            max_collective_ratio: 0.5,
            hold_s: 0.5,
            contact_switch: true,
            ranged_weathervane_min_height_m: 0.15,
            final_height_m: 0.5,
            final_descent_m_s: 1.0,
        }
    }
}

impl Validate for LandingParams {
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self;
            positive[near_ground_m, sink_excess_m_s, max_vertical_speed_m_s, max_collective_ratio,
                final_descent_m_s],
            non_negative[tilt_margin_deg, hold_s, ranged_weathervane_min_height_m, final_height_m],
        );
        crate::require!(
            out,
            path,
            self.max_collective_ratio,
            |v| v < 1.0,
            "must be < 1 (a hover is not a landing), got {v}"
        );
    }
}

/// Why the detector says landed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LandReason {
    /// The contact switch reads weight on the feet.
    ContactSwitch,
    /// At rest near the ground for `hold_s`: the estimate when it fired.
    AtRest {
        /// The dwell held (s).
        hold_s: f64,
        /// Height above the ground (m).
        height_m: f64,
        /// Vertical speed (m/s, down positive).
        vertical_speed_m_s: f64,
        /// Lift over weight of the collective.
        collective_ratio: f64,
    },
}

impl std::fmt::Display for LandReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LandReason::ContactSwitch => write!(f, "weight on the feet (contact switch)"),
            LandReason::AtRest {
                hold_s,
                height_m,
                vertical_speed_m_s,
                collective_ratio,
            } => write!(
                f,
                "at rest near the ground for {hold_s} s (estimated height {height_m:.2} m, \
                 vertical speed {vertical_speed_m_s:.2} m/s, collective {:.2} × hover)",
                // Reverse thrust pushes down: no lift, shown as 0.
                collective_ratio.max(0.0) + 0.0
            ),
        }
    }
}

/// What the landing did at one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingLog {
    /// The cascade's step (its `u` before the collective limit).
    pub vtol: VtolOutput,
    /// Within `near_ground_m` of the ground (estimated).
    pub near_ground: bool,
    /// The collective limit held the lift to the weight this step.
    pub collective_limited: bool,
    /// The collective's lift |u4| · cos(tilt) over the hover throttle.
    pub collective_ratio: f64,
    /// Landed (this step or before), and why.
    pub landed: Option<LandReason>,
}

/// The landing controller: the VTOL cascade taken over, the collective
/// limit and the land detector (module doc).
#[derive(Debug, Clone)]
pub struct LandingController {
    cascade: VtolController,
    params: LandingParams,
    hover_throttle: f64,
    ts: f64,
    /// Control steps flown (the detector's clock).
    steps: u64,
    at_rest: Dwell,
    landed: Option<LandReason>,
    /// The wind laws' own weathervane floor (m), restored on a reading
    /// lost and at the hand-back; `None` without the wind laws.
    vane_floor_m: Option<f64>,
}

impl LandingController {
    /// Takes over `cascade` (the VTOL controller flying now, with its loop
    /// memories) for a landing of airframe `af` at control period `ts`.
    pub fn take_over(cascade: VtolController, p: &LandingParams, af: &Airframe, ts: f64) -> Self {
        Self {
            vane_floor_m: cascade.wind().map(|w| w.params.weathervane_min_height_m),
            cascade,
            params: p.clone(),
            hover_throttle: af.hover_throttle(),
            ts,
            steps: 0,
            at_rest: Dwell::default(),
            landed: None,
        }
    }

    /// The cascade, to hand back when the landing ends.
    pub fn into_cascade(mut self) -> VtolController {
        if let (Some(w), Some(floor)) = (self.cascade.wind_mut(), self.vane_floor_m) {
            w.params.weathervane_min_height_m = floor;
        }
        self.cascade
    }

    /// With the wind laws on a rangefinder reading: the weathervane down to
    /// `ranged_weathervane_min_height_m`, and the final approach (wait at
    /// `final_height_m` until over the pad, then `final_descent_m_s`), by
    /// changing the cascade's references `r`.
    fn final_approach(&mut self, r: &mut VtolRefs, est: &Estimate) {
        let p = &self.params;
        let (Some(w), Some(floor)) = (self.cascade.wind_mut(), self.vane_floor_m) else {
            return;
        };
        w.params.weathervane_min_height_m = if est.height_ranged {
            floor.min(p.ranged_weathervane_min_height_m)
        } else {
            floor
        };
        // The final descent: the vertical-speed reference is the rate
        // itself (no altitude error on top), the last decimetres flown fast.
        if est.height_ranged && est.height_m <= p.final_height_m && p.final_descent_m_s > r.vz_ff {
            r.vz_ff = p.final_descent_m_s;
            r.p_ned.z = est.p_ned.z;
        }
    }

    /// The cascade flying the descent (its wind laws' state).
    pub fn cascade(&self) -> &VtolController {
        &self.cascade
    }
}

impl Controller for LandingController {
    /// One control step on the cascade's references `r`: the virtual
    /// inputs (collective limited near the ground), landed or not, and
    /// the log.
    fn update(&mut self, refs: &Refs, est: &Estimate) -> ControlStep {
        let mut refs = *refs;
        self.final_approach(&mut refs.vtol, est);
        let p = &self.params;
        let r = &refs.vtol;
        let ControlLog::Vtol(out) = self.cascade.update(&refs, est).log else {
            unreachable!("the VTOL cascade logs VTOL steps")
        };
        let mut u = out.u;
        let height = est.height_m;
        let near_ground = height <= p.near_ground_m;
        // Each rotor's axis, tilted by its λ, in the estimated attitude:
        // its upward share, credited `tilt_margin_deg` less tilt.
        let a = mix(&u);
        let margin = p.tilt_margin_deg.to_radians();
        let up = |lambda: f64| {
            let c = (est.q * rotor_axis_body(lambda)).z.clamp(-1.0, 1.0);
            (c.acos() - margin).max(0.0).cos()
        };
        let (cr, cl) = (up(a.lambda_r), up(a.lambda_l));
        // Lift over weight: thrust k δ along the axis, δ < 0 lifting; the
        // weight is 2 k × the hover throttle.
        let h = self.hover_throttle;
        let lift = |u4: f64| -((u4 - u.u1) * cr + (u4 + u.u1) * cl) / (2.0 * h);
        let mut collective_ratio = lift(u.u4);
        let sinking_fast = est.v_ned.z > r.vz_ff + p.sink_excess_m_s;
        let collective_limited = near_ground && !sinking_fast && collective_ratio > 1.0;
        if collective_limited {
            u.u4 = (-2.0 * h + u.u1 * (cr - cl)) / (cr + cl);
            collective_ratio = lift(u.u4);
        }
        let at_rest = near_ground
            && est.v_ned.z.abs() <= p.max_vertical_speed_m_s
            && collective_ratio <= p.max_collective_ratio;
        let t = self.steps as f64 * self.ts;
        self.steps += 1;
        let rested = self.at_rest.held(at_rest, t, p.hold_s);
        if self.landed.is_none() {
            self.landed = if p.contact_switch && est.on_ground {
                Some(LandReason::ContactSwitch)
            } else if rested {
                Some(LandReason::AtRest {
                    hold_s: p.hold_s,
                    height_m: height,
                    vertical_speed_m_s: est.v_ned.z,
                    collective_ratio,
                })
            } else {
                None
            };
        }
        let log = LandingLog {
            vtol: out,
            near_ground,
            collective_limited,
            collective_ratio,
            landed: self.landed,
        };
        ControlStep::new(u, self.landed.is_some(), ControlLog::Landing(log))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aerodynamics::AeroState;
    use crate::autopilot::vtol::{VtolGains, VtolRefs};
    use crate::autopilot::wind_laws::WindParams;
    use crate::control::Virtual;
    use crate::dynamics::State;
    use crate::frames::q_nose_down;
    use nalgebra::Vector3;

    const TS: f64 = 0.02;

    /// A landing controller on the tuned cascade, no contact switch unless
    /// `switch`.
    fn controller(switch: bool) -> LandingController {
        let af = Airframe::default();
        let mut vtol = VtolController::new(&VtolGains::tuned(&af), TS);
        vtol.preload_collective(-af.hover_throttle());
        let p = LandingParams {
            contact_switch: switch,
            ..Default::default()
        };
        LandingController::take_over(vtol, &p, &af, TS)
    }

    /// The estimate of a nose-down aircraft at height `h` (m) moving down
    /// at `vz` (m/s), resting on the ground or not.
    fn estimate(h: f64, vz: f64, on_ground: bool) -> Estimate {
        let q = q_nose_down();
        let s = State {
            p_ned: Vector3::new(0.0, 0.0, -h),
            v_body: q.inverse_transform_vector(&Vector3::new(0.0, 0.0, vz)),
            q: *q.quaternion(),
            w_body: Vector3::zeros(),
        };
        Estimate::from_truth(&s, &AeroState::default(), on_ground)
    }

    /// `steps` control steps on a fixed estimate and reference: whether
    /// and when (step index) the controller said done.
    fn fly(
        c: &mut LandingController,
        r: &VtolRefs,
        e: &Estimate,
        steps: usize,
    ) -> Option<(usize, LandReason)> {
        (0..steps).find_map(|k| {
            let (_, done, log) = step(c, r, e);
            done.then(|| (k, log.landed.expect("done says why")))
        })
    }

    /// One step through the trait, as the supervisor flies it.
    fn step(c: &mut LandingController, r: &VtolRefs, e: &Estimate) -> (Virtual, bool, LandingLog) {
        let refs = Refs {
            vtol: *r,
            ..Default::default()
        };
        let s = c.update(&refs, e);
        let ControlLog::Landing(log) = s.log else {
            panic!("a landing logs a landing step")
        };
        (s.u, s.done, log)
    }

    fn hold_at(h: f64) -> VtolRefs {
        VtolRefs {
            p_ned: Vector3::new(0.0, 0.0, -h),
            ..Default::default()
        }
    }

    /// The land phase's reference: 0.8 m/s down, toward 1 m below ground.
    fn descending() -> VtolRefs {
        VtolRefs {
            p_ned: Vector3::new(0.0, 0.0, 1.0),
            vz_ff: 0.8,
            ..Default::default()
        }
    }

    #[test]
    fn hovering_at_1_m_is_not_landed() {
        let mut c = controller(false);
        // At rest near the ground, but the collective carries the weight.
        assert_eq!(
            fly(&mut c, &hold_at(1.0), &estimate(1.0, 0.0, false), 500),
            None
        );
        let (u, _, log) = step(&mut c, &hold_at(1.0), &estimate(1.0, 0.0, false));
        assert!(log.near_ground && !log.collective_limited);
        assert!((log.collective_ratio - 1.0).abs() < 0.01, "{log:?}");
        assert!((u.u4 + Airframe::default().hover_throttle()).abs() < 0.01);
    }

    #[test]
    fn descending_fast_near_the_ground_is_not_landed() {
        let mut c = controller(false);
        // 1.5 m/s down at 0.3 m.
        let e = estimate(0.3, 1.5, false);
        assert_eq!(fly(&mut c, &descending(), &e, 200), None);
        // Faster than the descent rate + 0.3 m/s: the sink is arrested,
        // lift above the weight allowed.
        let (_, done, log) = step(&mut c, &hold_at(0.3), &e);
        assert!(!done && !log.collective_limited, "{log:?}");
        assert!(log.collective_ratio > 1.0, "{log:?}");
    }

    #[test]
    fn near_the_ground_the_lift_is_held_to_the_weight() {
        let mut c = controller(false);
        // On the descent's reference at 0.3 m, sinking 0.25 m/s faster than
        // it: the loop asks for more lift than the weight.
        let r = VtolRefs {
            p_ned: Vector3::new(0.0, 0.0, -0.3),
            vz_ff: 0.8,
            ..Default::default()
        };
        let (u, done, log) = step(&mut c, &r, &estimate(0.3, 1.05, false));
        assert!(!done && log.collective_limited, "{log:?}");
        assert!(log.vtol.u.u4 < u.u4, "{log:?}");
        // Nose down, rotors near straight: |u4| is the hover throttle.
        assert!((log.collective_ratio - 1.0).abs() < 1e-12, "{log:?}");
        assert!((u.u4 + Airframe::default().hover_throttle()).abs() < 1e-3);
        // The same 2.1 m up: no limit.
        let mut c = controller(false);
        let r = VtolRefs {
            p_ned: Vector3::new(0.0, 0.0, -2.1),
            ..r
        };
        let (u, _, log) = step(&mut c, &r, &estimate(2.1, 1.05, false));
        assert!(!log.near_ground && !log.collective_limited && log.collective_ratio > 1.0);
        assert_eq!(u, log.vtol.u);
    }

    #[test]
    fn resting_on_the_ground_lands_after_the_dwell() {
        let mut c = controller(false);
        let e = estimate(0.0, 0.0, true);
        let (k, why) = fly(&mut c, &descending(), &e, 200).expect("landed");
        // The vertical-speed loop, asked to descend, winds the thrust down
        // below half the hover throttle at once; then the 0.5 s dwell.
        let held = (LandingParams::default().hold_s / TS).round() as usize;
        assert!((held..held + 5).contains(&k), "landed at step {k}");
        let LandReason::AtRest {
            collective_ratio,
            height_m,
            ..
        } = why
        else {
            panic!("{why:?}");
        };
        assert!(collective_ratio <= 0.5 && height_m == 0.0, "{why}");
        // Done stays done.
        assert!(step(&mut c, &descending(), &e).1);
    }

    #[test]
    fn the_contact_switch_lands_at_once() {
        let mut c = controller(true);
        let (_, done, log) = step(&mut c, &descending(), &estimate(0.0, 0.0, true));
        assert!(done);
        assert_eq!(log.landed, Some(LandReason::ContactSwitch));
        // In the air the switch reads nothing.
        let mut c = controller(true);
        assert_eq!(
            fly(&mut c, &hold_at(1.0), &estimate(1.0, 0.0, false), 100),
            None
        );
    }

    /// A landing controller on the tuned cascade with the wind laws.
    fn controller_in_wind() -> LandingController {
        let af = Airframe::default();
        let mut vtol =
            VtolController::new(&VtolGains::tuned(&af), TS).with_wind(&WindParams::default(), &af);
        vtol.preload_collective(-af.hover_throttle());
        let p = LandingParams {
            contact_switch: false,
            ..Default::default()
        };
        LandingController::take_over(vtol, &p, &af, TS)
    }

    /// `estimate(h, vz, false)` with the rangefinder's reading or without.
    fn ranged(h: f64, vz: f64, reading: bool) -> Estimate {
        Estimate {
            height_ranged: reading,
            ..estimate(h, vz, false)
        }
    }

    #[test]
    fn the_final_descent_flies_its_rate_on_a_rangefinder_reading_only() {
        let p = LandingParams::default();
        // The descent's reference 1.3 m below the aircraft at 0.3 m: the
        // altitude loop alone would ask 1.2 /s × 1.3 m + 0.8 m/s.
        let vz_ref =
            |c: &mut LandingController, e: &Estimate| step(c, &descending(), e).2.vtol.vz_ref;
        let by_phase = 1.2 * 1.3 + 0.8;
        let mut c = controller_in_wind();
        assert!((vz_ref(&mut c, &ranged(0.3, 0.8, true)) - p.final_descent_m_s).abs() < 1e-12);
        // Above `final_height_m`, on the navigation altitude, or without
        // the wind laws: the phase's descent.
        let mut c = controller_in_wind();
        let above = ranged(p.final_height_m + 0.2, 0.8, true);
        let by_phase_above = 1.2 * (1.2 + p.final_height_m) + 0.8;
        assert!((vz_ref(&mut c, &above) - by_phase_above).abs() < 1e-9);
        let mut c = controller_in_wind();
        assert!((vz_ref(&mut c, &ranged(0.3, 0.8, false)) - by_phase).abs() < 1e-9);
        let mut c = controller(false);
        assert!((vz_ref(&mut c, &ranged(0.3, 0.8, true)) - by_phase).abs() < 1e-9);
    }

    #[test]
    fn the_weathervane_floor_follows_the_reading_and_is_handed_back() {
        let floor =
            |c: &LandingController| c.cascade().wind().unwrap().params.weathervane_min_height_m;
        let own = WindParams::default().weathervane_min_height_m;
        let mut c = controller_in_wind();
        step(&mut c, &descending(), &ranged(3.0, 0.8, true));
        assert_eq!(
            floor(&c),
            LandingParams::default().ranged_weathervane_min_height_m
        );
        step(&mut c, &descending(), &ranged(3.0, 0.8, false));
        assert_eq!(floor(&c), own);
        step(&mut c, &descending(), &ranged(3.0, 0.8, true));
        let cascade = c.into_cascade();
        assert_eq!(cascade.wind().unwrap().params.weathervane_min_height_m, own);
    }

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        assert_eq!(LandingParams::default().check("landing"), Ok(()));
        let bad = LandingParams {
            max_collective_ratio: 1.2,
            ..Default::default()
        };
        assert_eq!(
            bad.check("landing").unwrap_err().path,
            "landing.max_collective_ratio"
        );
    }
}
