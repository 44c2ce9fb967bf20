//! Phase guidance: the moving reference of take-off, setpoint, VTOL-waypoint
//! and landing phases, fixed-wing waypoint legs, and the moves from one
//! phase to the next.

use super::*;
use crate::control::shaping::Dwell;

/// Guidance memory of the phase being flown.
#[derive(Debug, Clone, Default)]
pub(super) struct Guidance {
    /// Moving reference (m, NED).
    pub(super) carrot: Vector3<f64>,
    pub(super) waypoint: usize,
    pub(super) inside: Dwell,
    pub(super) closest: f64,
    pub(super) heading: f64,
    pub(super) carrot_speed: f64,
}

impl Simulation {
    /// Phase guidance: updates `self.refs` and moves through the phases.
    pub(super) fn guide(&mut self, t: f64, v_ned: &Vector3<f64>) {
        if self.landing {
            let tp = t - self.phase_start_s;
            let rate = 0.8;
            self.refs.vz_ff = rate;
            self.refs.p_ned.z = (self.guidance.carrot.z + rate * tp).min(1.0);
            if self.plant.on_ground {
                self.landing = false;
                self.outcome = Some(Outcome::Completed);
                self.emit(EventKind::Info {
                    message: "landed".into(),
                });
            }
            return;
        }
        if self.manual {
            self.refs.vz_ff = 0.0;
            self.refs.v_ff_ned = Vector3::zeros();
            return;
        }
        let phases = std::sync::Arc::clone(&self.phases);
        let Some(p) = phases.get(self.phase) else {
            return;
        };
        let tp = t - self.phase_start_s;
        if let Some(limit) = p.timeout_s {
            if tp > limit {
                self.emit(EventKind::Info {
                    message: format!("phase `{}` timed out after {limit} s", p.name),
                });
                self.close_phase(false);
                self.outcome = Some(Outcome::TimedOut);
                return;
            }
        }
        let pos = self.plant.state.p_ned;
        self.refs.vz_ff = 0.0;
        self.refs.v_ff_ned = Vector3::zeros();
        match &p.phase {
            Phase::Takeoff {
                altitude_m,
                climb_rate_m_s,
            } => {
                let target = -altitude_m;
                let start = self.guidance.carrot.z;
                let z_ref = (start - climb_rate_m_s * tp).max(target);
                self.refs.p_ned =
                    Vector3::new(self.guidance.carrot.x, self.guidance.carrot.y, z_ref);
                if z_ref > target {
                    self.refs.vz_ff = -climb_rate_m_s;
                }
                self.refs.heading = self.guidance.heading;
                if z_ref <= target && (pos.z - target).abs() < 0.3 && v_ned.z.abs() < 0.3 {
                    self.set_mode(Mode::Vtol, "take-off altitude reached");
                    self.start_phase(self.phase + 1);
                }
            }
            Phase::Setpoints { duration_s, steps } => {
                for s in steps.iter().filter(|s| s.t_s <= tp + 1e-9) {
                    if let Some(pn) = s.position_ned {
                        self.refs.p_ned = Vector3::from(pn);
                    }
                    if let Some(h) = s.heading_deg {
                        self.refs.heading = h.to_radians();
                    }
                    // Fixed-wing setpoints (the mission check allows them
                    // only after a transition or a level start).
                    if let Some(a) = s.altitude_m {
                        self.fw_refs.altitude_m = a;
                    }
                    if let Some(v) = s.airspeed_m_s {
                        self.fw_refs.airspeed_m_s = v;
                    }
                    if let Some(b) = s.bearing_deg {
                        self.fw_refs.bearing_rad = wrap_pi(b.to_radians());
                    }
                }
                if !matches!(self.active, Active::Vtol) {
                    // Show a point 200 m ahead along the bearing as the target.
                    let b = self.fw_refs.bearing_rad;
                    self.refs.p_ned = pos + Vector3::new(b.cos(), b.sin(), 0.0) * 200.0;
                }
                if tp >= duration_s - 1e-9 {
                    self.start_phase(self.phase + 1);
                }
            }
            Phase::Vtol {
                waypoints,
                speed_m_s,
            } => self.fly_waypoints(t, waypoints, *speed_m_s),
            Phase::Land { climb_rate_m_s } => {
                self.refs.vz_ff = *climb_rate_m_s;
                let z_ref = (self.guidance.carrot.z + climb_rate_m_s * tp).min(1.0);
                self.refs.p_ned =
                    Vector3::new(self.guidance.carrot.x, self.guidance.carrot.y, z_ref);
                if self.plant.on_ground {
                    self.start_phase(self.phase + 1);
                }
            }
            Phase::Transition { strategy, .. } => {
                let limit = p.timeout_s.unwrap_or(TRANSITION_TIMEOUT_S);
                if tp > limit {
                    let lost = self
                        .transition
                        .as_ref()
                        .map_or(0.0, |r| r.report.altitude_loss_m);
                    let name = if *strategy == TransitionStrategy::Paper {
                        "paper"
                    } else {
                        "pitch_up"
                    };
                    self.emit(EventKind::Info {
                        message: format!("transition ({name}) FAILED: no level flight within {limit} s ({lost:.1} m lost)"),
                    });
                    self.close_phase(false);
                    self.outcome = Some(Outcome::TimedOut);
                }
            }
            Phase::FixedWing {
                waypoints,
                airspeed_m_s,
            } => self.fly_fixed_wing(t, waypoints, *airspeed_m_s),
            Phase::BackTransition => {
                let limit = p.timeout_s.unwrap_or(TRANSITION_TIMEOUT_S);
                if tp > limit {
                    self.emit(EventKind::Info {
                        message: format!("back-transition FAILED: not in hover within {limit} s"),
                    });
                    self.close_phase(false);
                    self.outcome = Some(Outcome::TimedOut);
                }
            }
        }
    }

    pub(super) fn fly_waypoints(&mut self, t: f64, waypoints: &[Waypoint], speed: f64) {
        let Some(w) = waypoints.get(self.guidance.waypoint).copied() else {
            self.start_phase(self.phase + 1);
            return;
        };
        let pos = self.plant.state.p_ned;
        // The reference moves toward the waypoint at the leg speed.
        // Trapezoidal speed profile: accelerate at VTOL_ACCEL, brake to
        // arrive at rest, so the references stay smooth.
        let to_go = w.p_ned - self.guidance.carrot;
        let dist = to_go.norm();
        let v = (self.guidance.carrot_speed + VTOL_ACCEL_M_S2 * self.ts)
            .min(speed)
            .min((2.0 * VTOL_ACCEL_M_S2 * dist).sqrt());
        let stepv = v * self.ts;
        if dist <= stepv.max(1e-9) {
            self.guidance.carrot = w.p_ned;
            self.guidance.carrot_speed = 0.0;
        } else {
            let dir = to_go / dist;
            self.guidance.carrot += dir * stepv;
            self.guidance.carrot_speed = v;
            self.refs.v_ff_ned = dir * v;
            self.refs.vz_ff = dir.z * v;
        }
        self.refs.p_ned = self.guidance.carrot;
        if let Some(h) = w.heading {
            self.refs.heading = h;
            self.guidance.heading = h;
        }
        let d = (pos - w.p_ned).norm();
        self.guidance.closest = self.guidance.closest.min(d);
        let phase = self.phase;
        let idx = self.guidance.waypoint;
        if let Some(r) = self
            .waypoints
            .iter_mut()
            .find(|r| r.phase == phase && r.index == idx)
        {
            r.miss_distance_m = r.miss_distance_m.min(d);
        }
        let inside = d <= w.acceptance_radius_m && self.guidance.carrot == w.p_ned;
        if self.guidance.inside.held(inside, t, w.hold_s) {
            let miss = self.guidance.closest;
            if let Some(r) = self
                .waypoints
                .iter_mut()
                .find(|r| r.phase == phase && r.index == idx)
            {
                r.reached_s = Some(t);
            }
            self.emit(EventKind::WaypointReached {
                phase,
                index: idx,
                miss_distance_m: miss,
            });
            self.guidance.waypoint += 1;
            self.guidance.inside.reset();
            self.guidance.closest = f64::INFINITY;
            if self.guidance.waypoint >= waypoints.len() {
                self.start_phase(self.phase + 1);
            }
        }
    }

    pub(super) fn fly_fixed_wing(&mut self, t: f64, waypoints: &[Waypoint], airspeed: f64) {
        let Some(w) = waypoints.get(self.guidance.waypoint).copied() else {
            self.start_phase(self.phase + 1);
            return;
        };
        let s = self.plant.state;
        let pos = s.p_ned;
        let phase = self.phase;
        let idx = self.guidance.waypoint;
        let report_idx = self
            .waypoints
            .iter()
            .position(|r| r.phase == phase && r.index == idx);
        // Follow the leg line: aim at a point L ahead of the projection on
        // it (L1-like), which converges onto the leg instead of crabbing.
        let lookahead = 50.0;
        let leg = (w.p_ned - self.leg_start).xy();
        let target = if leg.norm() < 1.0 || (w.p_ned - pos).xy().norm() < lookahead {
            w.p_ned.xy()
        } else {
            let dir = leg.normalize();
            let along = (pos - self.leg_start).xy().dot(&dir);
            let ahead = (along + lookahead).min(leg.norm());
            self.leg_start.xy() + dir * ahead
        };
        let to = target - pos.xy();
        let leg_bearing = if leg.norm() > 1.0 {
            leg.y.atan2(leg.x)
        } else {
            to.y.atan2(to.x)
        };
        self.fw_refs.bearing_rad = to.y.atan2(to.x);
        self.fw_refs.altitude_m = -w.p_ned.z;
        self.fw_refs.airspeed_m_s = w.airspeed_m_s.unwrap_or(airspeed);
        self.refs.p_ned = w.p_ned;
        if self.turn.is_none_or(|(_, _, i)| Some(i) != report_idx) {
            if let Some(i) = report_idx {
                if self.waypoints[i].turn_s.is_none() {
                    self.turn = Some((t, leg_bearing, i));
                }
            }
        }
        let v = s.v_ned();
        if let Some((t0, b, i)) = self.turn {
            if self.waypoints[i].turn_s.is_none()
                && wrap_pi(v.y.atan2(v.x) - b).abs() < TURN_DONE_DEG.to_radians()
            {
                self.waypoints[i].turn_s = Some(t - t0);
            }
        }
        let d = (pos - w.p_ned).norm();
        self.guidance.closest = self.guidance.closest.min(d);
        if let Some(i) = report_idx {
            self.waypoints[i].miss_distance_m = self.waypoints[i].miss_distance_m.min(d);
        }
        if d <= w.acceptance_radius_m {
            let miss = self.guidance.closest;
            if let Some(i) = report_idx {
                self.waypoints[i].reached_s = Some(t);
            }
            self.emit(EventKind::WaypointReached {
                phase,
                index: idx,
                miss_distance_m: miss,
            });
            self.guidance.waypoint += 1;
            self.guidance.closest = f64::INFINITY;
            self.leg_start = w.p_ned;
            if self.guidance.waypoint >= waypoints.len() {
                self.start_phase(self.phase + 1);
            }
        }
    }
}
