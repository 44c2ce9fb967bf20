//! Handovers between controllers: the start of a transition or
//! back-transition (the new controller preloaded from what is applied and
//! estimated now) and their ends (the next controller takes over
//! bumplessly), with their mode changes and transition records.

use super::*;

impl Simulation {
    /// The fixed-wing gains a wing-borne manoeuvre flies with, or an event
    /// saying why `what` cannot start.
    fn wing_gains(&mut self, what: &str) -> Option<FixedWingGains> {
        match &self.fw_gains {
            Ok(g) => Some(g.clone()),
            Err(e) => {
                let message = format!("no {what}: fixed-wing gains unavailable ({e})");
                self.emit_at(Level::Warning, EventKind::Info { message });
                None
            }
        }
    }

    pub(super) fn begin_back_transition(&mut self, index: usize) {
        let Some(gains) = self.wing_gains("back-transition") else {
            return;
        };
        let t = self.time();
        let m = self.estimate(&self.truth(&self.plant.loads().aero));
        let (pos, v) = (m.p_ned, m.v_ned);
        let bearing = if v.xy().norm() > 1.0 {
            v.y.atan2(v.x)
        } else {
            self.fw_refs.bearing_rad
        };
        let mut bt = BackTransitionController::new(
            &self.plant.af,
            &self.mission.back_transition,
            &gains,
            self.ts,
        )
        .with_wind(&self.mission.wind_control);
        bt.start(&unmix(&self.last_cmd), &m);
        self.fw_refs.altitude_m = -pos.z;
        self.fw_refs.bearing_rad = bearing;
        self.refs.p_ned = pos;
        self.active = Active::BackTransition(Box::new(bt));
        self.set_mode(
            Mode::BackTransition,
            &format!("back-transition on bearing {:.0}°", bearing.to_degrees()),
        );
        self.transition = Some(TransitionRecorder::new(
            index,
            "back_transition",
            self.plant.af.reversal_time_s,
            t,
            self.plant.state.p_ned,
            bearing,
        ));
    }

    /// Hover reached: the VTOL cascade takes over where the aircraft is,
    /// its collective integrator preloaded with the last throttle.
    pub(super) fn finish_back_transition(&mut self, t: f64, u4: f64) {
        self.active = Active::Vtol;
        self.vtol.reset();
        self.vtol.preload_collective(u4);
        // Wind laws: the lean the brake ended with is the wind's push, so
        // the lean feed-forward starts there (bumpless in a leaned hover).
        let v = self
            .estimate(&self.truth(&self.plant.loads().aero))
            .vertical;
        let w = self.plant.af.mass_kg * self.plant.af.gravity_m_s2;
        let (fx, fy) = (w * v.theta_v.tan(), w * v.psi_v.tan());
        let (s, c) = v.phi_v.sin_cos();
        self.vtol
            .preload_wind_force(Vector3::new(c * fx - s * fy, s * fx + c * fy, 0.0));
        let pos = self.seen_p_ned();
        let true_pos = self.plant.state.p_ned;
        self.refs = VtolRefs {
            p_ned: pos,
            vz_ff: 0.0,
            v_ff_ned: Vector3::zeros(),
            heading: self.fw_refs.bearing_rad,
            weathervane: false,
        };
        self.guidance.heading = self.fw_refs.bearing_rad;
        self.guidance.carrot = pos;
        if let Some(rec) = &mut self.transition {
            rec.report.completed_s = Some(t);
            rec.report.duration_s = Some(t - rec.report.start_s);
        }
        let d = self
            .transition
            .as_ref()
            .map_or(0.0, |r| (true_pos - r.start_p).xy().norm());
        self.set_mode(
            Mode::Vtol,
            &format!("hovering {d:.1} m from where the back-transition began"),
        );
        if self.manual {
            if let Some(rec) = self.transition.take() {
                self.transitions.push(rec.report);
            }
        } else {
            self.start_phase(self.phase + 1);
        }
    }

    /// A land phase or command: the landing controller takes over the
    /// VTOL cascade, loop memories and all (no bump); already landing, it
    /// flies on.
    pub(super) fn begin_landing(&mut self, reason: &str) {
        if matches!(self.active, Active::Vtol) {
            let lc = LandingController::take_over(
                self.vtol.clone(),
                &self.mission.landing,
                &self.plant.af,
                self.ts,
            );
            self.active = Active::Landing(Box::new(lc));
        }
        self.set_mode(Mode::Landing, reason);
    }

    /// The landing's cascade back to the VTOL controller (the landing
    /// ended or was abandoned); nothing to do when no landing flies.
    pub(super) fn take_cascade_back(&mut self) {
        if !matches!(self.active, Active::Landing(_)) {
            return;
        }
        if let Active::Landing(lc) = std::mem::replace(&mut self.active, Active::Vtol) {
            self.vtol = lc.into_cascade();
        }
    }

    /// The land detector fired: on the ground with the motors cut (the
    /// caller idles them), the land command or phase complete.
    pub(super) fn finish_landing(&mut self, reason: crate::autopilot::landing::LandReason) {
        self.take_cascade_back();
        self.set_mode(Mode::Ground, "landed");
        self.emit(EventKind::Info {
            message: format!("landed: {reason}"),
        });
        if self.landing {
            self.landing = false;
            self.outcome = Some(Outcome::Completed);
        } else {
            self.start_phase(self.phase + 1);
        }
    }

    pub(super) fn begin_transition(
        &mut self,
        index: usize,
        strategy: TransitionStrategy,
        toward: Option<Vector3<f64>>,
        airspeed: f64,
        reverse_at_pitch_deg: f64,
    ) {
        let t = self.time();
        let pos = self.seen_p_ned();
        let base = self.mission.transition.clone();
        let params = TransitionParams {
            strategy: match strategy {
                TransitionStrategy::Paper => Strategy::Paper,
                TransitionStrategy::PitchUp => Strategy::PitchUp,
            },
            reverse_at_pitch_deg,
            ..base
        };
        let Some(gains) = self.wing_gains("transition") else {
            return;
        };
        // A landing (command) given up for the transition.
        self.take_cascade_back();
        self.landing = false;
        let mut tc = TransitionController::new(&self.plant.af, &params, &gains, self.ts);
        let m = self.estimate(&self.truth(&self.plant.loads().aero));
        tc.start(&unmix(&self.last_cmd), &m);
        let heading = m.vertical.phi_v;
        let bearing = toward
            .filter(|p| (p - pos).xy().norm() > 1.0)
            .map_or(heading, |p| (p.y - pos.y).atan2(p.x - pos.x));
        self.fw_refs = FwRefs {
            altitude_m: -pos.z,
            airspeed_m_s: airspeed,
            bearing_rad: bearing,
        };
        self.refs.p_ned =
            toward.unwrap_or(pos + Vector3::new(bearing.cos(), bearing.sin(), 0.0) * 150.0);
        self.refs.p_ned.z = pos.z;
        self.active = Active::Transition(Box::new(tc));
        let name = if strategy == TransitionStrategy::Paper {
            "paper"
        } else {
            "pitch_up"
        };
        self.set_mode(
            Mode::Transition,
            &format!(
                "transition ({name} strategy) toward bearing {:.0}°",
                bearing.to_degrees()
            ),
        );
        self.transition = Some(TransitionRecorder::new(
            index,
            name,
            self.plant.af.reversal_time_s,
            t,
            self.plant.state.p_ned,
            bearing,
        ));
    }

    pub(super) fn finish_transition(&mut self, t: f64) {
        let Active::Transition(tc) = std::mem::replace(&mut self.active, Active::Vtol) else {
            return;
        };
        self.active = Active::FixedWing(Box::new(tc.into_fixed_wing()));
        let airspeed = self.plant.loads().aero.airspeed;
        if let Some(rec) = &mut self.transition {
            rec.report.completed_s = Some(t);
            rec.report.duration_s = Some(t - rec.report.start_s);
        }
        self.set_mode(
            Mode::FixedWing,
            &format!("level flight at {airspeed:.1} m/s"),
        );
        self.turn = None;
        self.guidance.leg_start = self.seen_p_ned();
        if self.manual {
            if let Some(rec) = self.transition.take() {
                self.transitions.push(rec.report);
            }
        } else {
            self.start_phase(self.phase + 1);
        }
    }
}
