//! The model folded for integration over a flat state: the airframe's
//! constants computed once, so that an RK4 step is straight-line
//! arithmetic (BENCHMARKS.md), and the AVX build of the step loop.

use super::State;
use crate::aerodynamics::AeroCoeffs;
use crate::params::Airframe;
use crate::rotors::{Actuators, RotorLoads};
use nalgebra::{Quaternion, Vector3};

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
    /// With the CG `cg_y` off the midplane, the aerodynamic moment's
    /// lateral part m cg_y (−a_z, 0, a_x) through J⁻¹:
    /// (ṗ, ṙ) += (l[0] a_z + l[1] a_x, l[2] a_z + l[3] a_x). `None` on a
    /// centred CG, so that the nominal derivative is exactly today's sums.
    /// The step loop is compiled twice, with and without these terms
    /// (`LATERAL`), so the nominal loop carries no test for them.
    aero_rates_lateral: Option<[f64; 4]>,
    /// The aerodynamics scaled to give specific force (N/kg).
    aero: AeroCoeffs,
    /// The held rotors' loads, kept for logging.
    pub(super) rotor: RotorLoads,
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
    pub(super) fn to_flat(self) -> FlatState {
        let (p, v, q, w) = (self.p_ned, self.v_body, self.q, self.w_body);
        [
            p.x, p.y, p.z, v.x, v.y, v.z, q.w, q.i, q.j, q.k, w.x, w.y, w.z,
        ]
    }

    pub(super) fn from_flat(x: &FlatState) -> Self {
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
            aero_rates_lateral: (af.cg_y_m != 0.0).then(|| {
                let arm = af.mass_kg * af.cg_y_m;
                [
                    -inertia.c3 * arm,
                    inertia.c4 * arm,
                    -inertia.c4 * arm,
                    inertia.c9 * arm,
                ]
            }),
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
    pub(crate) fn set_actuators(&mut self, af: &Airframe, act: &Actuators) {
        self.rotor = RotorLoads::new(af, act);
        self.a_rotor_body = (self.rotor.force_body / self.mass_kg).into();
        self.w_dot_rotor_body = self.inertia.times(&self.rotor.moment_body);
    }

    /// Holds a new wind (m/s, NED); zero is kept as still air.
    pub(crate) fn set_wind(&mut self, wind_ned: &Vector3<f64>) {
        self.wind_ned = (*wind_ned != Vector3::zeros()).then(|| (*wind_ned).into());
    }

    /// Time derivative of the flat state: Newton-Euler in body axes,
    /// `q̇ = ½ q ⊗ (0, ω)`, `ṗ = R(q) v_B`.
    #[inline(always)]
    pub fn derivative(&self, x: &FlatState) -> FlatState {
        if self.aero_rates_lateral.is_some() {
            self.derivative_of::<false, true>(x)
        } else {
            self.derivative_of::<false, false>(x)
        }
    }

    /// `derivative`; with `UNIT` the quaternion is known to be unit to
    /// rounding (an RK4 step's first stage, just renormalised), where
    /// 2 (2 − |q|²) equals 2/|q|² to rounding without a division.
    #[inline(always)]
    fn derivative_of<const UNIT: bool, const LATERAL: bool>(&self, x: &FlatState) -> FlatState {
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
            self.rates::<false, LATERAL>(x, &rot, [0.0; 3])
        } else {
            self.rates::<true, LATERAL>(x, &rot, self.aero.loads_moving(v_air_body).force_body)
        }
    }

    /// The derivative given the rotation and, with `AIR`, the aerodynamic
    /// specific force `f` (body axes); with `LATERAL` the CG is off the
    /// midplane.
    #[inline(always)]
    fn rates<const AIR: bool, const LATERAL: bool>(
        &self,
        x: &FlatState,
        rot: &[[f64; 3]; 3],
        f: [f64; 3],
    ) -> FlatState {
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
            if LATERAL {
                if let Some([lpz, lpx, lrz, lrx]) = self.aero_rates_lateral {
                    w0[0] += lpz * f[2] + lpx * f[0];
                    w0[2] += lrz * f[2] + lrx * f[0];
                }
            }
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
    pub(crate) fn rk4(&self, x: &FlatState, dt: f64) -> FlatState {
        if self.aero_rates_lateral.is_some() {
            self.rk4_of::<true>(x, dt)
        } else {
            self.rk4_of::<false>(x, dt)
        }
    }

    /// `rk4`, with or without the lateral-CG terms.
    #[inline(always)]
    fn rk4_of<const LATERAL: bool>(&self, x: &FlatState, dt: f64) -> FlatState {
        let stage = |k: &FlatState, h: f64| -> FlatState {
            let mut y = *x;
            for i in 0..13 {
                y[i] += h * k[i];
            }
            y
        };
        let k1 = self.derivative_of::<true, LATERAL>(x);
        let k2 = self.derivative_of::<false, LATERAL>(&stage(&k1, 0.5 * dt));
        let k3 = self.derivative_of::<false, LATERAL>(&stage(&k2, 0.5 * dt));
        // k1 + 2 (k2 + k3) before the last stage, so k1..k3 are not kept
        // through it (the same sums in the same order).
        let mut sum = [0.0; 13];
        for i in 0..13 {
            sum[i] = k1[i] + 2.0 * (k2[i] + k3[i]);
        }
        let k4 = self.derivative_of::<false, LATERAL>(&stage(&k3, dt));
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

    /// The step loop, monomorphised for a centred or an off-centre CG.
    #[inline(always)]
    pub(super) fn steps_above_ground_portable(
        &self,
        x: &FlatState,
        dt: f64,
        n: u32,
    ) -> (FlatState, u32) {
        if self.aero_rates_lateral.is_some() {
            self.steps_loop::<true>(x, dt, n)
        } else {
            self.steps_loop::<false>(x, dt, n)
        }
    }

    #[inline(always)]
    fn steps_loop<const LATERAL: bool>(&self, x: &FlatState, dt: f64, n: u32) -> (FlatState, u32) {
        let mut x = *x;
        let mut done = 0;
        while done < n {
            let next = self.rk4_of::<LATERAL>(&x, dt);
            if next[2] > 0.0 {
                break;
            }
            x = next;
            done += 1;
        }
        (x, done)
    }
}
