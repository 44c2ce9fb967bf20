//! The state estimator the controllers fly on when sensors are on
//! (issue 10): attitude (`attitude`: the paper's complementary filter or
//! the GNSS-aided Mahony filter), position / velocity / altitude (`nav`:
//! accelerometer dead-reckoning corrected by GNSS and barometer) and
//! airspeed (`airspeed`: nose pitot with a validity flag); the
//! air-relative angle of attack (`flow`: synthetic α from the normal
//! specific force, the pitot and the airframe model, built by the
//! simulation's sensing beside the estimator because it needs the
//! actuator command); the height above the ground (`height`: the
//! downward rangefinder, tilt-corrected, with a validity flag).
//!
//! Use: feed every IMU sample as it comes (`push_imu`) — raw, or the
//! per-period mean the IMU delivers with `[sensors] imu_average` — then
//! once per control step call `update` with the aiding samples of the
//! period. `update(t, Ts, &mut Readings)` does both.
//!
//! # Wiring into the simulation
//!
//! - Build `SensorSuite::new(&mission.sensors, mission.seed)` and
//!   `Estimator::new(&mission.estimator, &Init { .. })` (after both
//!   `validate`s find no problem). `Init::attitude`: `None` starting on the
//!   ground (levelling + magnetic heading from the first period), the
//!   true start attitude for starts in the air (an autopilot that has
//!   been running); `p_ned`, `v_ned`: the mission's start.
//! - `Simulation::step` at the control instant t_k = k·Ts, after
//!   `plant.loads()`: `Truth::from_state(t_k, &s, &(loads.force_body −
//!   gravity_body), mass, &plant.wind_ned)`, `suite.sample(&truth, &mut
//!   readings)`, log `readings` (raw sensors), then `let e =
//!   *estimator.update(t_k, Ts, &mut readings);` and hand the controllers
//!   a `control::Estimate` built from `e` where `Simulation::estimate`
//!   now copies the truth; the plant and the report's metrics stay on
//!   the truth.
//! - `Simulation::integrate`: step the plant in chunks up to the next
//!   sensor instant (`n = ceil((suite.next_due_s() − t)/dt)` capped by
//!   the substeps left, through `step_many`), and at each instant build
//!   the `Truth` the same way (`plant.loads()` gives the non-gravity
//!   force; a cheaper equivalent is the mean NED acceleration of the
//!   chunk, Δv_ned/Δt − g, rotated into body axes) and `suite.sample` it.
//!   With the defaults (IMU 250 Hz averaged by 5, others ≤ 50 Hz) that is
//!   5 chunks of 4 ms per 20 ms period.
//! - `control::Estimate` from `e`: `q` = `e.q`; `euler` / `vertical` from
//!   `e.q` (`euler_from_quat`, `vertical_from_quat`); `p_ned`, `v_ned` =
//!   `e.p_ned`, `e.v_ned`; `v_body` = `e.v_body()`; `w_body` = `e.w_body`
//!   (bias-corrected mean gyro of the period); `airspeed_m_s` =
//!   `e.airspeed_m_s` (check `e.airspeed_valid`: false in hover and at
//!   high flow angle, the value is then the ground velocity along the
//!   nose; transition completion and the fixed-wing airspeed loop should
//!   require it valid); `alpha_rad` from `flow::FlowFilter::update`
//!   (synthetic, air-relative, where wing-borne on a valid pitot; else
//!   from `e.v_body()`), `sideslip_rad` from `e.v_body()`
//!   (ground-relative: no wind estimate); `on_ground` stays the plant's
//!   contact flag (a weight-on-wheels switch) or becomes altitude ≲ 0.1 m
//!   and |vz| small.
//! - CSV: `q0_est..q3_est` = `est.q.{w,i,j,k}`, `x_est, y_est, z_est` =
//!   `est.p_ned`, `airspeed_est`, plus `vz_est`, `airspeed_valid`,
//!   `gyro_bias_{x,y,z}` = `est.gyro_bias_body`, `accel_bias_{n,e,d}` =
//!   `est.accel_bias_ned`, `gnss_aided`. Recording: the estimated pose,
//!   true-vs-estimated attitude/altitude/position/airspeed, raw IMU,
//!   `baro.altitude_m`, GNSS fixes (`p_ned` at `t_meas_s`) as 3D points,
//!   pitot `dp_pa` and `airspeed_m_s(ρ)`; the sensors' true error states
//!   (`suite.imu.gyro.bias()`, `suite.baro.drift_pa()`,
//!   `suite.gnss.markov_error_ned()`) are there for plots.
//! - Cost: `control_period_cost_ns` times exactly this loop for `bench`.

pub mod airspeed;
pub mod attitude;
mod cost;
pub mod flow;
pub mod health;
pub mod height;
pub mod nav;
pub mod sensor_checks;
pub mod wind;

pub use airspeed::AirspeedParams;
pub use attitude::{AidedParams, AttitudeFilter, AttitudeFilterKind, PaperParams};
pub use cost::control_period_cost_ns;
pub use flow::{FlowFilter, FlowParams};
pub use height::{HeightFilter, HeightParams};
pub use nav::{HorizontalNav, NavFilter, NavParams, ReceiverModel};
pub use wind::{WindEstimateParams, WindEstimator};

use crate::problem::{Problems, Validate};
use crate::sensors::{
    BaroSample, GnssFix, ImuSample, MagSample, PitotSample, Readings, GRAVITY_M_S2,
};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// `[estimator]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorParams {
    /// `aided` (default: stays right in turns and through the transition)
    /// or `paper` (the paper's complementary filter, to reproduce it).
    pub attitude: AttitudeFilterKind,
    /// `[estimator.paper]`: the paper's complementary filter.
    pub paper: PaperParams,
    /// `[estimator.aided]`: the GNSS-aided Mahony filter.
    pub aided: AidedParams,
    /// `[estimator.nav]`: position and velocity.
    pub nav: NavParams,
    /// `[estimator.airspeed]`: the pitot airspeed and its validity.
    pub airspeed: AirspeedParams,
    /// The air-relative angle of attack (`flow`: synthetic α from the
    /// normal specific force and the pitot).
    pub flow: FlowParams,
    /// `[estimator.height]`: the height above the ground from the
    /// rangefinder.
    pub height: HeightParams,
    /// `[estimator.wind]`: the wind estimate (wind triangle wing-borne,
    /// aerodynamic force in hover), flown on when the wind laws are on.
    pub wind: WindEstimateParams,
    /// Reference Earth field, NED (µT) — the autopilot's WMM value; only
    /// its horizontal direction (declination) is used.
    pub mag_field_ned_ut: [f64; 3],
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self {
            attitude: AttitudeFilterKind::Aided,
            paper: PaperParams::default(),
            aided: AidedParams::default(),
            nav: NavParams::default(),
            airspeed: AirspeedParams::default(),
            flow: FlowParams::default(),
            height: HeightParams::default(),
            wind: WindEstimateParams::default(),
            mag_field_ned_ut: crate::sensors::MagParams::default().field_ned_ut,
        }
    }
}

impl EstimatorParams {
    /// The estimator for `vskye-viz check`.
    pub fn describe(&self) -> String {
        let att = match self.attitude {
            AttitudeFilterKind::Paper => format!(
                "paper complementary (k_acc {} /s, k_mag {} /s, no bias estimate)",
                self.paper.k_acc, self.paper.k_mag
            ),
            AttitudeFilterKind::Aided => format!(
                "GNSS-aided Mahony (k_p {} /s, k_i {} /s², k_mag {} /s, GNSS window {} s, gravity gate {} g)",
                self.aided.k_p,
                self.aided.k_i,
                self.aided.k_mag,
                self.aided.gnss_window_s,
                self.aided.gravity_gate
            ),
        };
        let flow = if self.flow.synthetic_alpha {
            format!(
                "synthetic α from the normal specific force with a valid pitot ≥ {} m/s (smoothed τ {} s), else from the ground velocity",
                self.flow.min_airspeed_m_s, self.flow.tau_s
            )
        } else {
            "α and sideslip from the ground velocity (no wind estimate)".to_string()
        };
        let horizontal = match (self.nav.horizontal, self.nav.receiver) {
            (HorizontalNav::Complementary, _) => format!("GNSS τ {} s", self.nav.horizontal_tau_s),
            (HorizontalNav::ReceiverError, Some(r)) => format!(
                "velocity integrated, receiver error modelled (σ {} m, τ {} s)",
                r.sigma_m, r.tau_s
            ),
            (HorizontalNav::ReceiverError, None) => {
                "velocity integrated, receiver error modelled".to_string()
            }
        };
        format!(
            "  estimator: attitude {att}\n\
             \x20   nav: {horizontal} (+ velocity gain {} /s), baro τ {} s, assumed GNSS delay {} s\n\
             \x20   airspeed: pitot valid ≥ {} m/s and flow angle ≤ {}°, else ground speed along the nose\n\
             \x20   flow: {flow}\n\
             \x20   height: rangefinder less {} m clearance, tilt-corrected up to {}°, held {} s without a reading\n",
            self.nav.gnss_vel_gain,
            self.nav.vertical_tau_s,
            self.nav.gnss_delay_s,
            self.airspeed.min_valid_m_s,
            self.airspeed.max_flow_angle_deg,
            self.height.ground_clearance_m,
            self.height.max_tilt_deg,
            self.height.hold_s,
        )
    }
}

impl Validate for EstimatorParams {
    /// Every bad value as (dotted path, message).
    fn validate(&self, path: &str, out: &mut Problems) {
        crate::check_fields!(out, path, self; table[paper, aided, nav, airspeed, flow, height, wind]);
        crate::require!(
            out,
            path,
            self.mag_field_ned_ut,
            |f| f.iter().all(|x| x.is_finite()) && f[0].hypot(f[1]) > 1e-3,
            "must be finite with a horizontal component, got {f:?}"
        );
    }
}

/// How the estimator starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Init {
    /// Initial attitude; `None`: from the first control period's mean
    /// accelerometer (levelling) and magnetometer (heading).
    pub attitude: Option<UnitQuaternion<f64>>,
    /// Initial position, NED (m): the mission's start point (the pad is the
    /// origin); the baro reference is taken against it.
    pub p_ned: Vector3<f64>,
    /// Initial velocity, NED (m/s).
    pub v_ned: Vector3<f64>,
}

/// What the controllers read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Time of the last update (s).
    pub t_s: f64,
    /// False until the attitude is initialised; the other fields are then
    /// the initial values.
    pub valid: bool,
    /// Attitude body → NED.
    pub q: UnitQuaternion<f64>,
    /// Bias-corrected mean gyro rate of the period, body (rad/s).
    pub w_body: Vector3<f64>,
    /// Position, NED (m), from the navigation filter.
    pub p_ned: Vector3<f64>,
    /// Velocity, NED (m/s), from the navigation filter.
    pub v_ned: Vector3<f64>,
    /// Indicated airspeed from the pitot (m/s); see `airspeed_valid`.
    pub airspeed_m_s: f64,
    /// The pitot is read (true) or the still-air fallback is used (false).
    pub airspeed_valid: bool,
    /// Mean measured specific force of the period, body (m/s²).
    pub f_body: Vector3<f64>,
    /// Estimated gyro bias, body axes (rad/s).
    pub gyro_bias_body: Vector3<f64>,
    /// Estimated accelerometer bias, NED (m/s²).
    pub accel_bias_ned: Vector3<f64>,
    /// The aided filter used the GNSS tilt reference this step.
    pub gnss_aided: bool,
    /// Height above the ground (m) from the rangefinder, tilt-corrected
    /// (`height`); `None` (the validity flag) without a usable reading
    /// for `[estimator.height] hold_s`, or no rangefinder.
    pub height_agl_m: Option<f64>,
}

impl Estimate {
    /// Altitude above the pad (m) = −p_ned.z.
    pub fn altitude_m(&self) -> f64 {
        -self.p_ned.z
    }

    /// Velocity in body axes of the estimated attitude (m/s).
    pub fn v_body(&self) -> Vector3<f64> {
        self.q.inverse_transform_vector(&self.v_ned)
    }
}

/// The estimator.
#[derive(Debug, Clone)]
pub struct Estimator {
    p: EstimatorParams,
    att: AttitudeFilter,
    nav: NavFilter,
    height: HeightFilter,
    initialised: bool,
    /// Sums over the period: gyro·dt, accel·dt, dt.
    sum_gyro: Vector3<f64>,
    sum_accel: Vector3<f64>,
    sum_dt: f64,
    last_pitot: Option<PitotSample>,
    last_mag: Option<MagSample>,
    /// The wind estimate the pitot's flow angle is judged against (m/s,
    /// NED; `set_wind`), none without the wind laws.
    wind_ned: Option<Vector3<f64>>,
    est: Estimate,
    /// A dead-reckoned position and velocity (NED) the navigation filter
    /// fuses with the next fix instead of the fix's own (`aid_nav`).
    nav_aid: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Whether dead reckoning stood in for the receiver since the last fix:
    /// the first fix after it resets the horizontal state (`NavFilter::reset_to_fix`).
    dead_reckoning: bool,
}

impl Estimator {
    /// `p` must validate; `init` gives the start.
    pub fn new(p: &EstimatorParams, init: &Init) -> Self {
        let field = Vector3::from(p.mag_field_ned_ut);
        let q0 = init.attitude.unwrap_or_else(UnitQuaternion::identity);
        let att = AttitudeFilter::new(p.attitude, &p.paper, &p.aided, &field, q0);
        let nav = NavFilter::new(&p.nav, init.p_ned, init.v_ned);
        let est = Estimate {
            t_s: 0.0,
            valid: false,
            q: q0,
            w_body: Vector3::zeros(),
            p_ned: init.p_ned,
            v_ned: init.v_ned,
            airspeed_m_s: 0.0,
            airspeed_valid: false,
            f_body: Vector3::zeros(),
            gyro_bias_body: Vector3::zeros(),
            accel_bias_ned: Vector3::zeros(),
            gnss_aided: false,
            height_agl_m: None,
        };
        Self {
            p: p.clone(),
            att,
            nav,
            height: HeightFilter::new(&p.height),
            initialised: init.attitude.is_some(),
            sum_gyro: Vector3::zeros(),
            sum_accel: Vector3::zeros(),
            sum_dt: 0.0,
            last_pitot: None,
            last_mag: None,
            wind_ned: None,
            est,
            nav_aid: None,
            dead_reckoning: false,
        }
    }

    /// The wind estimate (m/s, NED) the next updates judge the pitot's
    /// flow angle against (`None`: the ground velocity's, still air).
    pub fn set_wind(&mut self, wind_ned: Option<Vector3<f64>>) {
        self.wind_ned = wind_ned;
    }

    /// Integrates one IMU sample (raw, or pre-averaged over `dt_s`).
    #[inline]
    pub fn push_imu(&mut self, s: &ImuSample) {
        self.sum_gyro += s.gyro_rad_s * s.dt_s;
        self.sum_accel += s.accel_m_s2 * s.dt_s;
        self.sum_dt += s.dt_s;
        if !self.initialised {
            return;
        }
        let f_ned = self.att.propagate(&s.gyro_rad_s, &s.accel_m_s2, s.dt_s);
        self.nav
            .propagate(&(f_ned + Vector3::new(0.0, 0.0, GRAVITY_M_S2)), s.dt_s);
    }

    /// Feeds the period's IMU samples (drained) and aiding samples (taken),
    /// then updates: call once per control step at time `t_s`.
    pub fn update(&mut self, t_s: f64, ts: f64, r: &mut Readings) -> &Estimate {
        for s in r.imu.drain(..) {
            self.push_imu(&s);
        }
        let (mag, baro, gnss, pitot) = (r.mag.take(), r.baro.take(), r.gnss.take(), r.pitot.take());
        let range = r.range.take();
        self.step(
            t_s,
            ts,
            mag.as_ref(),
            baro.as_ref(),
            gnss.as_ref(),
            pitot.as_ref(),
        );
        if self.est.valid {
            self.est.height_agl_m =
                self.height
                    .update(t_s, range.as_ref(), &self.est.q, &self.est.v_ned);
        }
        &self.est
    }

    /// The control-step update with the aiding samples that arrived in the
    /// period (`None`: nothing new). IMU samples must have been pushed.
    pub fn step(
        &mut self,
        t_s: f64,
        ts: f64,
        mag: Option<&MagSample>,
        baro: Option<&BaroSample>,
        gnss: Option<&GnssFix>,
        pitot: Option<&PitotSample>,
    ) -> &Estimate {
        if let Some(m) = mag {
            self.last_mag = Some(*m);
        }
        if let Some(p) = pitot {
            self.last_pitot = Some(*p);
        }
        let mean = (self.sum_dt > 0.0)
            .then(|| (self.sum_gyro / self.sum_dt, self.sum_accel / self.sum_dt));
        self.sum_gyro = Vector3::zeros();
        self.sum_accel = Vector3::zeros();
        self.sum_dt = 0.0;
        self.est.t_s = t_s;
        if !self.initialised {
            let (Some((_, f)), Some(m)) = (mean, self.last_mag) else {
                return &self.est;
            };
            let Some(q) = attitude::attitude_from_vectors(&f, &m.field_body_ut, &self.att.ref_h())
            else {
                return &self.est;
            };
            self.att.q = q;
            self.initialised = true;
        }
        let (w_mean, f_mean) = match mean {
            Some((g, f)) => (g - self.att.gyro_bias, Some(f)),
            None => (self.est.w_body, None),
        };
        let gnss_vel = gnss.map(|g| (g.t_s - self.p.nav.gnss_delay_s, g.v_ned));
        self.att.airspeed_aid_m_s =
            (self.dead_reckoning && gnss.is_none() && self.est.airspeed_valid)
                .then_some(self.est.airspeed_m_s);
        self.att.correct(
            t_s,
            ts,
            f_mean.as_ref(),
            mag.map(|m| &m.field_body_ut),
            gnss_vel,
            &w_mean,
        );
        if let Some(b) = baro {
            self.nav.fuse_baro(b.t_s, b.altitude_m);
        }
        if let Some(g) = gnss {
            if std::mem::take(&mut self.dead_reckoning) {
                self.nav.reset_to_fix(g.t_s, &g.p_ned, &g.v_ned);
            }
            self.nav.fuse_gnss(g.t_s, &g.p_ned, &g.v_ned);
        } else if let Some((p, v)) = self.nav_aid.take() {
            self.nav.fuse_aid(t_s + self.p.nav.gnss_delay_s, &p, &v);
        }
        self.nav.keep(t_s);
        let (airspeed_m_s, airspeed_valid) = airspeed::airspeed(
            &self.p.airspeed,
            self.last_pitot.as_ref(),
            &self.att.q,
            &self.nav.v_ned,
            self.wind_ned.as_ref(),
        );
        self.est = Estimate {
            t_s,
            valid: true,
            q: self.att.q,
            w_body: w_mean,
            p_ned: self.nav.p_ned,
            v_ned: self.nav.v_ned,
            airspeed_m_s,
            airspeed_valid,
            f_body: f_mean.unwrap_or(self.est.f_body),
            gyro_bias_body: self.att.gyro_bias,
            accel_bias_ned: self.nav.accel_bias_ned,
            gnss_aided: self.att.gnss_aided,
            height_agl_m: self.est.height_agl_m,
        };
        &self.est
    }

    /// At the next update without a fix, the navigation filter fuses
    /// `p_ned`, `v_ned` (valid now) as it would a fix: a dead reckoning
    /// standing in for a lost receiver (issue 21). The attitude filter
    /// does not see it: a velocity built on the estimated heading would
    /// feed the attitude's error back into its own tilt reference.
    pub fn aid_nav(&mut self, p_ned: Vector3<f64>, v_ned: Vector3<f64>) {
        self.nav_aid = Some((p_ned, v_ned));
        self.dead_reckoning = true;
    }

    /// Without GNSS in rotor-borne flight (issue 21): `true` holds the tilt
    /// on the gyros alone, the accelerometer not fused (it reads the
    /// thrust there, not the tilt), until called with `false`.
    pub fn hold_tilt_on_gyros(&mut self, hold: bool) {
        self.att.gyro_tilt = hold;
    }

    /// The estimate of the last update.
    pub fn estimate(&self) -> &Estimate {
        &self.est
    }

    /// The baro reference taken at the first sample (m), once known.
    pub fn baro_offset_m(&self) -> Option<f64> {
        self.nav.baro_offset_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::SensorsConfig;

    #[test]
    fn defaults_validate_and_bad_values_are_located() {
        crate::sensors::test_support::assert_problems_located(
            |p: &EstimatorParams| p.problems("estimator"),
            |p| {
                p.aided.k_p = -1.0;
                p.nav.vertical_tau_s = 0.0;
                p.flow.tau_s = -0.1;
                p.flow.min_airspeed_m_s = f64::NAN;
            },
            &[
                "estimator.aided.k_p",
                "estimator.nav.vertical_tau_s",
                "estimator.flow.min_airspeed_m_s",
                "estimator.flow.tau_s",
            ],
        );
    }

    #[test]
    fn parses_with_located_unknown_keys() {
        let p: EstimatorParams =
            toml::from_str("attitude = \"paper\"\n[paper]\nk_acc = 2.0\n").unwrap();
        assert_eq!(p.attitude, AttitudeFilterKind::Paper);
        assert_eq!(p.paper.k_acc, 2.0);
        let e = toml::from_str::<EstimatorParams>("[nav]\ntau = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("tau"), "{e}");
    }

    #[test]
    fn the_cost_figure_is_measured() {
        for average in [1, 5] {
            let sensors = SensorsConfig {
                imu_average: average,
                ..SensorsConfig::default()
            };
            let ns =
                control_period_cost_ns(&sensors, &EstimatorParams::default(), 1e-3, 0.02, 500, 5);
            eprintln!("sensors + estimator, IMU mean of {average}: {ns:.0} ns per 50 Hz period");
            assert!(ns.is_finite() && ns > 0.0);
        }
    }
}
