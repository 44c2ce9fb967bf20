//! The non-linear 6-DoF rigid-body model (vskye-model.md §2) and its
//! fixed-step RK4 integration with ground contact.
//!
//! `derivative` is a pure function of state and inputs; `Plant` adds the
//! integrator, the actuator dynamics and the ground, which are the only
//! stateful parts.

use crate::aerodynamics::{aero_loads, AeroState};
use crate::frames::nose_tilt_from_down;
use crate::params::Airframe;
use crate::rotors::{rotor_loads, ActuatorDynamics, Actuators, RotorLoads};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

mod model;
pub use model::{FlatState, FlightModel};

/// Rigid-body state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// CG position in NED (m).
    pub p_ned: Vector3<f64>,
    /// CG velocity in body axes (m/s): (u, v, w).
    pub v_body: Vector3<f64>,
    /// Attitude, scalar first, body → NED. Kept unit by renormalisation.
    pub q: Quaternion<f64>,
    /// Angular rate in body axes (rad/s): (p, q, r).
    pub w_body: Vector3<f64>,
}

impl State {
    /// The attitude as a unit quaternion (body → NED), normalised here so
    /// that a drifted `q` still rotates without scaling.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(self.q)
    }

    /// Velocity in NED (m/s).
    pub fn v_ned(&self) -> Vector3<f64> {
        self.attitude() * self.v_body
    }

    /// No component is NaN or infinite (the simulation's blow-up check).
    pub fn is_finite(&self) -> bool {
        self.p_ned.iter().all(|x| x.is_finite())
            && self.v_body.iter().all(|x| x.is_finite())
            && self.q.coords.iter().all(|x| x.is_finite())
            && self.w_body.iter().all(|x| x.is_finite())
    }
}

/// Inertia tensor in body axes (symmetry plane Y_B = 0).
pub fn inertia(af: &Airframe) -> Matrix3<f64> {
    Matrix3::new(af.ixx, 0.0, -af.ixz, 0.0, af.iyy, 0.0, -af.ixz, 0.0, af.izz)
}

/// Everything acting on the body at one instant, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loads {
    /// Total force: gravity, rotors and aerodynamics (N, body axes).
    pub force_body: Vector3<f64>,
    /// Total moment about the CG (N·m, body axes).
    pub moment_body: Vector3<f64>,
    /// The aerodynamic part, with the air data it was computed from.
    pub aero: AeroState,
}

/// Total force and moment on the body (body axes).
pub fn loads(af: &Airframe, s: &State, act: &Actuators, wind_ned: &Vector3<f64>) -> Loads {
    loads_with_rotor(af, s, rotor_loads(af, act), wind_ned)
}

/// `loads` with the rotor force and moment already known.
fn loads_with_rotor(
    af: &Airframe,
    s: &State,
    (f_rotor, m_rotor): (Vector3<f64>, Vector3<f64>),
    wind_ned: &Vector3<f64>,
) -> Loads {
    let q = s.attitude();
    let gravity_body =
        q.inverse_transform_vector(&Vector3::new(0.0, 0.0, af.mass_kg * af.gravity_m_s2));
    let aero = aero_loads(af, &s.v_body, &q, wind_ned);
    Loads {
        force_body: gravity_body + f_rotor + aero.force_body,
        moment_body: m_rotor + aero.moment_body,
        aero,
    }
}

/// Time derivative of the state: Newton-Euler in body axes,
/// `q̇ = ½ q ⊗ (0, ω)`, `ṗ = R(q) v_B`.
pub fn derivative(af: &Airframe, s: &State, act: &Actuators, wind_ned: &Vector3<f64>) -> State {
    State::from_flat(&FlightModel::new(af, act, wind_ned).derivative(&s.to_flat()))
}

/// One classical RK4 step with the inputs held, then renormalisation.
pub fn rk4_step(
    af: &Airframe,
    s: &State,
    act: &Actuators,
    wind_ned: &Vector3<f64>,
    dt: f64,
) -> State {
    State::from_flat(&FlightModel::new(af, act, wind_ned).rk4(&s.to_flat(), dt))
}

/// What the ground did during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GroundEvent {
    /// Left the ground: thrust exceeded weight.
    LiftOff,
    /// Touched down at this Earth-down speed (m/s) and nose tilt (rad).
    Touchdown {
        /// Earth-down speed at contact (m/s).
        speed_m_s: f64,
        /// Nose tilt from straight down at contact (rad).
        tilt_rad: f64,
    },
    /// Touched down too fast or too far from nose-down.
    Crash {
        /// Earth-down speed at contact (m/s).
        speed_m_s: f64,
        /// Nose tilt from straight down at contact (rad).
        tilt_rad: f64,
    },
}

/// The simulated aircraft: state, actuators and ground contact.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The airframe's parameters.
    pub af: Airframe,
    /// The rigid-body state.
    pub state: State,
    /// The actuators' lags and rate limits, and the positions they reached.
    pub actuators: ActuatorDynamics,
    /// Resting on the ground (held in place until thrust exceeds weight).
    pub on_ground: bool,
    /// The flight is lost: the plant no longer steps.
    pub crashed: bool,
    /// The wind at the aircraft (m/s, NED), held over a step.
    pub wind_ned: Vector3<f64>,
    /// The integrator's model, with the actuators and wind it was last
    /// given (refreshed when either changes).
    model: (FlightModel, Actuators, Vector3<f64>),
}

impl Plant {
    /// A plant at `state` with actuators at rest at `act`, in still air.
    pub fn new(af: Airframe, state: State, on_ground: bool, act: Actuators) -> Self {
        let model = (
            FlightModel::new(&af, &act, &Vector3::zeros()),
            act,
            Vector3::zeros(),
        );
        Self {
            af,
            state,
            actuators: ActuatorDynamics::new(act),
            on_ground,
            crashed: false,
            wind_ned: Vector3::zeros(),
            model,
        }
    }

    fn rk4(&mut self, act: &Actuators, dt: f64) -> State {
        self.refresh_model(act);
        State::from_flat(&self.model.0.rk4(&self.state.to_flat(), dt))
    }

    /// Brings the integrator's model up to the actuators and the wind.
    fn refresh_model(&mut self, act: &Actuators) {
        let (model, held, wind) = &mut self.model;
        if held != act {
            model.set_actuators(&self.af, act);
            *held = *act;
        }
        if *wind != self.wind_ned {
            model.set_wind(&self.wind_ned);
            *wind = self.wind_ned;
        }
    }

    /// Current loads with the actual actuator positions.
    pub fn loads(&self) -> Loads {
        let r = self.rotor_loads();
        loads_with_rotor(
            &self.af,
            &self.state,
            (r.force_body, r.moment_body),
            &self.wind_ned,
        )
    }

    /// The rotors' loads at the actual actuator positions (from the
    /// integrator's model when it holds those).
    pub(crate) fn rotor_loads(&self) -> RotorLoads {
        let (model, held, _) = &self.model;
        if *held == self.actuators.actual {
            model.rotor
        } else {
            RotorLoads::new(&self.af, &self.actuators.actual)
        }
    }

    /// Advances by up to `n` steps of `dt` with actuator command `cmd`,
    /// stopping after a step that has a ground event. Returns the steps
    /// taken and the event. Same result as `n` calls of `step`; airborne
    /// with ideal actuators (the common case) the state stays in the
    /// integrator's flat form between steps.
    pub(crate) fn step_many(
        &mut self,
        cmd: &Actuators,
        dt: f64,
        n: u32,
    ) -> (u32, Option<GroundEvent>) {
        let mut done = 0;
        if self.af.ideal_actuators() && !self.on_ground && !self.crashed {
            // Ideal actuators reach the command at once.
            self.actuators.step(&self.af, &cmd.clamped(&self.af), dt);
            let act = self.actuators.actual;
            self.refresh_model(&act);
            // Up to ground contact; `step` below redoes that step in full.
            let (x, steps) = self
                .model
                .0
                .steps_above_ground(&self.state.to_flat(), dt, n);
            done = steps;
            self.state = State::from_flat(&x);
        }
        while done < n {
            let ev = self.step(cmd, dt);
            done += 1;
            if ev.is_some() {
                return (done, ev);
            }
        }
        (done, None)
    }

    /// Advances by `dt` with actuator command `cmd`. The ground is the plane
    /// z = 0 acting on the CG: a step that would end below it ends on it with
    /// the velocity into the ground removed.
    pub fn step(&mut self, cmd: &Actuators, dt: f64) -> Option<GroundEvent> {
        if self.crashed {
            return None;
        }
        self.actuators.step(&self.af, &cmd.clamped(&self.af), dt);
        let act = self.actuators.actual;
        if self.on_ground {
            let f_ned = self.state.attitude() * self.loads().force_body;
            if f_ned.z >= 0.0 {
                return None;
            }
            self.on_ground = false;
            let next = self.rk4(&act, dt);
            self.state = next;
            self.state.p_ned.z = self.state.p_ned.z.min(0.0);
            return Some(GroundEvent::LiftOff);
        }
        let next = self.rk4(&act, dt);
        self.state = next;
        // NaN is not contact: the caller's finiteness check reports it.
        if self.state.p_ned.z <= 0.0 || self.state.p_ned.z.is_nan() {
            return None;
        }
        // Contact: end the step on the ground.
        let q = self.state.attitude();
        let v_ned = q * self.state.v_body;
        let speed_m_s = v_ned.z.max(0.0);
        let tilt_rad = nose_tilt_from_down(&q);
        self.state.p_ned.z = 0.0;
        if speed_m_s > self.af.crash_speed_m_s || tilt_rad > self.af.crash_tilt_deg.to_radians() {
            let mut v = v_ned;
            v.z = 0.0;
            self.state.v_body = q.inverse_transform_vector(&v);
            self.crashed = true;
            return Some(GroundEvent::Crash {
                speed_m_s,
                tilt_rad,
            });
        }
        // A survivable touchdown: the gear and friction bring it to rest.
        self.state.v_body = Vector3::zeros();
        self.state.w_body = Vector3::zeros();
        self.on_ground = true;
        Some(GroundEvent::Touchdown {
            speed_m_s,
            tilt_rad,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::q_nose_down;

    fn hover_state() -> State {
        State {
            p_ned: Vector3::new(0.0, 0.0, -200.0),
            v_body: Vector3::zeros(),
            q: q_nose_down().into_inner(),
            w_body: Vector3::zeros(),
        }
    }

    /// The AVX build of the integrator must not change a single bit.
    #[test]
    fn every_integrator_build_gives_the_same_bits() {
        let af = Airframe::default();
        let h = af.hover_throttle();
        let act = Actuators {
            delta_r: -1.1 * h,
            delta_l: -0.9 * h,
            lambda_r: 0.2,
            lambda_l: -0.1,
        };
        let q = hover_state().q;
        let starts: [[f64; 6]; 4] = [
            [0.1, 0.2, 2.0, 0.3, -0.2, 0.1],
            [-1.5, 0.1, 0.2, 0.0, 0.0, 0.0],
            [15.0, 0.1, 0.8, 1.5, -2.0, 0.7],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        for wind in [Vector3::zeros(), Vector3::new(3.0, -2.0, 0.5)] {
            let model = FlightModel::new(&af, &act, &wind);
            for v in starts {
                let x: FlatState = [
                    0.0, 0.0, -500.0, v[0], v[1], v[2], q.w, q.i, q.j, q.k, v[3], v[4], v[5],
                ];
                let (a, na) = model.steps_above_ground(&x, 1e-3, 3000);
                let (b, nb) = model.steps_above_ground_portable(&x, 1e-3, 3000);
                assert_eq!(na, nb);
                assert!(a.iter().all(|c| c.is_finite()));
                assert!(
                    a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn nose_down_hover_is_an_equilibrium() {
        let af = Airframe::default();
        let h = af.hover_throttle();
        assert!((h - 0.374597).abs() < 1e-6);
        let d = derivative(
            &af,
            &hover_state(),
            &Actuators::hover(&af),
            &Vector3::zeros(),
        );
        assert!(d.v_body.norm() < 1e-9, "{:?}", d.v_body);
        assert!(d.w_body.norm() < 1e-9, "{:?}", d.w_body);
    }
}
