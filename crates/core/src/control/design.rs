//! Pole-placement design helpers shared by the VTOL and fixed-wing gain
//! designs: closed forms on integrator plants, and exact placement of a PID
//! on a transfer function.

use crate::linear::{poly_eval, poly_roots, TransferFunction};
use nalgebra::{Complex, Matrix3, Vector3};

/// Pole placement of a PID on `ÿ = b·u`: closed loop
/// `(s² + 2ζω s + ω²)(s + a)`.
pub fn pid_for_double_integrator(b: f64, omega: f64, zeta: f64, a: f64) -> (f64, f64, f64) {
    let bkc = omega * omega + 2.0 * zeta * omega * a;
    let kc = bkc / b;
    let td = (2.0 * zeta * omega + a) / bkc;
    let ti = bkc / (omega * omega * a);
    (kc, ti, td)
}

/// Pole placement of a PI on `ẏ = b·u`: closed loop `s² + 2ζω s + ω²`.
pub fn pi_for_integrator(b: f64, omega: f64, zeta: f64) -> (f64, f64) {
    let bkc = 2.0 * zeta * omega;
    (bkc / b, bkc / (omega * omega))
}

/// Why [`place_pid`] found no PID.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// The three placement equations have no unique solution.
    #[error("{plant}: pole placement is singular")]
    Singular {
        /// The plant's name.
        plant: String,
    },
    /// The solution is not an ISA PID (a negative gain).
    #[error("{plant}: placement needs non-ISA gains kp {kp}, ki {ki}, kd {kd}")]
    NonIsa {
        /// The plant's name.
        plant: String,
        /// Proportional gain found.
        kp: f64,
        /// Integral gain found.
        ki: f64,
        /// Derivative gain found.
        kd: f64,
    },
}

/// PID (Kc, Ti, Td) for plant `tf` in `u = C(s)(r − y)` that puts a
/// closed-loop pair at ω, ζ and a real pole at −a: three linear equations
/// in (Kc, Kc/Ti, Kc·Td) from `s·den(s) + (kd s² + kp s + ki)·num(s) = 0`.
/// Returns the ISA gains and every closed-loop pole.
pub fn place_pid(
    tf: &TransferFunction,
    omega: f64,
    zeta: f64,
    a: f64,
) -> Result<PlacedPid, PlacementError> {
    let s1 = Complex::new(-zeta * omega, omega * (1.0 - zeta * zeta).max(0.0).sqrt());
    let s2 = Complex::new(-a, 0.0);
    let row = |s: Complex<f64>| {
        let n = poly_eval(&tf.num, s);
        let rhs = -s * poly_eval(&tf.den, s);
        ([n * s * s, n * s, n], rhs)
    };
    let (r1, q1) = row(s1);
    let (r2, q2) = row(s2);
    let m = Matrix3::new(
        r1[1].re, r1[2].re, r1[0].re, r1[1].im, r1[2].im, r1[0].im, r2[1].re, r2[2].re, r2[0].re,
    );
    let rhs = Vector3::new(q1.re, q1.im, q2.re);
    let x = m.lu().solve(&rhs).ok_or_else(|| PlacementError::Singular {
        plant: tf.name.clone(),
    })?;
    let (kp, ki, kd) = (x[0], x[1], x[2]);
    if kp <= 0.0 || ki < 0.0 || kd < 0.0 {
        return Err(PlacementError::NonIsa {
            plant: tf.name.clone(),
            kp,
            ki,
            kd,
        });
    }
    let poles = closed_loop_poles(tf, kp, ki, kd);
    Ok(PlacedPid {
        kc: kp,
        ti: kp / ki,
        td: kd / kp,
        poles,
    })
}

/// Result of [`place_pid`]: ISA gains (Ti = ∞ when no integral is needed)
/// and all closed-loop poles of the continuous-time loop.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedPid {
    /// Proportional gain K_c.
    pub kc: f64,
    /// Integral time T_i (s; ∞: no integral).
    pub ti: f64,
    /// Derivative time T_d (s).
    pub td: f64,
    /// Closed-loop poles of the continuous-time loop.
    pub poles: Vec<Complex<f64>>,
}

/// Roots of `s·den + (kd s² + kp s + ki)·num`.
pub(crate) fn closed_loop_poles(
    tf: &TransferFunction,
    kp: f64,
    ki: f64,
    kd: f64,
) -> Vec<Complex<f64>> {
    let mut sd = tf.den.clone();
    sd.push(0.0);
    let c = [kd, kp, ki];
    let cn = poly_mul(&c, &tf.num);
    let n = sd.len().max(cn.len());
    let mut p = vec![0.0; n];
    for (i, v) in sd.iter().enumerate() {
        p[n - sd.len() + i] += v;
    }
    for (i, v) in cn.iter().enumerate() {
        p[n - cn.len() + i] += v;
    }
    while p.len() > 1 && p[0] == 0.0 {
        p.remove(0);
    }
    poly_roots(&p)
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}
