//! Flying on sensors (`[sensors] enabled = true`): the sensor suite sampled
//! from the plant at its own instants between control steps, the estimator
//! updated at each control step, and the `control::Estimate` every
//! controller then reads built from it (with the angle of attack of
//! `estimator::flow`, which needs the command sent: `commanded`). The plant, the report's metrics
//! and the samples' true state stay on the truth; the estimation error
//! against it is accumulated per flight mode for the report.

use super::estimation_errors::{ErrorSums, EstimationErrors};
use super::Simulation;
use crate::control::Estimate;
use crate::dynamics::{GroundEvent, Plant};
use crate::estimator::flow::Flow;
use crate::estimator::wind::WindInputs;
use crate::estimator::{self, Estimator, FlowFilter, Init, WindEstimator};
use crate::frames::{euler_from_quat, vertical_from_quat};
use crate::mission::Mission;
use crate::rotors::Actuators;
use crate::sensors::{Readings, SensorSuite, Truth};
use crate::telemetry::Mode;
use crate::telemetry::Sensed;
use nalgebra::UnitQuaternion;
use nalgebra::Vector3;

/// The sensors, the estimator and what they gave this step.
pub(super) struct Sensing {
    suite: SensorSuite,
    est: Estimator,
    readings: Readings,
    /// The previous sensor instant: (t, true v_ned, true attitude).
    last: Option<Instant>,
    /// The suite is sampled at the control instants only
    /// (`SensorSuite::samples_per_control_period`, the default set): the
    /// plant integrates each period in one piece.
    per_period: bool,
    airspeed_rho: f64,
    /// The air-relative angle of attack (synthetic α) beside the
    /// estimator: it needs the airframe model and the command.
    flow: FlowFilter,
    /// The actuator command flown since the last control step (what the
    /// autopilot sent: `commanded`).
    cmd: Actuators,
    /// The wind estimate (`estimator::wind`), with the wind laws only: the
    /// paper's bare loops fly an estimator that knows no wind.
    wind: Option<WindEstimator>,
    /// What the controllers read (valid once `sensed.valid`).
    pub(super) ctl: Estimate,
    pub(super) sensed: Sensed,
    /// The controllers fly on the estimate (false: the sensors and the
    /// estimator run alongside a flight on the truth — `bench` uses it to
    /// time them apart from how the flight changes).
    pub(super) fly_on: bool,
    errors: Vec<(Mode, ErrorSums)>,
    /// Sensor health checks and the failsafes on the estimate
    /// (`[controller.failsafe] enabled`; `sim::failsafe`).
    pub(super) health: Option<Box<super::failsafe::SensorFailsafes>>,
}

/// A sensor instant: time (s), true velocity (m/s, NED), true attitude.
type Instant = (f64, Vector3<f64>, UnitQuaternion<f64>);

/// What the sensors measure at `t_s`. The specific force is the mean
/// acceleration since the previous sensor instant `last` less gravity —
/// what an accelerometer averaging over the interval reads, and no extra
/// load evaluation — in the body axes of now, or with `mid` of the
/// interval's middle attitude (exact to second order in the rotation over
/// the interval: for a whole control period); without a previous instant,
/// the plant's non-gravity force now. Resting on the ground the contact
/// holds the aircraft: it reads the reaction to gravity.
fn truth_at(plant: &Plant, t_s: f64, last: Option<Instant>, mid: bool) -> Truth {
    let s = &plant.state;
    let af = &plant.af;
    let q = s.attitude();
    let g_ned = Vector3::new(0.0, 0.0, af.gravity_m_s2);
    let f_body = match last {
        _ if plant.on_ground => -q.inverse_transform_vector(&g_ned),
        Some((t0, v0, q0)) if t_s > t0 + 1e-9 => {
            let a_ned = (q * s.v_body - v0) / (t_s - t0) - g_ned;
            if mid {
                q0.nlerp(&q, 0.5).inverse_transform_vector(&a_ned)
            } else {
                q.inverse_transform_vector(&a_ned)
            }
        }
        _ => plant.loads().force_body / af.mass_kg - q.inverse_transform_vector(&g_ned),
    };
    Truth::from_state(t_s, s, &(f_body * af.mass_kg), af.mass_kg, &plant.wind_ned)
}

/// The truth of a whole control period ending at `t_s`, for the
/// per-period suite: the mean specific force over the period (`truth_at`
/// with the middle attitude) and the mean body rate, the rotation from the
/// attitude at the start to the attitude now over the period's length —
/// what an integrating IMU's delta angle and delta velocity give.
fn period_truth(plant: &Plant, t_s: f64, last: Option<Instant>) -> Truth {
    let mut truth = truth_at(plant, t_s, last, true);
    if let Some((t0, _, q0)) = last.filter(|(t0, _, _)| t_s > t0 + 1e-9) {
        truth.w_body = (q0.inverse() * truth.q).scaled_axis() / (t_s - t0);
    }
    truth
}

/// The controllers' view from the estimator's output and the flow
/// angles (`estimator::flow`); `on_ground` is the contact switch (weight
/// on the landing feet); the height above the ground the rangefinder's
/// when valid, else the navigation altitude.
fn control_estimate(e: &estimator::Estimate, flow: &Flow, on_ground: bool) -> Estimate {
    let v_body = e.v_body();
    Estimate {
        q: e.q,
        euler: euler_from_quat(&e.q),
        vertical: vertical_from_quat(&e.q),
        p_ned: e.p_ned,
        v_ned: e.v_ned,
        v_body,
        w_body: e.w_body,
        airspeed_m_s: e.airspeed_m_s,
        alpha_rad: flow.alpha_rad,
        sideslip_rad: flow.sideslip_rad,
        airspeed_valid: e.airspeed_valid,
        on_ground,
        height_m: e.height_agl_m.unwrap_or(-e.p_ned.z),
        height_ranged: e.height_agl_m.is_some(),
        f_body: Some(e.f_body),
    }
}

impl Sensing {
    /// Sensors and estimator of `mission` (validated when it was loaded)
    /// for a plant starting as `plant`: aligned on the ground at the first
    /// period, or already aligned in the air (an autopilot that has been
    /// running).
    pub(super) fn new(mission: &Mission, plant: &Plant) -> Self {
        let s = &plant.state;
        let init = Init {
            attitude: (!plant.on_ground).then(|| s.attitude()),
            p_ned: s.p_ned,
            v_ned: s.v_ned(),
        };
        // The navigation filter models the receiver it is flown with
        // unless the mission gives it another model.
        let mut est_params = mission.estimator.clone();
        est_params.nav.receiver =
            est_params
                .nav
                .receiver
                .or(Some(crate::estimator::ReceiverModel::of(
                    &mission.sensors.gnss,
                )));
        let est = Estimator::new(&est_params, &init);
        let mut suite = SensorSuite::new(&mission.sensors, mission.seed);
        if !mission.faults.is_empty() {
            suite = suite.with_faults(crate::sensors::faults::SensorFaults::new(
                &mission.faults,
                mission.estimator.airspeed.rho_kg_m3,
                mission.sensors.baro.ground_pressure_pa,
            ));
        }
        let per_period = suite.samples_per_control_period(mission.timing.control_period_s);
        let e = *est.estimate();
        let truth = Estimate::from_truth(s, &plant.loads().aero, plant.on_ground);
        Self {
            suite,
            est,
            readings: Readings::default(),
            last: None,
            per_period,
            airspeed_rho: mission.estimator.airspeed.rho_kg_m3,
            flow: FlowFilter::new(&mission.estimator.flow, &mission.design_airframe),
            cmd: plant.actuators.actual,
            wind: mission
                .wind_control
                .enabled
                .then(|| WindEstimator::new(&mission.estimator.wind, &mission.design_airframe)),
            ctl: truth,
            sensed: sensed_of(&e, raw_of(&Readings::default(), 1.0)),
            fly_on: true,
            errors: Vec::new(),
            health: mission
                .failsafe
                .enabled
                .then(|| Box::new(super::failsafe::SensorFailsafes::new(mission))),
        }
    }

    /// Physics substeps from `t_s` to the next sensor instant (≥ 1; all
    /// there are, per period).
    pub(super) fn substeps_to_next(&self, t_s: f64, dt: f64) -> u32 {
        if self.per_period {
            return u32::MAX;
        }
        let n = ((self.suite.next_due_s() - t_s) / dt - 1e-6).ceil();
        n.clamp(1.0, u32::MAX as f64) as u32
    }

    /// Samples every sensor due at `t_s` from the plant (per period: only
    /// at the control instants, from `update`).
    pub(super) fn sample(&mut self, t_s: f64, plant: &Plant) {
        if !self.per_period && t_s >= self.suite.next_due_s() {
            let truth = truth_at(plant, t_s, self.last, false);
            self.suite.sample(&truth, &mut self.readings);
            self.last = Some((t_s, truth.v_ned(), truth.q));
        }
    }

    /// The per-period suite at the control instant `t_s` (the IMU from the
    /// second instant on: its first block ends there).
    fn sample_period(&mut self, t_s: f64, plant: &Plant) {
        let truth = period_truth(plant, t_s, self.last);
        self.suite
            .sample_block(&truth, self.last.is_some(), &mut self.readings);
        self.last = Some((t_s, truth.v_ned(), truth.q));
    }

    /// The control step at `t_s`: the sensors due now sampled, the
    /// estimator updated with the period's readings, the controllers'
    /// view rebuilt and its error against `truth` counted under `mode`.
    pub(super) fn update(
        &mut self,
        t_s: f64,
        ts: f64,
        plant: &Plant,
        truth: &Estimate,
        mode: Mode,
    ) {
        if self.per_period {
            self.sample_period(t_s, plant);
        } else {
            self.sample(t_s, plant);
        }
        let raw = raw_of(&self.readings, self.airspeed_rho);
        if let Some(w) = &self.wind {
            self.est.set_wind(w.wind_ned());
        }
        if let Some(h) = self.health.as_mut() {
            h.before(t_s, ts, &mut self.est, mode, &mut self.readings);
        }
        let mut e = *self.est.update(t_s, ts, &mut self.readings);
        if let Some(h) = self.health.as_mut() {
            h.after(ts, &mut e, mode);
        }
        self.readings.clear();
        self.sensed = sensed_of(&e, raw);
        if e.valid {
            let wind = self.wind.as_ref().and_then(|w| w.wind_ned());
            let flow = self
                .flow
                .update(ts, &e, plant.on_ground, &self.cmd, wind.as_ref());
            self.ctl = control_estimate(&e, &flow, plant.on_ground);
            self.sensed.alpha_rad = self.ctl.alpha_rad;
            if let Some(w) = &mut self.wind {
                let inputs = WindInputs {
                    est: &e,
                    alpha_air_rad: flow.air_relative.then_some(flow.alpha_rad),
                    on_ground: plant.on_ground,
                    cmd: &self.cmd,
                };
                self.sensed.wind_ned_est = w.update(ts, &inputs);
            }
            let i = match self.errors.iter().position(|(m, _)| *m == mode) {
                Some(i) => i,
                None => {
                    self.errors.push((mode, ErrorSums::default()));
                    self.errors.len() - 1
                }
            };
            self.errors[i].1.add(&self.ctl, truth);
        }
    }

    /// The actuator command just sent, flown until the next control step.
    pub(super) fn commanded(&mut self, cmd: &Actuators) {
        self.cmd = *cmd;
    }

    /// The estimation errors so far, per flight mode in flight order.
    pub(super) fn report(&self) -> Vec<EstimationErrors> {
        self.errors.iter().map(|(m, e)| e.finish(*m)).collect()
    }
}

/// The raw readings of one period, as logged: mean gyro and accelerometer,
/// the latest of each aiding sensor.
#[derive(Debug, Clone, Copy)]
struct Raw {
    gyro: Option<Vector3<f64>>,
    accel: Option<Vector3<f64>>,
    baro_m: Option<f64>,
    gnss: Option<(Vector3<f64>, f64)>,
    pitot: Option<(f64, f64)>,
    range_m: Option<f64>,
}

fn raw_of(r: &Readings, rho: f64) -> Raw {
    let n = r.imu.len() as f64;
    let mean = |f: fn(&crate::sensors::ImuSample) -> Vector3<f64>| {
        (!r.imu.is_empty()).then(|| r.imu.iter().map(f).sum::<Vector3<f64>>() / n)
    };
    Raw {
        gyro: mean(|s| s.gyro_rad_s),
        accel: mean(|s| s.accel_m_s2),
        baro_m: r.baro.map(|b| b.altitude_m),
        gnss: r.gnss.map(|g| (g.p_ned, g.t_meas_s)),
        pitot: r.pitot.map(|p| (p.dp_pa, p.airspeed_m_s(rho))),
        range_m: r.range.and_then(|s| s.range_m),
    }
}

/// The readings of one period and the estimate, for the sample.
fn sensed_of(e: &estimator::Estimate, r: Raw) -> Sensed {
    Sensed {
        valid: e.valid,
        q: e.q,
        p_ned: e.p_ned,
        v_ned: e.v_ned,
        airspeed_m_s: e.airspeed_m_s,
        airspeed_valid: e.airspeed_valid,
        alpha_rad: 0.0,
        gyro_bias_body: e.gyro_bias_body,
        accel_bias_ned: e.accel_bias_ned,
        gnss_aided: e.gnss_aided,
        gyro_rad_s: r.gyro,
        accel_m_s2: r.accel,
        baro_altitude_m: r.baro_m,
        gnss_p_ned: r.gnss.map(|g| g.0),
        gnss_t_meas_s: r.gnss.map(|g| g.1),
        pitot_dp_pa: r.pitot.map(|p| p.0),
        pitot_airspeed_m_s: r.pitot.map(|p| p.1),
        wind_ned_est: None,
        range_m: r.range_m,
        height_agl_m: e.height_agl_m,
    }
}

impl Simulation {
    /// The sensors and estimator of the flight, when the controllers fly
    /// on them.
    pub(super) fn flying_on(&self) -> Option<&Sensing> {
        self.sensing.as_deref().filter(|s| s.fly_on)
    }

    /// Keeps the sensors and the estimator running (samples, report) but
    /// has the controllers read the true state: the flight is the one
    /// without sensors, bit for bit, so `bench` can time the sensing
    /// alone. No effect with sensors off.
    pub fn sensors_observe_only(&mut self) {
        if let Some(s) = self.sensing.as_mut() {
            s.fly_on = false;
        }
    }

    /// Where the controllers believe the aircraft is (m, NED): the
    /// estimate with sensors on, the truth without.
    pub(super) fn seen_p_ned(&self) -> Vector3<f64> {
        self.flying_on()
            .map_or(self.plant.state.p_ned, |s| s.ctl.p_ned)
    }

    /// Steps the plant `left` substeps with `cmd` in chunks ending at the
    /// sensor instants, sampling the sensors there; `t0` is the time at
    /// the start. Returns what the last chunk returned (a ground event
    /// stops the chunk early, as `step_many` does).
    pub(super) fn step_sensed(
        &mut self,
        cmd: &Actuators,
        t0: f64,
        left: u32,
    ) -> (u32, Option<GroundEvent>) {
        let done_before = self.substeps - left;
        let t = t0 + done_before as f64 * self.dt;
        let n = self
            .sensing
            .as_ref()
            .map_or(left, |s| s.substeps_to_next(t, self.dt).min(left));
        let (done, ev) = self.plant.step_many(cmd, self.dt, n);
        if done < left && self.plant.state.is_finite() {
            let t = t0 + (done_before + done) as f64 * self.dt;
            if let Some(s) = self.sensing.as_mut() {
                s.sample(t, &self.plant);
            }
        }
        (done, ev)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Airframe;

    fn plant_at(q: UnitQuaternion<f64>, v_ned: Vector3<f64>) -> Plant {
        let state = crate::dynamics::State {
            p_ned: Vector3::new(0.0, 0.0, -50.0),
            v_body: q.inverse_transform_vector(&v_ned),
            q: *q.quaternion(),
            w_body: Vector3::zeros(),
        };
        Plant::new(Airframe::default(), state, false, Actuators::default())
    }

    #[test]
    fn a_period_gives_the_mean_rate_and_specific_force() {
        // Over 20 ms: a constant body rate (the attitude's change is its
        // exponential) and a constant NED acceleration.
        let t = 0.02;
        let w_body = Vector3::new(0.7, -1.3, 2.1);
        let q0 = UnitQuaternion::from_euler_angles(0.2, -1.2, 0.5);
        let q1 = q0 * UnitQuaternion::from_scaled_axis(w_body * t);
        let (v0, a_ned) = (Vector3::new(3.0, -1.0, 0.5), Vector3::new(1.5, 0.4, -2.0));
        let plant = plant_at(q1, v0 + a_ned * t);
        let truth = period_truth(&plant, 1.0 + t, Some((1.0, v0, q0)));
        assert!((truth.w_body - w_body).norm() < 1e-12, "{}", truth.w_body);
        // Mean specific force in the mid-period axes: exact for the
        // rotation's midpoint; against the mean over the period of
        // R(t)ᵀ (a − g) the error is second order in the 0.05 rad turned.
        let g = Vector3::new(0.0, 0.0, plant.af.gravity_m_s2);
        let n = 2000;
        let mean: Vector3<f64> = (0..n)
            .map(|k| {
                let s = (k as f64 + 0.5) / n as f64;
                let q = q0 * UnitQuaternion::from_scaled_axis(w_body * t * s);
                q.inverse_transform_vector(&(a_ned - g))
            })
            .sum::<Vector3<f64>>()
            / n as f64;
        let err = (truth.f_body - mean).norm();
        let turned = (w_body * t).norm();
        assert!(err < (a_ned - g).norm() * turned * turned, "{err}");
        // The per-instant path, with the attitude now, is first order off.
        let now = truth_at(&plant, 1.0 + t, Some((1.0, v0, q0)), false);
        assert!((now.f_body - mean).norm() > 10.0 * err);
    }

    #[test]
    fn the_default_suite_samples_per_control_period_and_others_do_not() {
        use crate::sensors::SensorsConfig;
        let per =
            |c: &SensorsConfig, ts: f64| SensorSuite::new(c, 1).samples_per_control_period(ts);
        let d = SensorsConfig::default();
        assert!(per(&d, 0.02));
        assert!(
            !per(&d, 0.01),
            "a 10 ms control period wants 2.5 raw samples"
        );
        let mut raw = d.clone();
        raw.imu_average = 1;
        assert!(!per(&raw, 0.02));
        let mut imu = d.clone();
        imu.imu_rate_hz = 200.0;
        assert!(!per(&imu, 0.02), "5 samples at 200 Hz are 25 ms");
        let mut mag = d.clone();
        mag.mag.rate_hz = 30.0;
        assert!(!per(&mag, 0.02));
        let mut gnss = d.clone();
        gnss.gnss.latency_s = 0.13;
        assert!(!per(&gnss, 0.02));
        gnss.gnss.latency_s = 0.0;
        gnss.gnss.rate_hz = 10.0;
        assert!(per(&gnss, 0.02));
    }
}
