//! The failsafes in the flight (issue 21): the sensor checks of
//! `estimator::health` wrapped round the estimator's update (what a failed
//! sensor's samples become, the dead reckoning without GNSS, the synthetic
//! airspeed), the actuator checks of `autopilot::failsafe` between the
//! controller and the actuators, and the mode changes they call for. Each
//! detection goes on the event log as `fault_detected`.
//!
//! Nothing here reads the mission's `[[faults]]`: a flight without faults
//! runs the checks and, finding nothing, flies exactly as before.

use super::Simulation;
use crate::autopilot::failsafe::{
    ActuatorInput, ActuatorMonitor, Detected, Detection, Failsafe, FailsafeParams,
};
use crate::estimator::health::{Health, HealthInput};
use crate::estimator::{AirspeedParams, Estimate};
use crate::mission::Mission;
use crate::rotors::Actuators;
use crate::sensors::Readings;
use crate::telemetry::{EventKind, Mode};
use nalgebra::Vector3;

/// The sensor checks and the estimate's failsafes of one flight.
pub(super) struct SensorFailsafes {
    health: Health,
    p: FailsafeParams,
    air: AirspeedParams,
    /// Dead-reckoned position (m, NED) while GNSS is lost wing-borne and
    /// the smoothed airspeed it flies on (m/s).
    dr_p: Option<Vector3<f64>>,
    dr_airspeed: f64,
    dr_last_s: f64,
    /// The interval of the dead-reckoned updates: the receiver's (s).
    gnss_period_s: f64,
    /// A wind estimate from the estimator, when it has one (the monitor's
    /// own otherwise).
    pub(super) wind_given: Option<Vector3<f64>>,
    /// Detections since the simulation last took them.
    pub(super) detections: Vec<Detection>,
    /// The long-loss failsafe was taken for this loss.
    long_loss_done: bool,
}

impl SensorFailsafes {
    pub(super) fn new(m: &Mission) -> Self {
        Self {
            health: Health::new(&m.failsafe, &m.estimator.mag_field_ned_ut),
            p: m.failsafe.clone(),
            air: m.estimator.airspeed.clone(),
            dr_p: None,
            dr_airspeed: 0.0,
            dr_last_s: f64::NEG_INFINITY,
            gnss_period_s: 1.0 / m.sensors.gnss.rate_hz,
            wind_given: None,
            detections: Vec::new(),
            long_loss_done: false,
        }
    }

    /// Before the estimator's update at `t_s`: the checks on the period's
    /// readings `r` (with `prev`, the last estimate), and without GNSS in
    /// wing-borne flight a fix dead-reckoned on the airspeed, the heading
    /// and the wind estimate in place of the missing one.
    pub(super) fn before(
        &mut self,
        t_s: f64,
        ts: f64,
        est: &mut crate::estimator::Estimator,
        mode: Mode,
        r: &mut Readings,
    ) {
        let prev = *est.estimate();
        let prev = &prev;
        let wing_borne = mode == Mode::FixedWing;
        let x = HealthInput {
            t_s,
            ts,
            est: prev,
            wing_borne,
            rho: self.air.rho_kg_m3,
            wind_ned: self.wind_given,
        };
        let found = self.health.check(&x, r);
        self.detections.extend(found);
        let Some(since) = self.health.gnss_lost_since else {
            est.hold_tilt_on_gyros(false);
            self.dr_p = None;
            self.long_loss_done = false;
            return;
        };
        let limit = if wing_borne {
            self.p.gnss_return_after_s
        } else {
            self.p.gnss_land_after_s
        };
        if !self.long_loss_done && t_s - since >= limit {
            self.long_loss_done = true;
            let fs = if wing_borne {
                Failsafe::Return
            } else {
                Failsafe::Land
            };
            self.detections.push(Detection {
                value: Some(t_s - since),
                ..Detection::new(Detected::GnssLost, fs)
            });
        }
        // Rotor-borne the accelerometer reads the thrust, not the tilt:
        // levelling on it would take the lean the loops hold for the wind
        // for level and lean further, and fly off. The tilt is held on the
        // gyros (their bias learnt while GNSS aided) until fixes return.
        est.hold_tilt_on_gyros(!wing_borne);
        if !(wing_borne && prev.airspeed_valid) {
            self.dr_p = None;
            return;
        }
        if self.dr_p.is_none() {
            self.dr_airspeed = prev.airspeed_m_s;
        }
        // Smoothed (τ 0.5 s): the pitot's noise is not a speed change.
        self.dr_airspeed += (prev.airspeed_m_s - self.dr_airspeed) * (ts / 0.5).min(1.0);
        let w = self.health.wind(self.wind_given);
        let v = prev.q * Vector3::x() * self.dr_airspeed + w;
        let v_ned = Vector3::new(v.x, v.y, prev.v_ned.z);
        let p = self.dr_p.get_or_insert(prev.p_ned);
        *p += v_ned * ts;
        p.z = prev.p_ned.z;
        // At the receiver's rate, as the fixes it stands in for.
        if t_s - self.dr_last_s >= self.gnss_period_s - 1e-9 {
            self.dr_last_s = t_s;
            est.aid_nav(*p, v_ned);
        }
    }

    /// After the update: a blocked pitot's airspeed replaced by the one
    /// the ground velocity less the wind gives, read along the nose as the
    /// probe would, valid under the estimator's own airspeed limits.
    pub(super) fn after(&mut self, _ts: f64, e: &mut Estimate, _mode: Mode) {
        if !self.health.pitot_blocked || !e.valid {
            return;
        }
        let v_air = e.v_ned - self.health.wind(self.wind_given);
        let along = v_air.dot(&(e.q * Vector3::x()));
        let speed = v_air.norm();
        e.airspeed_m_s = along.max(0.0);
        e.airspeed_valid = along >= self.air.min_valid_m_s
            && along >= speed * self.air.max_flow_angle_deg.to_radians().cos();
    }
}

impl Simulation {
    /// The controller's command `cmd` at `t_s` through the actuator checks
    /// and the allocation; the detections of the sensor checks and the
    /// actuator checks on the event log, and the mode changes they call
    /// for. Without `[controller.failsafe] enabled`: `cmd`.
    /// `truth` stands in for the estimate without sensors.
    pub(super) fn failsafes(
        &mut self,
        cmd: Actuators,
        truth: &crate::control::Estimate,
    ) -> Actuators {
        let w_body = self.flying_on().map_or(truth.w_body, |s| s.ctl.w_body);
        let f_body = self.flying_on().and_then(|s| s.ctl.f_body);
        let mut found = self
            .sensing
            .as_mut()
            .and_then(|s| s.health.as_mut())
            .map(|h| std::mem::take(&mut h.detections))
            .unwrap_or_default();
        let rotor_borne = self.supervisor.rotor_borne();
        let flying = !self.plant.on_ground
            && !matches!(self.mode, Mode::Ground | Mode::OpenLoop)
            && self.outcome.is_none();
        let Some(m) = self.actuator_checks.as_mut() else {
            return cmd;
        };
        let x = ActuatorInput {
            cmd,
            w_body,
            f_body,
            flying,
            steady: matches!(self.mode, Mode::Vtol | Mode::FixedWing),
            reported: [
                self.plant.actuators.actual.lambda_r,
                self.plant.actuators.actual.lambda_l,
            ],
            rotor_model_holds: matches!(self.mode, Mode::Vtol | Mode::FixedWing | Mode::Landing),
        };
        found.extend(m.update(self.ts, &x, rotor_borne));
        let out = m.allocate(&cmd);
        for d in found {
            self.emit(EventKind::FaultDetected { detection: d });
            self.take_failsafe(&d);
        }
        out
    }

    /// Phase guidance at `t` on `est`, or, without GNSS, the hold: the
    /// references kept and, hovering, the position loop opened.
    /// Landing without GNSS the descent goes on (the height is the baro's
    /// and the rangefinder's), the position loop opened as in the blind
    /// hover: it lands where it is instead of chasing the drifting
    /// inertial position back to the pad.
    pub(super) fn guide_or_hold(&mut self, t: f64, est: &mut crate::control::Estimate) {
        if self.holding_without_gnss() {
            self.hover_blind(est);
        } else {
            self.guide(t, est);
            if self.mode == Mode::Landing && self.gnss_lost() {
                self.hover_blind(est);
            }
        }
    }

    /// The sensor checks find GNSS lost.
    fn gnss_lost(&self) -> bool {
        self.sensing
            .as_ref()
            .and_then(|s| s.health.as_ref())
            .is_some_and(|h| h.health.gnss_lost_since.is_some())
    }

    /// GNSS is lost in a hover: guidance holds the references (no phase
    /// advances, no transition starts on an inertial position) until the
    /// fixes return or the loss lasts `gnss_land_after_s`.
    fn holding_without_gnss(&self) -> bool {
        matches!(self.mode, Mode::Vtol | Mode::FixedWing) && self.gnss_lost()
    }

    /// Hovering without GNSS the inertial position runs away within
    /// seconds (an accelerometer in hover sees the thrust, not the tilt):
    /// the position loop is opened — the controllers see the aircraft on
    /// its reference and at rest horizontally, so they hold the attitude
    /// their integrators had (the lean the wind wanted) and the baro
    /// altitude, and it drifts only as the air and the attitude error
    /// move it (ArduPilot's AltHold; PX4's altitude mode).
    fn hover_blind(&self, est: &mut crate::control::Estimate) {
        if !matches!(self.mode, Mode::Vtol | Mode::Landing) {
            return;
        }
        est.p_ned.x = self.refs.vtol.p_ned.x;
        est.p_ned.y = self.refs.vtol.p_ned.y;
        est.v_ned.x = 0.0;
        est.v_ned.y = 0.0;
        est.v_body = est.q.inverse_transform_vector(&est.v_ned);
    }

    fn take_failsafe(&mut self, d: &Detection) {
        match d.failsafe {
            Failsafe::Land | Failsafe::CompensateAndLand | Failsafe::OneServoLand
                if self.supervisor.rotor_borne() && !self.supervisor.landing() =>
            {
                let here = self.seen_p_ned();
                self.refs.vtol.p_ned.x = here.x;
                self.refs.vtol.p_ned.y = here.y;
                self.guidance.carrot = self.refs.vtol.p_ned;
                self.phase_start_s = self.time();
                self.manual = false;
                self.landing = true;
                self.begin_landing("failsafe: land");
            }
            Failsafe::Return if self.supervisor.fixed_wing() => {
                // Home is the mission's own way back: the phases after the
                // fixed-wing one (back-transition, home, land).
                let next = self.phase + 1;
                self.start_phase(next);
            }
            _ => {}
        }
    }
}

/// The actuator checks of `mission`, when its failsafes are on.
pub(super) fn actuator_checks(mission: &Mission) -> Option<Box<ActuatorMonitor>> {
    mission.failsafe.enabled.then(|| {
        Box::new(ActuatorMonitor::new(
            &mission.failsafe,
            &mission.design_airframe,
        ))
    })
}
