//! The non-linear 6-DoF rigid-body model (vskye-model.md §2) and its
//! fixed-step RK4 integration with ground contact.
//!
//! `derivative` is a pure function of state and inputs; `Plant` adds the
//! integrator, the actuator dynamics and the ground, which are the only
//! stateful parts.

use crate::aerodynamics::{aero_loads, AeroCoeffs, AeroState};
use crate::frames::nose_tilt_from_down;
use crate::params::Airframe;
use crate::rotors::{rotor_loads, ActuatorDynamics, Actuators, RotorLoads};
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

/// The model folded for integration, over a flat state
/// `[p_ned; v_body; q; ω_body]`: the airframe's constants computed once
/// (specific forces, Stevens & Lewis' inertia coefficients, the
/// aerodynamics per unit mass), the held rotor loads and the wind. One RK4
/// step is then straight-line arithmetic (BENCHMARKS.md); `derivative` and
/// the physics tests run through this same code, and a test checks it
/// against Newton-Euler written out from `loads`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightModel {
    gravity_m_s2: f64,
    /// Rotor force / m (m/s², body axes).
    a_rotor_body: [f64; 3],
    /// J⁻¹ × rotor moment (rad/s², body axes).
    w_dot_rotor_body: [f64; 3],
    /// The gyroscopic part of J⁻¹ (−ω × J ω) in Stevens & Lewis' form
    /// (J with the product of inertia I_xz): c1, c2, c5, c6, c8.
    gyro: [f64; 5],
    /// J⁻¹ × aerodynamic moment per unit specific force: the moment is
    /// r_AC × F with r_AC = (−x_AC, 0, 0) (aerodynamics.rs), so m x_AC
    /// (0, a_z, −a_y) gives (ṗ, q̇, ṙ) += (k_p a_y, k_q a_z, k_r a_y).
    aero_rates: [f64; 3],
    /// The aerodynamics scaled to give specific force (N/kg).
    aero: AeroCoeffs,
    /// The held rotors' loads, kept for logging.
    rotor: RotorLoads,
    /// Wind (m/s, NED); `None` in still air, which skips a rotation.
    wind_ned: Option<[f64; 3]>,
    inertia: InertiaInverse,
    mass_kg: f64,
}

/// J⁻¹'s entries for J = [[I_xx, 0, −I_xz], [0, I_yy, 0], [−I_xz, 0, I_zz]]
/// (Stevens & Lewis' c3, c4, c7, c9: Γ = I_xx I_zz − I_xz²).
#[derive(Debug, Clone, Copy, PartialEq)]
struct InertiaInverse {
    c3: f64,
    c4: f64,
    c7: f64,
    c9: f64,
}

impl InertiaInverse {
    fn times(&self, m: &Vector3<f64>) -> [f64; 3] {
        [
            self.c3 * m.x + self.c4 * m.z,
            self.c7 * m.y,
            self.c4 * m.x + self.c9 * m.z,
        ]
    }
}

/// Flat state layout of `FlightModel`: p_ned 0..3, v_body 3..6, q 6..10
/// (scalar first), ω_body 10..13.
pub type FlatState = [f64; 13];

impl State {
    fn to_flat(self) -> FlatState {
        let (p, v, q, w) = (self.p_ned, self.v_body, self.q, self.w_body);
        [
            p.x, p.y, p.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k, w.x, w.y, w.z,
        ]
    }

    fn from_flat(x: &FlatState) -> Self {
        State {
            p_ned: Vector3::new(x[0], x[1], x[2]),
            v_body: Vector3::new(x[3], x[4], x[5]),
            q: Quaternion::new(x[6], x[7], x[8], x[9]),
            w_body: Vector3::new(x[10], x[11], x[12]),
        }
    }
}

impl FlightModel {
    /// The model of `af` with actuators `act` held and wind `wind_ned`.
    pub fn new(af: &Airframe, act: &Actuators, wind_ned: &Vector3<f64>) -> Self {
        let (ixx, iyy, izz, ixz) = (af.ixx, af.iyy, af.izz, af.ixz);
        let gamma = ixx * izz - ixz * ixz;
        let inertia = InertiaInverse {
            c3: izz / gamma,
            c4: ixz / gamma,
            c7: 1.0 / iyy,
            c9: ixx / gamma,
        };
        let lever = af.mass_kg * af.x_ac_m;
        let mut m = Self {
            gravity_m_s2: af.gravity_m_s2,
            a_rotor_body: [0.0; 3],
            w_dot_rotor_body: [0.0; 3],
            gyro: [
                ((iyy - izz) * izz - ixz * ixz) / gamma,
                (ixx - iyy + izz) * ixz / gamma,
                (izz - ixx) / iyy,
                ixz / iyy,
                (ixx * (ixx - iyy) + ixz * ixz) / gamma,
            ],
            aero_rates: [-inertia.c4 * lever, inertia.c7 * lever, -inertia.c9 * lever],
            aero: AeroCoeffs::new(af).scaled(1.0 / af.mass_kg),
            rotor: RotorLoads::default(),
            wind_ned: None,
            inertia,
            mass_kg: af.mass_kg,
        };
        m.set_actuators(af, act);
        m.set_wind(wind_ned);
        m
    }

    /// Holds new actuator positions: the rotor loads depend on nothing else.
    pub fn set_actuators(&mut self, af: &Airframe, act: &Actuators) {
        self.rotor = RotorLoads::new(af, act);
        self.a_rotor_body = (self.rotor.force_body / self.mass_kg).into();
        self.w_dot_rotor_body = self.inertia.times(&self.rotor.moment_body);
    }

    pub fn set_wind(&mut self, wind_ned: &Vector3<f64>) {
        self.wind_ned = (*wind_ned != Vector3::zeros()).then(|| (*wind_ned).into());
    }

    /// Time derivative of the flat state: Newton-Euler in body axes,
    /// `q̇ = ½ q ⊗ (0, ω)`, `ṗ = R(q) v_B`.
    #[inline(always)]
    pub fn derivative(&self, x: &FlatState) -> FlatState {
        self.derivative_of::<false>(x)
    }

    /// `derivative`; with `UNIT` the quaternion is known to be unit to
    /// rounding (an RK4 step's first stage, just renormalised), where
    /// 2 (2 − |q|²) equals 2/|q|² to rounding without a division.
    #[inline(always)]
    fn derivative_of<const UNIT: bool>(&self, x: &FlatState) -> FlatState {
        let [_, _, _, u, v, w, qw, qx, qy, qz, _, _, _] = *x;
        // Body → NED rotation of a quaternion that need not be exactly unit
        // (RK4 stages drift by O(dt²)): scaled by 1/|q|², which equals
        // normalising first, without a square root.
        let n2 = qw * qw + qx * qx + qy * qy + qz * qz;
        let s = if UNIT && (n2 - 1.0).abs() < 1e-12 {
            2.0 * (2.0 - n2)
        } else {
            2.0 / n2
        };
        let (sx, sy, sz) = (qx * s, qy * s, qz * s);
        let (xx, yy, zz) = (qx * sx, qy * sy, qz * sz);
        let (xy, xz, yz) = (qx * sy, qx * sz, qy * sz);
        let (wx, wy, wz) = (qw * sx, qw * sy, qw * sz);
        let rot = [
            [1.0 - yy - zz, xy - wz, xz + wy],
            [xy + wz, 1.0 - xx - zz, yz - wx],
            [xz - wy, yz + wx, 1.0 - xx - yy],
        ];
        let v_air_body = match self.wind_ned {
            None => [u, v, w],
            Some([wn, we, wd]) => [
                u - (rot[0][0] * wn + rot[1][0] * we + rot[2][0] * wd),
                v - (rot[0][1] * wn + rot[1][1] * we + rot[2][1] * wd),
                w - (rot[0][2] * wn + rot[1][2] * we + rot[2][2] * wd),
            ],
        };
        // In calm air (much of a hover) the air's terms are left out
        // altogether rather than added as zeros.
        if self.aero.is_calm(v_air_body) {
            self.rates::<false>(x, &rot, [0.0; 3])
        } else {
            self.rates::<true>(x, &rot, self.aero.loads_moving(v_air_body).force_body)
        }
    }

    /// The derivative given the rotation and, with `AIR`, the aerodynamic
    /// specific force `f` (body axes).
    #[inline(always)]
    fn rates<const AIR: bool>(&self, x: &FlatState, rot: &[[f64; 3]; 3], f: [f64; 3]) -> FlatState {
        let [_, _, _, u, v, w, qw, qx, qy, qz, p, q, r] = *x;
        // Specific forces (N/kg): gravity Rᵀ (0, 0, g) is the third row of R.
        let mut a = [0.0; 3];
        for i in 0..3 {
            a[i] = rot[2][i] * self.gravity_m_s2 + self.a_rotor_body[i];
            if AIR {
                a[i] += f[i];
            }
        }
        let [c1, c2, c5, c6, c8] = self.gyro;
        let mut w0 = self.w_dot_rotor_body;
        if AIR {
            // The aerodynamic moment, through its lever arm.
            let [kp, kq, kr] = self.aero_rates;
            w0 = [w0[0] + kp * f[1], w0[1] + kq * f[2], w0[2] + kr * f[1]];
        }
        let (hp, hq, hr) = (0.5 * p, 0.5 * q, 0.5 * r);
        [
            rot[0][0] * u + rot[0][1] * v + rot[0][2] * w,
            rot[1][0] * u + rot[1][1] * v + rot[1][2] * w,
            rot[2][0] * u + rot[2][1] * v + rot[2][2] * w,
            a[0] - (q * w - r * v),
            a[1] - (r * u - p * w),
            a[2] - (p * v - q * u),
            -qx * hp - qy * hq - qz * hr,
            qw * hp + qy * hr - qz * hq,
            qw * hq + qz * hp - qx * hr,
            qw * hr + qx * hq - qy * hp,
            // J⁻¹ (M − ω × J ω): held rotor (and air) part, gyroscopic part.
            w0[0] + (c1 * r + c2 * p) * q,
            w0[1] + (c5 * p * r - c6 * (p * p - r * r)),
            w0[2] + (c8 * p - c2 * r) * q,
        ]
    }

    /// One classical RK4 step of `dt` with the inputs held, then the
    /// quaternion renormalised.
    #[inline(always)]
    pub fn rk4(&self, x: &FlatState, dt: f64) -> FlatState {
        let stage = |k: &FlatState, h: f64| -> FlatState {
            let mut y = *x;
            for i in 0..13 {
                y[i] += h * k[i];
            }
            y
        };
        let k1 = self.derivative_of::<true>(x);
        let k2 = self.derivative(&stage(&k1, 0.5 * dt));
        let k3 = self.derivative(&stage(&k2, 0.5 * dt));
        // k1 + 2 (k2 + k3) before the last stage, so k1..k3 are not kept
        // through it (the same sums in the same order).
        let mut sum = [0.0; 13];
        for i in 0..13 {
            sum[i] = k1[i] + 2.0 * (k2[i] + k3[i]);
        }
        let k4 = self.derivative(&stage(&k3, dt));
        let mut next = *x;
        let h6 = dt / 6.0;
        for i in 0..13 {
            next[i] += h6 * (sum[i] + k4[i]);
        }
        // Renormalise. Within 1e-8 of 1 (RK4 drifts by far less in a step)
        // one Newton step for 1/√n², (3 − n²)/2, is exact to rounding (its
        // error is 3ε²/8) and keeps a square root and a division off the
        // attitude's dependency chain.
        let n2 = next[6] * next[6] + next[7] * next[7] + next[8] * next[8] + next[9] * next[9];
        let n = if (n2 - 1.0).abs() < 1e-8 {
            1.5 - 0.5 * n2
        } else {
            1.0 / n2.sqrt()
        };
        for qi in &mut next[6..10] {
            *qi *= n;
        }
        next
    }
}

impl FlightModel {
    /// Up to `n` RK4 steps from `x`, stopping before a step that would end
    /// below the ground (z > 0): the state reached and the steps taken.
    ///
    /// On x86-64 CPUs with AVX the same code is compiled with the VEX
    /// encoding (three-operand, fewer register copies). No FMA is enabled
    /// and Rust never contracts `a * b + c`, so both paths perform the same
    /// IEEE operations in the same order: the results are bitwise equal
    /// (tested), and runs stay deterministic across CPUs.
    pub fn steps_above_ground(&self, x: &FlatState, dt: f64, n: u32) -> (FlatState, u32) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has just been checked to support AVX.
            return unsafe { self.steps_above_ground_avx(x, dt, n) };
        }
        self.steps_above_ground_portable(x, dt, n)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn steps_above_ground_avx(&self, x: &FlatState, dt: f64, n: u32) -> (FlatState, u32) {
        self.steps_above_ground_portable(x, dt, n)
    }

    #[inline(always)]
    fn steps_above_ground_portable(&self, x: &FlatState, dt: f64, n: u32) -> (FlatState, u32) {
        let mut x = *x;
        let mut done = 0;
        while done < n {
            let next = self.rk4(&x, dt);
            if next[2] > 0.0 {
                break;
            }
            x = next;
            done += 1;
        }
        (x, done)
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
    /// The integrator's model, with the actuators and wind it was last
    /// given (refreshed when either changes).
    model: (FlightModel, Actuators, Vector3<f64>),
}

impl Plant {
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
    pub fn rotor_loads(&self) -> RotorLoads {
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
    pub fn step_many(&mut self, cmd: &Actuators, dt: f64, n: u32) -> (u32, Option<GroundEvent>) {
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
