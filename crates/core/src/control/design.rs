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

/// [`pid_for_double_integrator`] on `ÿ = b·u` behind a first-order
/// actuator lag τ (s): the same three poles placed exactly on
/// `b/(s²(τs + 1))` ([`place_pid`]; the fourth, at −1/τ + 2ζω + a, stays
/// real and stable while τ < 1/(2ζω + a)), so that the lag costs the loop
/// no damping. τ = 0, or a lag too slow for that, gives the lag-free
/// closed forms.
pub fn pid_for_lagged_double_integrator(
    b: f64,
    tau: f64,
    omega: f64,
    zeta: f64,
    a: f64,
) -> (f64, f64, f64) {
    if tau <= 0.0 || tau * (2.0 * zeta * omega + a) >= 1.0 {
        return pid_for_double_integrator(b, omega, zeta, a);
    }
    let den = vec![1.0, 1.0 / tau, 0.0, 0.0];
    let tf = TransferFunction {
        name: "lagged double integrator".into(),
        label: "y".into(),
        // Placed on |b| (an ISA PID has positive gains), signed after.
        num: vec![b.abs() / tau],
        poles: poly_roots(&den),
        den,
        zeros: Vec::new(),
    };
    match place_pid(&tf, omega, zeta, a) {
        Ok(p) => (p.kc * b.signum(), p.ti, p.td),
        Err(_) => pid_for_double_integrator(b, omega, zeta, a),
    }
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

/// How many faster placements [`place_pid_or_faster`] tries (×1.5 each).
const FASTER_STEPS: i32 = 3;

/// [`place_pid`] at `target` (ω, ζ, a); where that has no ISA solution, the
/// pair placed faster than the plant's fastest open-loop mode: ω = 1.5ᵏ ·
/// max(ω, ω_n) for k = 1, 2, 3 (ω_n the largest pole magnitude, the short
/// period in pitch), ζ and a kept, the first ISA PID with a stable closed
/// loop. Returns it and the (ω, ζ, a) placed.
///
/// Why faster and not slower: the placement fails when the target pair is
/// slower than the aircraft's own stiffness (an aerodynamic centre aft of
/// the CG is an aerodynamic spring, ω_n ≈ 12 rad/s at x_AC = 16 mm against
/// the 10 rad/s target): reaching it would take a negative proportional
/// gain that cancels the spring. Placed above ω_n the loop adds damping and
/// integral action to a stiff airframe, with gains of the size the nominal
/// design flies (x_AC = 16 mm: K_c 132, T_i 0.80 s, T_d 0.10 s against 136,
/// 0.45 s, 0.11 s at x_AC = 0). Slower placements of the integral pole do
/// not help (the pair is what cannot be reached), an LQR would need a new
/// realisation in the PID's terms; this keeps the controller and its
/// tuning rule and engages only where the spec's design has no solution,
/// so every airframe that designed before designs the same.
pub fn place_pid_or_faster(
    tf: &TransferFunction,
    target: (f64, f64, f64),
) -> Result<(PlacedPid, (f64, f64, f64)), PlacementError> {
    let (omega, zeta, a) = target;
    let first = match place_pid(tf, omega, zeta, a) {
        Ok(p) => return Ok((p, target)),
        Err(e) => e,
    };
    let omega_n = tf.poles.iter().map(|p| p.norm()).fold(omega, f64::max);
    (1..=FASTER_STEPS)
        .map(|k| 1.5f64.powi(k) * omega_n)
        .find_map(|w| {
            place_pid(tf, w, zeta, a)
                .ok()
                .filter(|p| p.poles.iter().all(|q| q.re < 0.0))
                .map(|p| (p, (w, zeta, a)))
        })
        .ok_or(first)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(den: Vec<f64>) -> TransferFunction {
        TransferFunction {
            name: "y/u".into(),
            label: "y".into(),
            num: vec![1.0],
            poles: poly_roots(&den),
            den,
            zeros: Vec::new(),
        }
    }

    /// Behind a 30 ms lag the three poles are placed exactly, the fourth
    /// is where the coefficient of s³ puts it; without a lag, the closed
    /// forms bit for bit.
    #[test]
    fn a_lagged_double_integrator_keeps_the_placed_poles() {
        let (b, tau, w, z, a) = (-40.0, 0.03, 8.0, 0.7, 3.0);
        let (kc, ti, td) = pid_for_lagged_double_integrator(b, tau, w, z, a);
        assert!(kc < 0.0 && ti > 0.0 && td > 0.0);
        // τ s⁴ + s³ + b(kd s² + kp s + ki) over τ.
        let p = [
            1.0,
            1.0 / tau,
            b * kc * td / tau,
            b * kc / tau,
            b * kc / ti / tau,
        ];
        let roots = poly_roots(&p);
        let pair = Complex::new(-z * w, w * (1.0 - z * z).sqrt());
        let fourth = -1.0 / tau + 2.0 * z * w + a;
        for want in [
            pair,
            pair.conj(),
            Complex::new(-a, 0.0),
            Complex::new(fourth, 0.0),
        ] {
            assert!(
                roots.iter().any(|r| (r - want).norm() < 1e-6),
                "{want} in {roots:?}"
            );
        }
        assert_eq!(
            pid_for_lagged_double_integrator(b, 0.0, w, z, a),
            pid_for_double_integrator(b, w, z, a)
        );
    }

    /// A stiff plant 1/(s² + 12 s + 144): the 10 rad/s pair would need
    /// Kp = −8 (s³ + (12 + kd)s² + (144 + kp)s + ki against
    /// (s² + 12 s + 100)(s + 3)); the fallback places it at 1.5 · 12 rad/s,
    /// where the gains are the closed forms kd = 12.6, kp = 244.8, ki = 972.
    #[test]
    fn a_target_slower_than_the_plant_is_placed_faster_than_it() {
        let tf = tf(vec![1.0, 12.0, 144.0]);
        let target = (10.0, 0.6, 3.0);
        assert!(matches!(
            place_pid(&tf, 10.0, 0.6, 3.0),
            Err(PlacementError::NonIsa { kp, .. }) if (kp + 8.0).abs() < 1e-9
        ));
        let (p, placed) = place_pid_or_faster(&tf, target).unwrap();
        assert_eq!(placed, (18.0, 0.6, 3.0));
        let (kp, ki, kd) = (p.kc, p.kc / p.ti, p.kc * p.td);
        for (got, want) in [(kd, 12.6), (kp, 244.8), (ki, 972.0)] {
            assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        }
        assert!(p.poles.iter().all(|q| q.re < 0.0));
        assert!(p.poles.iter().any(|q| (q.re + 3.0).abs() < 1e-6));
        // A target the plant allows is placed as asked.
        let slow = self::tf(vec![1.0, 0.0, 0.0]);
        assert_eq!(place_pid_or_faster(&slow, target).unwrap().1, target);
    }
}
