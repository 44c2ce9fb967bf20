//! Back-transition: fixed-wing flight → nose-down hover.
//!
//! PLACEHOLDER DOC (rewritten once measured).

use crate::aerodynamics::aero_loads;
use crate::fixed_wing::{Allocator, FixedWingController, FixedWingGains, FwMeasurement, FwRefs};
use crate::frames::{
    attitude_error_body, euler_from_quat, nose_tilt_from_down, quat_from_vertical, VerticalEuler,
};
use crate::mixer::Virtual;
use crate::params::Airframe;
use crate::pid::{Pid, PidGains};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Parameters of the back-transition (defaults designed for the V-Skye).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackTransitionParams {
    /// Decelerate: airspeed reference of the fixed-wing loops, as a
    /// multiple of the level-flight stall speed.
    pub decelerate_to_stall_ratio: f64,
    /// Brake (reverse the thrust and pitch down) once the airspeed is at or
    /// below this multiple of the stall speed.
    pub brake_at_stall_ratio: f64,
    /// Brake anyway after decelerating this long (s).
    pub max_decelerate_s: f64,
    /// Top rate of the pitch reference (deg/s) and its approach rate (1/s
    /// × the remaining angle), as in the forward transition.
    pub pitch_rate_deg_s: f64,
    pub pitch_approach_per_s: f64,
    /// Horizontal velocity → thrust tilt from straight down (vertical Euler
    /// θ_v forward, ψ_v sideways): gain (rad per m/s) and limit (deg).
    pub velocity_gain_rad_per_m_s: f64,
    /// Integral time of the velocity loops (s, 0 = none): holds the tilt a
    /// steady wind needs so that the ground speed goes to zero.
    pub velocity_ti_s: f64,
    pub max_brake_tilt_deg: f64,
    /// Attitude loops (per body axis, on the allocated plant θ̈ = a):
    /// closed-loop ω (rad/s) and ζ.
    pub attitude_omega_rad_s: f64,
    pub attitude_zeta: f64,
    /// Altitude hold by the collective while braking: ω (rad/s), ζ.
    pub altitude_omega_rad_s: f64,
    pub altitude_zeta: f64,
    /// Pulling collective throttle range |u4| while braking.
    pub min_pull_throttle: f64,
    pub max_pull_throttle: f64,
    /// Completion criterion (see the module doc).
    pub max_tilt_deg: f64,
    pub max_ground_speed_m_s: f64,
    pub max_vertical_speed_m_s: f64,
    pub max_rate_rad_s: f64,
    pub hold_s: f64,
}

impl Default for BackTransitionParams {
    fn default() -> Self {
        Self {
            decelerate_to_stall_ratio: 1.05,
            brake_at_stall_ratio: 1.1,
            max_decelerate_s: 10.0,
            pitch_rate_deg_s: 240.0,
            pitch_approach_per_s: 8.0,
            velocity_gain_rad_per_m_s: 0.25,
            velocity_ti_s: 2.0,
            max_brake_tilt_deg: 30.0,
            attitude_omega_rad_s: 10.0,
            attitude_zeta: 0.8,
            altitude_omega_rad_s: 2.0,
            altitude_zeta: 0.9,
            min_pull_throttle: 0.1,
            max_pull_throttle: 0.95,
            max_tilt_deg: 10.0,
            max_ground_speed_m_s: 0.3,
            max_vertical_speed_m_s: 0.1,
            max_rate_rad_s: 0.3,
            hold_s: 0.3,
        }
    }
}

impl BackTransitionParams {
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("decelerate_to_stall_ratio", self.decelerate_to_stall_ratio),
            ("brake_at_stall_ratio", self.brake_at_stall_ratio),
            ("max_decelerate_s", self.max_decelerate_s),
            ("pitch_rate_deg_s", self.pitch_rate_deg_s),
            ("pitch_approach_per_s", self.pitch_approach_per_s),
            ("velocity_gain_rad_per_m_s", self.velocity_gain_rad_per_m_s),
            ("max_brake_tilt_deg", self.max_brake_tilt_deg),
            ("attitude_omega_rad_s", self.attitude_omega_rad_s),
            ("attitude_zeta", self.attitude_zeta),
            ("altitude_omega_rad_s", self.altitude_omega_rad_s),
            ("altitude_zeta", self.altitude_zeta),
            ("max_tilt_deg", self.max_tilt_deg),
            ("max_ground_speed_m_s", self.max_ground_speed_m_s),
            ("max_vertical_speed_m_s", self.max_vertical_speed_m_s),
            ("max_rate_rad_s", self.max_rate_rad_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("back_transition.{name} must be > 0, got {v}"));
            }
        }
        if !(self.velocity_ti_s.is_finite() && self.velocity_ti_s >= 0.0) {
            return Err(format!(
                "back_transition.velocity_ti_s must be ≥ 0, got {}",
                self.velocity_ti_s
            ));
        }
        if !(self.hold_s.is_finite() && self.hold_s >= 0.0) {
            return Err(format!(
                "back_transition.hold_s must be ≥ 0, got {}",
                self.hold_s
            ));
        }
        if self.decelerate_to_stall_ratio < 1.0 {
            return Err(format!(
                "back_transition.decelerate_to_stall_ratio must be ≥ 1 (no stalled flight), got {}",
                self.decelerate_to_stall_ratio
            ));
        }
        if self.brake_at_stall_ratio < self.decelerate_to_stall_ratio {
            return Err(format!(
                "back_transition.brake_at_stall_ratio ({}) must be ≥ decelerate_to_stall_ratio ({})",
                self.brake_at_stall_ratio, self.decelerate_to_stall_ratio
            ));
        }
        if self.max_brake_tilt_deg >= 60.0 || self.max_tilt_deg >= 45.0 {
            return Err(format!(
                "back_transition.max_brake_tilt_deg must be < 60 and max_tilt_deg < 45, got {} and {}",
                self.max_brake_tilt_deg, self.max_tilt_deg
            ));
        }
        if !(self.min_pull_throttle > 0.0
            && self.min_pull_throttle < self.max_pull_throttle
            && self.max_pull_throttle <= 1.0)
        {
            return Err(format!(
                "back_transition: need 0 < min_pull_throttle ({}) < max_pull_throttle ({}) ≤ 1",
                self.min_pull_throttle, self.max_pull_throttle
            ));
        }
        Ok(())
    }
}

/// Where the back-transition is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackTransitionPhase {
    /// Fixed-wing loops slow the aircraft toward the stall speed.
    Decelerate,
    /// Thrust reversed (pulling), nose pitched down toward the hover.
    Brake,
    /// The completion criterion has held: hand over to the VTOL cascade.
    Done,
}

/// References of the back-transition.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BackTransitionRefs {
    /// Altitude to hold (m, = −z).
    pub altitude_m: f64,
    /// Bearing flown (rad from north): the course while decelerating and
    /// the hover heading φ_v at the end.
    pub bearing_rad: f64,
}

/// What the back-transition commanded, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackTransitionLog {
    pub phase: BackTransitionPhase,
    /// Attitude references (3-2-1, rad; roll and yaw are ill-defined near
    /// the nose-down attitude, where the vertical ones below are not).
    pub roll_ref: f64,
    pub pitch_ref: f64,
    pub yaw_ref: f64,
    /// Thrust-tilt references of the braking phase (vertical Euler, rad).
    pub theta_v_ref: f64,
    pub psi_v_ref: f64,
    /// Body-axis attitude error (rad) and angular-acceleration demand (rad/s²).
    pub attitude_error: Vector3<f64>,
    pub accel_demand: Vector3<f64>,
    /// Measured airspeed (m/s) and whether the completion criterion holds now.
    pub airspeed_m_s: f64,
    pub settled: bool,
    /// Time since the start (s).
    pub t: f64,
}

/// The back-transition controller.
#[derive(Debug, Clone)]
pub struct BackTransitionController {
    params: BackTransitionParams,
    af: Airframe,
    alloc: Allocator,
    fw: FixedWingController,
    ts: f64,
    stall_m_s: f64,
    att: [Pid; 3],
    alt: Pid,
    /// Forward and sideways ground velocity → θ_v, ψ_v references.
    vel: [Pid; 2],
    phase: BackTransitionPhase,
    t: f64,
    brake_at: Option<f64>,
    pitch_ref: Option<f64>,
    settled_since: Option<f64>,
    u_prev: Virtual,
}

impl BackTransitionController {
    /// `fw_gains` are the fixed-wing loops that fly the deceleration; `ts`
    /// the control period.
    pub fn new(
        af: &Airframe,
        params: &BackTransitionParams,
        fw_gains: &FixedWingGains,
        ts: f64,
    ) -> Self {
        let (w, z) = (params.attitude_omega_rad_s, params.attitude_zeta);
        let lim = 400.0;
        let att = PidGains::new(w * w, 0.0, 2.0 * z / w, -lim, lim);
        let (w, z) = (params.altitude_omega_rad_s, params.altitude_zeta);
        let g = af.gravity_m_s2;
        let alt = PidGains::new(w * w, 0.0, 2.0 * z / w, -g, g).d_on_measurement();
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
            alloc: Allocator::new(af),
            fw: FixedWingController::new(af, fw_gains, ts),
            ts,
            stall_m_s: af.stall_speed_m_s(),
            att: [Pid::new(att, ts), Pid::new(att, ts), Pid::new(att, ts)],
            alt: Pid::new(alt, ts),
            vel: [Pid::new(vel, ts), Pid::new(vel, ts)],
            phase: BackTransitionPhase::Decelerate,
            t: 0.0,
            brake_at: None,
            pitch_ref: None,
            settled_since: None,
            u_prev: Virtual::default(),
        }
    }

    pub fn phase(&self) -> BackTransitionPhase {
        self.phase
    }

    /// Time (s from the start) at which the braking began.
    pub fn brake_at_s(&self) -> Option<f64> {
        self.brake_at
    }

    /// Starts the back-transition from the measured state with the virtual
    /// inputs currently applied (e.g. the fixed-wing trim).
    pub fn start(&mut self, u_now: &Virtual, m: &FwMeasurement) {
        self.u_prev = *u_now;
        self.t = 0.0;
        self.brake_at = None;
        self.pitch_ref = None;
        self.settled_since = None;
        self.att.iter_mut().for_each(Pid::reset);
        self.alt.reset();
        self.vel.iter_mut().for_each(Pid::reset);
        self.fw.preload(u_now, m);
        self.phase = BackTransitionPhase::Decelerate;
    }

    pub fn update(
        &mut self,
        r: &BackTransitionRefs,
        m: &FwMeasurement,
    ) -> (Virtual, bool, BackTransitionLog) {
        let p = self.params.clone();
        let s = &m.state;
        let q = s.attitude();
        let e = euler_from_quat(&q);
        let v_ned = s.v_ned();
        let h = -s.p_ned.z;

        if self.phase == BackTransitionPhase::Decelerate
            && (m.airspeed_m_s <= p.brake_at_stall_ratio * self.stall_m_s
                || self.t >= p.max_decelerate_s)
        {
            self.phase = BackTransitionPhase::Brake;
            self.brake_at = Some(self.t);
            self.pitch_ref = Some(e.pitch);
            self.alt.reset();
            self.vel.iter_mut().for_each(Pid::reset);
            self.att.iter_mut().for_each(Pid::reset);
        }

        let mut log = BackTransitionLog {
            phase: self.phase,
            roll_ref: 0.0,
            pitch_ref: 0.0,
            yaw_ref: r.bearing_rad,
            theta_v_ref: 0.0,
            psi_v_ref: 0.0,
            attitude_error: Vector3::zeros(),
            accel_demand: Vector3::zeros(),
            airspeed_m_s: m.airspeed_m_s,
            settled: false,
            t: self.t,
        };

        let u = match self.phase {
            BackTransitionPhase::Decelerate => {
                let out = self.fw.update(
                    &FwRefs {
                        altitude_m: r.altitude_m,
                        airspeed_m_s: p.decelerate_to_stall_ratio * self.stall_m_s,
                        bearing_rad: r.bearing_rad,
                    },
                    m,
                );
                log.roll_ref = out.roll_ref;
                log.pitch_ref = out.pitch_ref;
                log.yaw_ref = out.yaw_ref;
                log.attitude_error = out.attitude_error;
                log.accel_demand = out.accel_demand;
                out.u
            }
            BackTransitionPhase::Brake | BackTransitionPhase::Done => {
                // Thrust tilt from the horizontal velocity in the heading
                // frame: +θ_v tilts the pulling thrust backwards, +ψ_v to the
                // left, so both brake.
                let (sb, cb) = r.bearing_rad.sin_cos();
                let v_fwd = cb * v_ned.x + sb * v_ned.y;
                let v_lat = -sb * v_ned.x + cb * v_ned.y;
                let theta_v_cmd = self.vel[0].update(v_fwd, 0.0);
                // Pitch reference (3-2-1) slewed toward −90° + θ_v.
                let target = theta_v_cmd - FRAC_PI_2;
                let max_step = p.pitch_rate_deg_s.to_radians() * self.ts;
                let prev = self.pitch_ref.unwrap_or(e.pitch);
                let step =
                    ((target - prev) * p.pitch_approach_per_s * self.ts).clamp(-max_step, max_step);
                let pitch_ref = prev + step;
                self.pitch_ref = Some(pitch_ref);
                let theta_v_ref = pitch_ref + FRAC_PI_2;
                // Sideways tilt only once the nose is well down (in level
                // flight ψ_v would be a yaw, i.e. sideslip).
                let w_lat = ((FRAC_PI_2 - theta_v_ref.abs()) / (FRAC_PI_2 / 2.0)).clamp(0.0, 1.0);
                let psi_v_ref = w_lat * self.vel[1].update(v_lat, 0.0);
                let q_ref = quat_from_vertical(VerticalEuler {
                    phi_v: r.bearing_rad,
                    theta_v: theta_v_ref,
                    psi_v: psi_v_ref,
                });
                let err = attitude_error_body(&q, &q_ref);
                let accel = Vector3::new(
                    self.att[0].update(err.x, 0.0),
                    self.att[1].update(err.y, 0.0),
                    self.att[2].update(err.z, 0.0),
                );

                // Collective: the pulling thrust (along −X_B tilted by λ)
                // supplies what the wing does not of m(g + a_up). The wing's
                // share is estimated from the model in still air.
                let a_up = self.alt.update(r.altitude_m, h);
                let aero = aero_loads(&self.af, &s.v_body, &q, &Vector3::zeros());
                let aero_up = -(q * aero.force_body).z;
                let lambda = -self.u_prev.u2 / 2.0;
                let axis = q * Vector3::new(lambda.cos(), 0.0, -lambda.sin());
                // Upward force per unit pulling |u4| (both rotors).
                let up_per_pull = 2.0 * self.af.k_thrust_n * axis.z;
                let need = self.af.mass_kg * (self.af.gravity_m_s2 + a_up) - aero_up;
                let pull = if up_per_pull > 1e-3 {
                    (need / up_per_pull).clamp(p.min_pull_throttle, p.max_pull_throttle)
                } else {
                    p.max_pull_throttle
                };
                let u4 = -pull;
                let u = self.alloc.allocate(&accel, u4, &self.u_prev, 0.03);
                let er = euler_from_quat(&q_ref);
                log.roll_ref = er.roll;
                log.pitch_ref = er.pitch;
                log.yaw_ref = er.yaw;
                log.theta_v_ref = theta_v_ref;
                log.psi_v_ref = psi_v_ref;
                log.attitude_error = err;
                log.accel_demand = accel;
                u
            }
        };

        let settled = self.phase != BackTransitionPhase::Decelerate
            && nose_tilt_from_down(&q) <= p.max_tilt_deg.to_radians()
            && v_ned.x.hypot(v_ned.y) <= p.max_ground_speed_m_s
            && v_ned.z.abs() <= p.max_vertical_speed_m_s
            && s.w_body.norm() <= p.max_rate_rad_s;
        if settled {
            let since = *self.settled_since.get_or_insert(self.t);
            if self.t - since >= p.hold_s - 1e-9 {
                self.phase = BackTransitionPhase::Done;
            }
        } else if self.phase != BackTransitionPhase::Done {
            self.settled_since = None;
        }
        log.settled = settled;
        log.phase = self.phase;
        self.u_prev = u;
        self.t += self.ts;
        (u, self.phase == BackTransitionPhase::Done, log)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Plant, State};
    use crate::fixed_wing::tests::{DT, SUBSTEPS};
    use crate::frames::vertical_from_quat;
    use crate::frames::wrap_pi;
    use crate::mixer::mix;
    use crate::trim::level_trim;
    use crate::vtol::{VtolController, VtolGains, VtolMeasurement, VtolRefs};
    use nalgebra::UnitQuaternion;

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

    thread_local!(static SPEED: std::cell::Cell<f64> = const { std::cell::Cell::new(15.0) });
    /// What a back-transition run measured.
    #[derive(Debug, Default)]
    struct Outcome {
        /// Brake start and completion (s from the start).
        brake_at: Option<f64>,
        done_at: Option<f64>,
        /// Largest |altitude − 200 m| and lowest altitude up to completion (m).
        alt_dev: f64,
        min_alt: f64,
        /// Horizontal distance from the start and from the brake point to
        /// where it ended (m), and the largest distance off the bearing line.
        dist_from_start: f64,
        dist_from_brake: f64,
        lateral: f64,
        /// At completion: vertical Euler angles (rad), heading error (rad),
        /// speed (m/s), body rates (rad/s), collective u4.
        end_theta_v: f64,
        end_psi_v: f64,
        end_heading_err: f64,
        end_speed: f64,
        end_rate: f64,
        end_u4: f64,
        end_alt: f64,
        /// VTOL hold after the hand-over: largest distance from the end
        /// position (m), largest |θ_v|, |ψ_v| (rad), heading error (rad),
        /// largest step of u4 over the first control step.
        hold_dev: f64,
        hold_tilt: f64,
        hold_heading_err: f64,
        hold_u4_jump: f64,
    }

    /// Trimmed level flight at 15 m/s, 200 m, flying `bearing`; the
    /// back-transition (real Plant, 1 ms RK4, 50 Hz control, actuators
    /// held), then `hold_s` of VTOL hover at the end position.
    fn run(
        af: &Airframe,
        params: &BackTransitionParams,
        bearing: f64,
        hold_s: f64,
        print: bool,
    ) -> Outcome {
        run_wind(af, params, bearing, hold_s, print, Vector3::zeros())
    }

    fn run_wind(
        af: &Airframe,
        params: &BackTransitionParams,
        bearing: f64,
        hold_s: f64,
        print: bool,
        wind: Vector3<f64>,
    ) -> Outcome {
        let (mut plant, u0) = trimmed_plant(af, bearing, SPEED.with(|c| c.get()));
        plant.wind_ned = wind;
        let gains = FixedWingGains::tuned(af).unwrap();
        let mut bt = BackTransitionController::new(af, params, &gains, 0.02);
        bt.start(&u0, &FwMeasurement::new(af, &plant.state, &plant.wind_ned));
        let refs = BackTransitionRefs {
            altitude_m: 200.0,
            bearing_rad: bearing,
        };
        let along = Vector3::new(bearing.cos(), bearing.sin(), 0.0);
        let across = Vector3::new(-bearing.sin(), bearing.cos(), 0.0);
        let mut o = Outcome {
            min_alt: f64::INFINITY,
            ..Default::default()
        };
        let mut brake_p = None;
        let mut u_end = Virtual::default();
        let steps = (20.0 / (DT * SUBSTEPS as f64)).round() as usize;
        for k in 0..steps {
            let t = k as f64 * DT * SUBSTEPS as f64;
            let m = FwMeasurement::new(af, &plant.state, &plant.wind_ned);
            let (u, done, log) = bt.update(&refs, &m);
            let s = plant.state;
            let h = -s.p_ned.z;
            o.alt_dev = o.alt_dev.max((h - 200.0).abs());
            o.min_alt = o.min_alt.min(h);
            o.lateral = o.lateral.max(s.p_ned.dot(&across).abs());
            if log.phase != BackTransitionPhase::Decelerate && brake_p.is_none() {
                brake_p = Some(s.p_ned);
                o.brake_at = bt.brake_at_s();
            }
            if print && (k % 5 == 0 || done) {
                let e = euler_from_quat(&s.attitude());
                let v = vertical_from_quat(&s.attitude());
                let vn = s.v_ned();
                println!(
                    "t {t:5.2} {:?} h {:7.2} x {:6.2} V {:5.2} vn ({:5.2},{:5.2},{:5.2}) pitch {:6.1} ref {:6.1} thv {:5.1} psv {:5.1} phv {:5.1} u ({:5.2},{:5.2},{:5.2},{:5.2}) alpha {:6.1}",
                    log.phase, h, s.p_ned.dot(&along), m.airspeed_m_s, vn.x, vn.y, vn.z,
                    e.pitch.to_degrees(), log.pitch_ref.to_degrees(), v.theta_v.to_degrees(), v.psi_v.to_degrees(), v.phi_v.to_degrees(),
                    u.u1, u.u2, u.u3, u.u4, plant.loads().aero.alpha.to_degrees()
                );
            }
            if done {
                o.done_at = Some(t);
                let v = vertical_from_quat(&s.attitude());
                o.end_theta_v = v.theta_v;
                o.end_psi_v = v.psi_v;
                o.end_heading_err = wrap_pi(v.phi_v - bearing);
                o.end_speed = s.v_ned().norm();
                o.end_rate = s.w_body.norm();
                o.end_u4 = u.u4;
                o.end_alt = h;
                let d = s.p_ned.xy();
                o.dist_from_start = d.norm();
                o.dist_from_brake = (d - brake_p.unwrap().xy()).norm();
                u_end = u;
                break;
            }
            let cmd = mix(&u);
            for _ in 0..SUBSTEPS {
                plant.step(&cmd, DT);
            }
            assert!(
                plant.state.is_finite() && !plant.crashed,
                "flight ended at t = {t}"
            );
        }
        if o.done_at.is_none() || hold_s <= 0.0 {
            return o;
        }
        // Hand-over: tuned VTOL cascade holding the end position and the
        // bearing as heading, its vertical-speed integrator at the end u4.
        let mut vtol = VtolController::new(&VtolGains::tuned(af), 0.02);
        vtol.preload_collective(u_end.u4);
        let vrefs = VtolRefs {
            p_ned: plant.state.p_ned,
            vz_ff: 0.0,
            v_ff_ned: Vector3::zeros(),
            heading: bearing,
        };
        let steps = (hold_s / (DT * SUBSTEPS as f64)).round() as usize;
        for k in 0..steps {
            let s = plant.state;
            let vertical = vertical_from_quat(&s.attitude());
            let vm = VtolMeasurement {
                p_ned: s.p_ned,
                v_ned: s.v_ned(),
                vertical,
                w_body: s.w_body,
            };
            let out = vtol.update(&vrefs, &vm);
            if k == 0 {
                o.hold_u4_jump = (out.u.u4 - u_end.u4).abs();
            }
            o.hold_dev = o.hold_dev.max((s.p_ned - vrefs.p_ned).norm());
            o.hold_tilt = o
                .hold_tilt
                .max(vertical.theta_v.abs())
                .max(vertical.psi_v.abs());
            o.hold_heading_err = o
                .hold_heading_err
                .max(wrap_pi(vertical.phi_v - bearing).abs());
            let cmd = mix(&out.u);
            for _ in 0..SUBSTEPS {
                plant.step(&cmd, DT);
            }
            assert!(plant.state.is_finite() && !plant.crashed);
        }
        o
    }

    #[test]
    fn explore2() {
        for v in [11.0, 12.0, 20.0, 25.0] {
            SPEED.with(|c| c.set(v));
            let af = Airframe::default();
            let o = run_wind(&af, &BackTransitionParams::default(), 0.0, 20.0, false, Vector3::zeros());
            println!("speed {v}: {o:?}");
        }
    }
    #[test]
    fn explore() {
        for (rev, b, w) in [(0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.0, 0.0, 1.5), (0.0, 0.0, -1.5), (0.0, FRAC_PI_2, 1.5)] {
            let af = Airframe { reversal_time_s: rev, ..Airframe::default() };
            let o = run_wind(&af, &BackTransitionParams::default(), b, 20.0, w != 0.0, Vector3::new(-w, 0.0, 0.0));
            println!("rev {rev} bearing {b} wind {w}: {o:?}");
        }
    }
}
