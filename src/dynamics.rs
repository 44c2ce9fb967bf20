//! The non-linear 6-DoF rigid-body model (vskye-model.md §2) and its
//! fixed-step RK4 integration with ground contact.
//!
//! `derivative` is a pure function of state and inputs; `Plant` adds the
//! integrator, the actuator dynamics and the ground, which are the only
//! stateful parts.

use crate::aerodynamics::{aero_from_air_velocity, aero_loads, AeroState};
use crate::frames::nose_tilt_from_down;
use crate::params::Airframe;
use crate::rotors::{rotor_loads, ActuatorDynamics, Actuators};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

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
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(self.q)
    }

    /// Velocity in NED (m/s).
    pub fn v_ned(&self) -> Vector3<f64> {
        self.attitude() * self.v_body
    }

    fn axpy(&self, k: f64, d: &State) -> State {
        State {
            p_ned: self.p_ned + d.p_ned * k,
            v_body: self.v_body + d.v_body * k,
            q: self.q + d.q * k,
            w_body: self.w_body + d.w_body * k,
        }
    }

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
    pub force_body: Vector3<f64>,
    pub moment_body: Vector3<f64>,
    pub aero: AeroState,
}

/// Total force and moment on the body (body axes).
pub fn loads(af: &Airframe, s: &State, act: &Actuators, wind_ned: &Vector3<f64>) -> Loads {
    let q = s.attitude();
    let gravity_body =
        q.inverse_transform_vector(&Vector3::new(0.0, 0.0, af.mass_kg * af.gravity_m_s2));
    let (f_rotor, m_rotor) = rotor_loads(af, act);
    let aero = aero_loads(af, &s.v_body, &q, wind_ned);
    Loads {
        force_body: gravity_body + f_rotor + aero.force_body,
        moment_body: m_rotor + aero.moment_body,
        aero,
    }
}

/// Constant parts of one integration step: the inertia and the rotor
/// loads, which depend only on the held actuator positions.
struct StepInputs<'a> {
    af: &'a Airframe,
    j: &'a Matrix3<f64>,
    j_inv: &'a Matrix3<f64>,
    f_rotor_body: Vector3<f64>,
    m_rotor_body: Vector3<f64>,
    wind_ned: &'a Vector3<f64>,
}

/// Body → NED rotation matrix of a quaternion that need not be exactly
/// unit (RK4 stages drift by O(dt²)): scaled by 1/|q|², which equals
/// normalising first, without a square root.
fn rotation_matrix(q: &Quaternion<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let s = 2.0 / (w * w + x * x + y * y + z * z);
    let (xx, yy, zz) = (x * x * s, y * y * s, z * z * s);
    let (xy, xz, yz) = (x * y * s, x * z * s, y * z * s);
    let (wx, wy, wz) = (w * x * s, w * y * s, w * z * s);
    Matrix3::new(
        1.0 - yy - zz,
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - xx - zz,
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - xx - yy,
    )
}

fn derivative_fast(c: &StepInputs, s: &State) -> State {
    let r = rotation_matrix(&s.q);
    let af = c.af;
    // Rᵀ (0, 0, m g): the third row of R, scaled.
    let gravity_body =
        Vector3::new(r[(2, 0)], r[(2, 1)], r[(2, 2)]) * (af.mass_kg * af.gravity_m_s2);
    let v_air_body = if *c.wind_ned == Vector3::zeros() {
        s.v_body
    } else {
        s.v_body - r.transpose() * c.wind_ned
    };
    let aero = aero_from_air_velocity(af, &v_air_body);
    let force = gravity_body + c.f_rotor_body + aero.force_body;
    let moment = c.m_rotor_body + aero.moment_body;
    let w = s.w_body;
    State {
        p_ned: r * s.v_body,
        v_body: force / af.mass_kg - w.cross(&s.v_body),
        q: s.q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5,
        w_body: c.j_inv * (moment - w.cross(&(c.j * w))),
    }
}

/// Time derivative of the state: Newton-Euler in body axes,
/// `q̇ = ½ q ⊗ (0, ω)`, `ṗ = R(q) v_B`.
pub fn derivative(
    af: &Airframe,
    j: &Matrix3<f64>,
    j_inv: &Matrix3<f64>,
    s: &State,
    act: &Actuators,
    wind_ned: &Vector3<f64>,
) -> State {
    let (f_rotor_body, m_rotor_body) = rotor_loads(af, act);
    derivative_fast(
        &StepInputs {
            af,
            j,
            j_inv,
            f_rotor_body,
            m_rotor_body,
            wind_ned,
        },
        s,
    )
}

/// One classical RK4 step with the inputs held, then renormalisation.
pub fn rk4_step(
    af: &Airframe,
    j: &Matrix3<f64>,
    j_inv: &Matrix3<f64>,
    s: &State,
    act: &Actuators,
    wind_ned: &Vector3<f64>,
    dt: f64,
) -> State {
    rk4_with_rotor_loads(af, j, j_inv, s, rotor_loads(af, act), wind_ned, dt)
}

/// RK4 with the rotor loads (body force, moment) given: they depend only on
/// the actuators, which the plant holds for many steps.
fn rk4_with_rotor_loads(
    af: &Airframe,
    j: &Matrix3<f64>,
    j_inv: &Matrix3<f64>,
    s: &State,
    (f_rotor_body, m_rotor_body): (Vector3<f64>, Vector3<f64>),
    wind_ned: &Vector3<f64>,
    dt: f64,
) -> State {
    let c = StepInputs {
        af,
        j,
        j_inv,
        f_rotor_body,
        m_rotor_body,
        wind_ned,
    };
    let k1 = derivative_fast(&c, s);
    let k2 = derivative_fast(&c, &s.axpy(dt / 2.0, &k1));
    let k3 = derivative_fast(&c, &s.axpy(dt / 2.0, &k2));
    let k4 = derivative_fast(&c, &s.axpy(dt, &k3));
    let mut next = State {
        p_ned: s.p_ned + (k1.p_ned + k2.p_ned * 2.0 + k3.p_ned * 2.0 + k4.p_ned) * (dt / 6.0),
        v_body: s.v_body + (k1.v_body + k2.v_body * 2.0 + k3.v_body * 2.0 + k4.v_body) * (dt / 6.0),
        q: s.q + (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (dt / 6.0),
        w_body: s.w_body + (k1.w_body + k2.w_body * 2.0 + k3.w_body * 2.0 + k4.w_body) * (dt / 6.0),
    };
    next.q = next.q.normalize();
    next
}

/// What the ground did during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GroundEvent {
    LiftOff,
    /// Touched down at this Earth-down speed (m/s) and nose tilt (rad).
    Touchdown {
        speed_m_s: f64,
        tilt_rad: f64,
    },
    /// Touched down too fast or too far from nose-down.
    Crash {
        speed_m_s: f64,
        tilt_rad: f64,
    },
}

/// The simulated aircraft: state, actuators and ground contact.
#[derive(Debug, Clone)]
pub struct Plant {
    pub af: Airframe,
    pub state: State,
    pub actuators: ActuatorDynamics,
    /// Resting on the ground (held in place until thrust exceeds weight).
    pub on_ground: bool,
    pub crashed: bool,
    pub wind_ned: Vector3<f64>,
    j: Matrix3<f64>,
    j_inv: Matrix3<f64>,
    /// Rotor loads of the last actuator positions.
    rotor_cache: (Actuators, (Vector3<f64>, Vector3<f64>)),
}

impl Plant {
    pub fn new(af: Airframe, state: State, on_ground: bool, act: Actuators) -> Self {
        let j = inertia(&af);
        let j_inv = j
            .try_inverse()
            .expect("validated airframe has an invertible inertia");
        let rotor_cache = (act, rotor_loads(&af, &act));
        Self {
            af,
            state,
            actuators: ActuatorDynamics::new(act),
            on_ground,
            crashed: false,
            wind_ned: Vector3::zeros(),
            rotor_cache,
            j,
            j_inv,
        }
    }

    fn rk4(&mut self, act: &Actuators, dt: f64) -> State {
        if self.rotor_cache.0 != *act {
            self.rotor_cache = (*act, rotor_loads(&self.af, act));
        }
        rk4_with_rotor_loads(
            &self.af,
            &self.j,
            &self.j_inv,
            &self.state,
            self.rotor_cache.1,
            &self.wind_ned,
            dt,
        )
    }

    /// Current loads with the actual actuator positions.
    pub fn loads(&self) -> Loads {
        loads(
            &self.af,
            &self.state,
            &self.actuators.actual,
            &self.wind_ned,
        )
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
        if self.state.p_ned.z <= 0.0 {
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

    #[test]
    fn nose_down_hover_is_an_equilibrium() {
        let af = Airframe::default();
        let h = af.hover_throttle();
        assert!((h - 0.374597).abs() < 1e-6);
        let act = Actuators {
            delta_r: -h,
            delta_l: -h,
            lambda_r: 0.0,
            lambda_l: 0.0,
        };
        let j = inertia(&af);
        let d = derivative(
            &af,
            &j,
            &j.try_inverse().unwrap(),
            &hover_state(),
            &act,
            &Vector3::zeros(),
        );
        assert!(d.v_body.norm() < 1e-9, "{:?}", d.v_body);
        assert!(d.w_body.norm() < 1e-9, "{:?}", d.w_body);
    }
}
