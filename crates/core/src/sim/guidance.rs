//! Phase guidance as a value: from the phase being flown and what the
//! aircraft is seen doing ([`GuidanceView`]), the references of the next
//! control step, the waypoint reached and whether the phase ends
//! ([`GuidanceStep`]). The simulation applies the step (reports, events,
//! phase changes); guidance itself touches no plant and no report, so it
//! is tested here on synthetic views.

use crate::autopilot::Refs;
use crate::control::shaping::Dwell;
use crate::frames::wrap_pi;
use crate::mission::{Phase, PlannedPhase, Waypoint};
use crate::telemetry::EventKind;
use nalgebra::Vector3;

/// Acceleration of the VTOL moving reference along a leg (m/s²).
pub const VTOL_ACCEL_M_S2: f64 = 0.5;

/// Default time limit of a transition phase (s): the paper's recipe can end
/// in a stable deep stall that never levels out.
pub const TRANSITION_TIMEOUT_S: f64 = 30.0;

/// Fixed-wing leg following: aim this far (m) ahead along the leg line.
const LOOKAHEAD_M: f64 = 50.0;

/// What guidance sees at one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceView {
    /// The references held now (guidance returns them updated).
    pub refs: Refs,
    /// Estimated position and velocity (m, m/s, NED) and ground contact.
    pub p_ned: Vector3<f64>,
    /// Estimated velocity (m/s, NED).
    pub v_ned: Vector3<f64>,
    /// Estimated ground contact.
    pub on_ground: bool,
    /// A wing-borne controller flies (transition, fixed wing, back-transition).
    pub wing_borne: bool,
    /// The landing controller flies: it, not guidance, ends a land phase.
    pub landing: bool,
    /// Index of the phase flown, when it started (s) and the control
    /// period (s).
    pub phase_index: usize,
    /// When the phase started (s).
    pub phase_start_s: f64,
    /// Control period (s).
    pub ts: f64,
}

/// How a phase ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseEnd {
    /// Done: fly the next phase.
    Next,
    /// The phase's own `timeout_s` passed (s): the flight ends.
    TimedOut(f64),
    /// A (back-)transition did not finish within the default limit (s).
    Failed(f64),
}

/// Where the aircraft is on the current waypoint leg (for the report).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegProgress {
    /// Index of the waypoint flown to, in its phase.
    pub index: usize,
    /// Distance to it now (m).
    pub distance_m: f64,
    /// Fixed wing: bearing of the leg line (rad), for the turn timing.
    pub leg_bearing: Option<f64>,
}

/// One guidance step.
#[derive(Debug, Clone, PartialEq)]
pub struct GuidanceStep {
    /// The references for this step.
    pub refs: Refs,
    /// Events to report (waypoints reached).
    pub events: Vec<EventKind>,
    /// The waypoint leg's progress, when a leg is flown.
    pub progress: Option<LegProgress>,
    /// The waypoint reached this step (index in the phase).
    pub reached: Option<usize>,
    /// The take-off is complete (the mode changes to VTOL).
    pub airborne: bool,
    /// The phase ends this step, and how.
    pub next_phase: Option<PhaseEnd>,
}

impl GuidanceStep {
    fn hold(refs: Refs) -> Self {
        Self {
            refs,
            events: Vec::new(),
            progress: None,
            reached: None,
            airborne: false,
            next_phase: None,
        }
    }
}

/// Guidance memory of the phase being flown.
#[derive(Debug, Clone, Default)]
pub struct Guidance {
    /// Moving reference (m, NED).
    pub carrot: Vector3<f64>,
    /// Index of the waypoint flown to.
    pub waypoint: usize,
    /// Time inside the waypoint's acceptance radius.
    pub inside: Dwell,
    /// Closest approach to the waypoint so far (m).
    pub closest: f64,
    /// Heading held (rad).
    pub heading: f64,
    /// Speed of the moving reference (m/s).
    pub carrot_speed: f64,
    /// The phase weathervanes (wind laws) where it sets no heading: a
    /// waypoint's `heading_deg` wins on its leg.
    pub weathervane: bool,
    /// Start of the fixed-wing leg being flown (m, NED).
    pub leg_start: Vector3<f64>,
}

impl Guidance {
    /// Memory for a new phase: the moving reference starts at `carrot`,
    /// the leg at `pos`; the hover heading carries over.
    pub fn for_phase(carrot: Vector3<f64>, pos: Vector3<f64>, heading: f64) -> Self {
        Self {
            carrot,
            waypoint: 0,
            inside: Dwell::default(),
            closest: f64::INFINITY,
            heading,
            carrot_speed: 0.0,
            weathervane: false,
            leg_start: pos,
        }
    }

    /// One step of phase `p` at time `t` (s).
    pub fn update(&mut self, p: &PlannedPhase, view: &GuidanceView, t: f64) -> GuidanceStep {
        let tp = t - view.phase_start_s;
        let mut step = GuidanceStep::hold(view.refs);
        if let Some(limit) = p.timeout_s {
            if tp > limit {
                step.next_phase = Some(PhaseEnd::TimedOut(limit));
                return step;
            }
        }
        let pos = view.p_ned;
        let refs = &mut step.refs;
        refs.vtol.vz_ff = 0.0;
        refs.vtol.v_ff_ned = Vector3::zeros();
        match &p.phase {
            Phase::Takeoff {
                altitude_m,
                climb_rate_m_s,
            } => {
                let target = -altitude_m;
                let start = self.carrot.z;
                let z_ref = (start - climb_rate_m_s * tp).max(target);
                refs.vtol.p_ned = Vector3::new(self.carrot.x, self.carrot.y, z_ref);
                if z_ref > target {
                    refs.vtol.vz_ff = -climb_rate_m_s;
                }
                refs.vtol.heading = self.heading;
                if z_ref <= target && (pos.z - target).abs() < 0.3 && view.v_ned.z.abs() < 0.3 {
                    step.airborne = true;
                    step.next_phase = Some(PhaseEnd::Next);
                }
            }
            Phase::Setpoints { duration_s, steps } => {
                for s in steps.iter().filter(|s| s.t_s <= tp + 1e-9) {
                    if let Some(pn) = s.position_ned {
                        refs.vtol.p_ned = Vector3::from(pn);
                    }
                    if let Some(h) = s.heading_deg {
                        refs.vtol.heading = h.to_radians();
                    }
                    // Fixed-wing setpoints (the mission check allows them
                    // only after a transition or a level start).
                    if let Some(a) = s.altitude_m {
                        refs.fw.altitude_m = a;
                    }
                    if let Some(v) = s.airspeed_m_s {
                        refs.fw.airspeed_m_s = v;
                    }
                    if let Some(b) = s.bearing_deg {
                        refs.fw.bearing_rad = wrap_pi(b.to_radians());
                    }
                }
                if view.wing_borne {
                    // Show a point 200 m ahead along the bearing as the target.
                    let b = refs.fw.bearing_rad;
                    refs.vtol.p_ned = pos + Vector3::new(b.cos(), b.sin(), 0.0) * 200.0;
                }
                if tp >= duration_s - 1e-9 {
                    step.next_phase = Some(PhaseEnd::Next);
                }
            }
            Phase::Vtol {
                waypoints,
                speed_m_s,
            } => self.fly_waypoints(&mut step, view, t, waypoints, *speed_m_s),
            Phase::Land { climb_rate_m_s } => {
                refs.vtol.vz_ff = *climb_rate_m_s;
                let z_ref = (self.carrot.z + climb_rate_m_s * tp).min(1.0);
                refs.vtol.p_ned = Vector3::new(self.carrot.x, self.carrot.y, z_ref);
                // Begun on the ground: nothing to land.
                if view.on_ground && !view.landing {
                    step.next_phase = Some(PhaseEnd::Next);
                }
            }
            Phase::Transition { .. } | Phase::BackTransition => {
                let limit = p.timeout_s.unwrap_or(TRANSITION_TIMEOUT_S);
                if tp > limit {
                    step.next_phase = Some(PhaseEnd::Failed(limit));
                }
            }
            Phase::FixedWing {
                waypoints,
                airspeed_m_s,
            } => self.fly_fixed_wing(&mut step, view, waypoints, *airspeed_m_s),
        }
        step
    }

    /// VTOL legs: a moving reference with a trapezoidal speed profile
    /// (accelerate at VTOL_ACCEL, brake to arrive at rest, so the
    /// references stay smooth); a waypoint is reached once the aircraft
    /// has stayed within its radius for its hold time.
    fn fly_waypoints(
        &mut self,
        step: &mut GuidanceStep,
        view: &GuidanceView,
        t: f64,
        waypoints: &[Waypoint],
        speed: f64,
    ) {
        let Some(w) = waypoints.get(self.waypoint).copied() else {
            step.next_phase = Some(PhaseEnd::Next);
            return;
        };
        let refs = &mut step.refs.vtol;
        let to_go = w.p_ned - self.carrot;
        let dist = to_go.norm();
        let v = (self.carrot_speed + VTOL_ACCEL_M_S2 * view.ts)
            .min(speed)
            .min((2.0 * VTOL_ACCEL_M_S2 * dist).sqrt());
        let stepv = v * view.ts;
        if dist <= stepv.max(1e-9) {
            self.carrot = w.p_ned;
            self.carrot_speed = 0.0;
        } else {
            let dir = to_go / dist;
            self.carrot += dir * stepv;
            self.carrot_speed = v;
            refs.v_ff_ned = dir * v;
            refs.vz_ff = dir.z * v;
        }
        refs.p_ned = self.carrot;
        if let Some(h) = w.heading {
            refs.heading = h;
            self.heading = h;
        }
        refs.weathervane = self.weathervane && w.heading.is_none();
        let d = (view.p_ned - w.p_ned).norm();
        self.closest = self.closest.min(d);
        let idx = self.waypoint;
        step.progress = Some(LegProgress {
            index: idx,
            distance_m: d,
            leg_bearing: None,
        });
        let inside = d <= w.acceptance_radius_m && self.carrot == w.p_ned;
        if self.inside.held(inside, t, w.hold_s) {
            self.inside.reset();
            self.reach(step, view, idx, waypoints.len());
        }
    }

    /// Fixed-wing legs: follow the leg line, aiming at a point L ahead of
    /// the projection on it (L1-like), which converges onto the leg
    /// instead of crabbing; a waypoint is reached within its radius.
    fn fly_fixed_wing(
        &mut self,
        step: &mut GuidanceStep,
        view: &GuidanceView,
        waypoints: &[Waypoint],
        airspeed: f64,
    ) {
        let Some(w) = waypoints.get(self.waypoint).copied() else {
            step.next_phase = Some(PhaseEnd::Next);
            return;
        };
        let pos = view.p_ned;
        let leg = (w.p_ned - self.leg_start).xy();
        let target = if leg.norm() < 1.0 || (w.p_ned - pos).xy().norm() < LOOKAHEAD_M {
            w.p_ned.xy()
        } else {
            let dir = leg.normalize();
            let along = (pos - self.leg_start).xy().dot(&dir);
            let ahead = (along + LOOKAHEAD_M).min(leg.norm());
            self.leg_start.xy() + dir * ahead
        };
        let to = target - pos.xy();
        let leg_bearing = if leg.norm() > 1.0 {
            leg.y.atan2(leg.x)
        } else {
            to.y.atan2(to.x)
        };
        let refs = &mut step.refs;
        refs.fw.bearing_rad = to.y.atan2(to.x);
        refs.fw.altitude_m = -w.p_ned.z;
        refs.fw.airspeed_m_s = w.airspeed_m_s.unwrap_or(airspeed);
        refs.vtol.p_ned = w.p_ned;
        let d = (pos - w.p_ned).norm();
        self.closest = self.closest.min(d);
        let idx = self.waypoint;
        step.progress = Some(LegProgress {
            index: idx,
            distance_m: d,
            leg_bearing: Some(leg_bearing),
        });
        if d <= w.acceptance_radius_m {
            self.leg_start = w.p_ned;
            self.reach(step, view, idx, waypoints.len());
        }
    }

    /// Waypoint `idx` of `count` reached: report it and move on.
    fn reach(&mut self, step: &mut GuidanceStep, view: &GuidanceView, idx: usize, count: usize) {
        step.events.push(EventKind::WaypointReached {
            phase: view.phase_index,
            index: idx,
            miss_distance_m: self.closest,
        });
        step.reached = Some(idx);
        self.waypoint += 1;
        self.closest = f64::INFINITY;
        if self.waypoint >= count {
            step.next_phase = Some(PhaseEnd::Next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::PhaseKind;

    fn view(p_ned: Vector3<f64>, t0: f64) -> GuidanceView {
        GuidanceView {
            refs: Refs::default(),
            p_ned,
            v_ned: Vector3::zeros(),
            on_ground: false,
            wing_borne: false,
            landing: false,
            phase_index: 0,
            phase_start_s: t0,
            ts: 0.02,
        }
    }

    fn phase(phase: Phase, kind: PhaseKind) -> PlannedPhase {
        PlannedPhase {
            name: "test".into(),
            kind,
            phase,
            timeout_s: None,
            weathervane: None,
        }
    }

    fn waypoint(p: [f64; 3], radius: f64, hold_s: f64) -> Waypoint {
        Waypoint {
            p_ned: Vector3::from(p),
            acceptance_radius_m: radius,
            hold_s,
            heading: None,
            airspeed_m_s: None,
        }
    }

    /// A VTOL phase to `wp` at `speed_m_s`.
    fn vtol_to(wp: Waypoint, speed_m_s: f64) -> PlannedPhase {
        let vtol = Phase::Vtol {
            waypoints: vec![wp],
            speed_m_s,
        };
        phase(vtol, PhaseKind::Vtol)
    }

    /// A fixed-wing phase to `wp` at `airspeed_m_s`.
    fn fixed_wing_to(wp: Waypoint, airspeed_m_s: f64) -> PlannedPhase {
        let fw = Phase::FixedWing {
            waypoints: vec![wp],
            airspeed_m_s,
        };
        phase(fw, PhaseKind::FixedWing)
    }

    /// The VTOL reference follows the trapezoidal profile: it accelerates
    /// at 0.5 m/s², cruises at the leg speed and arrives at rest; the
    /// waypoint is reached after the hold, with the aircraft on the carrot.
    #[test]
    fn vtol_leg_reference_is_a_trapezoid_and_the_waypoint_needs_its_hold() {
        let start = Vector3::new(0.0, 0.0, -10.0);
        let p = vtol_to(waypoint([20.0, 0.0, -10.0], 0.5, 1.0), 2.0);
        let mut g = Guidance::for_phase(start, start, 0.0);
        let (mut t, mut reached_at, mut top) = (0.0, None, 0.0f64);
        let mut prev_x = 0.0;
        for k in 0..2000 {
            t = k as f64 * 0.02;
            // A perfect follower: the aircraft is where the reference is.
            let s = g.update(&p, &view(g.carrot, 0.0), t);
            let v = (s.refs.vtol.p_ned.x - prev_x) / 0.02;
            assert!(v <= 2.0 + 1e-9, "speed {v} above the leg speed");
            top = top.max(v);
            prev_x = s.refs.vtol.p_ned.x;
            if s.reached.is_some() {
                reached_at = Some(t);
                assert_eq!(s.next_phase, Some(PhaseEnd::Next));
                break;
            }
        }
        // 20 m at 2 m/s with 4 s of ramps each way: 14 s, then the hold.
        let reached = reached_at.expect("waypoint reached");
        assert!((top - 2.0).abs() < 1e-9, "top speed {top}");
        assert!(
            (reached - 15.0).abs() < 0.1,
            "reached at {reached} s (t {t})"
        );
    }

    /// Off the carrot the waypoint is not reached; the miss distance is
    /// the closest approach.
    #[test]
    fn a_waypoint_is_not_reached_from_outside_its_radius() {
        let p = vtol_to(waypoint([0.0, 0.0, -10.0], 0.5, 0.0), 1.0);
        let here = Vector3::new(0.0, 0.0, -10.0);
        let mut g = Guidance::for_phase(here, here, 0.0);
        let s = g.update(&p, &view(Vector3::new(0.8, 0.0, -10.0), 0.0), 0.0);
        assert_eq!(s.reached, None);
        assert_eq!(s.progress.map(|l| l.distance_m), Some(0.8));
        let s = g.update(&p, &view(Vector3::new(0.3, 0.0, -10.0), 0.0), 0.02);
        assert_eq!(s.reached, Some(0));
        let EventKind::WaypointReached {
            miss_distance_m, ..
        } = s.events[0]
        else {
            panic!("no waypoint event: {:?}", s.events);
        };
        assert_eq!(miss_distance_m, 0.3);
    }

    /// Fixed wing: far from the waypoint and off the leg line the bearing
    /// aims at the point 50 m ahead on the line, so it converges onto it.
    #[test]
    fn fixed_wing_guidance_aims_ahead_on_the_leg_line() {
        let p = fixed_wing_to(waypoint([1000.0, 0.0, -200.0], 30.0, 0.0), 15.0);
        let mut g = Guidance::for_phase(Vector3::zeros(), Vector3::new(0.0, 0.0, -200.0), 0.0);
        // 50 m east of the line at 100 m along: aim at (150, 0).
        let s = g.update(&p, &view(Vector3::new(100.0, 50.0, -200.0), 0.0), 1.0);
        assert!((s.refs.fw.bearing_rad + std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert_eq!(s.refs.fw.altitude_m, 200.0);
        assert_eq!(s.refs.fw.airspeed_m_s, 15.0);
        assert_eq!(s.progress.and_then(|l| l.leg_bearing), Some(0.0));
        assert_eq!(s.reached, None);
    }

    /// Take-off climbs at its rate and ends at the altitude at rest; a
    /// phase timeout ends the flight whatever the phase.
    #[test]
    fn takeoff_ramps_and_a_timeout_ends_the_phase() {
        let p = phase(
            Phase::Takeoff {
                altitude_m: 10.0,
                climb_rate_m_s: 1.0,
            },
            PhaseKind::Takeoff,
        );
        let mut g = Guidance::for_phase(Vector3::zeros(), Vector3::zeros(), 0.3);
        let s = g.update(&p, &view(Vector3::zeros(), 0.0), 4.0);
        assert_eq!(s.refs.vtol.p_ned.z, -4.0);
        assert_eq!(s.refs.vtol.vz_ff, -1.0);
        assert_eq!(s.refs.vtol.heading, 0.3);
        assert_eq!(s.next_phase, None);
        let s = g.update(&p, &view(Vector3::new(0.0, 0.0, -9.9), 0.0), 12.0);
        assert!(s.airborne);
        assert_eq!(s.next_phase, Some(PhaseEnd::Next));
        let timed = PlannedPhase {
            timeout_s: Some(5.0),
            ..p
        };
        let s = g.update(&timed, &view(Vector3::zeros(), 0.0), 5.5);
        assert_eq!(s.next_phase, Some(PhaseEnd::TimedOut(5.0)));
    }
}
