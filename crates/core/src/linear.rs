//! Transfer functions (Krylov reduction, pole-zero cancellation) and the
//! polynomial helpers they need: plain linear-systems math, below both the
//! trim analysis that produces the models and the controller design that
//! places their poles (so neither imports the other).

use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector, Schur};
use std::fmt;

/// A SISO transfer function `num(s)/den(s)` (descending powers, monic
/// denominator), with its poles and zeros.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// e.g. `theta/u2`.
    pub name: String,
    /// Output label used by `Display` (`G_<label>(s)`).
    pub label: String,
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first (monic).
    pub den: Vec<f64>,
    /// Roots of the denominator.
    pub poles: Vec<Complex<f64>>,
    /// Roots of the numerator.
    pub zeros: Vec<Complex<f64>>,
}

/// Relative tolerance of the Krylov (controllable/observable subspace)
/// reduction: directions whose residual is below this fraction of ‖A‖ are
/// numerically unreachable. The finite-difference noise in A is ~1e-10
/// relative, physical couplings are many orders larger.
pub(crate) const KRYLOV_TOL: f64 = 1e-8;
/// A zero within this relative distance of a pole cancels it: the mode is
/// then at most 1e-4 of the response (residue ∝ the distance), invisible at
/// the 4 significant figures printed.
pub(crate) const CANCEL_TOL: f64 = 1e-4;

impl TransferFunction {
    /// Minimal realisation of (A, b, c) and its transfer function.
    pub(crate) fn from_state_space<const N: usize>(
        name: &str,
        label: &str,
        a: &SMatrix<f64, N, N>,
        b: &SVector<f64, N>,
        c: &SMatrix<f64, 1, N>,
    ) -> Self {
        let a = DMatrix::from_column_slice(N, N, a.as_slice());
        let b = DVector::from_column_slice(b.as_slice());
        let c = DVector::from_column_slice(c.as_slice());
        let anorm = a.norm().max(1.0);
        // Controllable subspace, then the observable part of it.
        let v = krylov_basis(&a, &b, anorm);
        let (a1, b1, c1) = (
            v.transpose() * &a * &v,
            v.transpose() * &b,
            v.transpose() * &c,
        );
        let w = krylov_basis(&a1.transpose(), &c1, anorm);
        let (ar, br, cr) = (
            w.transpose() * &a1 * &w,
            w.transpose() * &b1,
            w.transpose() * &c1,
        );
        let n = ar.nrows();
        let mut tf = Self {
            name: name.into(),
            label: label.into(),
            num: vec![0.0],
            den: vec![1.0],
            poles: vec![],
            zeros: vec![],
        };
        if n == 0 {
            return tf;
        }
        let poles = eigenvalues(&ar);
        let den = poly_from_roots(&poles);
        // Markov parameters m_k = c A^k b give the numerator exactly:
        // b_k = Σ_{j<k} a_j m_{k-1-j} (coefficient of s^{n-k}).
        let mut markov = Vec::with_capacity(n);
        let mut x = br.clone();
        for _ in 0..n {
            markov.push(cr.dot(&x));
            x = &ar * x;
        }
        let mut num: Vec<f64> = (1..=n)
            .map(|k| (0..k).map(|j| den[j] * markov[k - 1 - j]).sum())
            .collect();
        // Leading coefficients negligible at the model's frequency scale
        // (weighted by ρ^power) are round-off: drop them.
        let rho = poles.iter().map(|p| p.norm()).fold(1.0, f64::max);
        let weight = |i: usize, v: &[f64]| v[i].abs() * rho.powi((v.len() - 1 - i) as i32);
        let wmax = (0..num.len()).map(|i| weight(i, &num)).fold(0.0, f64::max);
        if wmax == 0.0 {
            tf.den = den;
            tf.poles = poles;
            tf.num = vec![0.0];
            return tf;
        }
        while num.len() > 1 && weight(0, &num) < 1e-9 * wmax {
            num.remove(0);
        }
        let mut gain = num[0];
        let mut zeros = poly_roots(&num);
        // Zeros far beyond every pole are at infinity: fold them into the gain.
        zeros.retain(|z| {
            if z.norm() > 1e6 * rho {
                gain *= -z.re;
                false
            } else {
                true
            }
        });
        let mut poles = poles;
        // Cancel near pole/zero pairs.
        let mut i = 0;
        while i < zeros.len() {
            let z = zeros[i];
            let best = poles
                .iter()
                .enumerate()
                .map(|(k, p)| (k, (p - z).norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1));
            match best {
                Some((k, d)) if d <= CANCEL_TOL * z.norm().max(poles[k].norm()).max(1e-3) => {
                    poles.remove(k);
                    zeros.remove(i);
                }
                _ => i += 1,
            }
        }
        let snap = |r: &mut Vec<Complex<f64>>| {
            for p in r.iter_mut() {
                if p.norm() < 1e-7 * rho {
                    *p = Complex::new(0.0, 0.0);
                }
                if p.im.abs() < 1e-9 * rho {
                    p.im = 0.0;
                }
            }
            r.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
        };
        snap(&mut poles);
        snap(&mut zeros);
        tf.den = poly_from_roots(&poles);
        tf.num = poly_from_roots(&zeros).iter().map(|c| c * gain).collect();
        tf.poles = poles;
        tf.zeros = zeros;
        tf
    }

    /// Evaluates the transfer function at complex `s`.
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        poly_eval(&self.num, s) / poly_eval(&self.den, s)
    }

    /// Order of the denominator.
    pub fn order(&self) -> usize {
        self.den.len() - 1
    }

    /// Leading numerator coefficient (the high-frequency gain: G ≈ K/s^r).
    pub fn gain(&self) -> f64 {
        self.num[0]
    }

    /// Number of poles at the origin (free integrators).
    pub fn integrators(&self) -> usize {
        self.poles.iter().filter(|p| p.norm() == 0.0).count()
    }
}

impl fmt::Display for TransferFunction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "G_{}(s) = ({}) / ({})",
            self.label,
            poly_string(&self.num),
            poly_string(&self.den)
        )
    }
}

/// Orthonormal basis of span{b, Ab, A²b, ...} (Arnoldi with twice-repeated
/// Gram-Schmidt), stopping when the new direction is numerically inside.
pub(crate) fn krylov_basis(a: &DMatrix<f64>, b: &DVector<f64>, anorm: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let bn = b.norm();
    if bn <= KRYLOV_TOL * anorm * 1e-3 {
        return DMatrix::zeros(n, 0);
    }
    basis.push(b / bn);
    while basis.len() < n {
        let mut w = a * basis.last().expect("non-empty");
        for _ in 0..2 {
            for v in &basis {
                let d = v.dot(&w);
                w -= v * d;
            }
        }
        let wn = w.norm();
        if wn <= KRYLOV_TOL * anorm {
            break;
        }
        basis.push(w / wn);
    }
    DMatrix::from_columns(&basis)
}

pub(crate) fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    if a.nrows() == 0 {
        return vec![];
    }
    // Bounded iteration count: nalgebra's unbounded Schur can spin forever.
    let schur = Schur::try_new(a.clone(), 1e-15, 100_000).expect("Schur decomposition converges");
    let mut ev: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    // Make conjugate pairs exact so the polynomial is real.
    for p in ev.iter_mut() {
        if p.im.abs() < 1e-12 * p.norm().max(1.0) {
            p.im = 0.0;
        }
    }
    ev
}

/// Real monic polynomial (descending) with the given roots (conjugate pairs).
pub(crate) fn poly_from_roots(roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.iter().map(|z| z.re).collect()
}

/// Roots of a real polynomial (descending) from its companion matrix.
pub(crate) fn poly_roots(p: &[f64]) -> Vec<Complex<f64>> {
    let n = p.len() - 1;
    if n == 0 {
        return vec![];
    }
    let mut m = DMatrix::zeros(n, n);
    for k in 0..n {
        m[(0, k)] = -p[k + 1] / p[0];
    }
    for k in 1..n {
        m[(k, k - 1)] = 1.0;
    }
    eigenvalues(&m)
}

/// Horner evaluation of a real polynomial (descending) at complex `s`.
pub(crate) fn poly_eval(p: &[f64], s: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, c| acc * s + c)
}

/// A number with 4 significant figures, trailing zeros removed.
pub(crate) fn sig4(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&e) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - e).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

pub(crate) fn poly_string(p: &[f64]) -> String {
    let n = p.len() - 1;
    let mut out = String::new();
    for (i, &c) in p.iter().enumerate() {
        let pow = n - i;
        if c == 0.0 && n != 0 {
            continue;
        }
        let mag = c.abs();
        let coef = if (mag - 1.0).abs() < 5e-5 && pow > 0 {
            String::new()
        } else {
            sig4(mag)
        };
        let var = match pow {
            0 => String::new(),
            1 => "s".into(),
            k => format!("s^{k}"),
        };
        let term = match (coef.is_empty(), var.is_empty()) {
            (true, _) => var,
            (false, true) => coef,
            (false, false) => format!("{coef} {var}"),
        };
        if out.is_empty() {
            if c < 0.0 {
                out.push('-');
            }
            out.push_str(&term);
        } else {
            out.push_str(if c < 0.0 { " - " } else { " + " });
            out.push_str(&term);
        }
    }
    if out.is_empty() {
        out.push('0');
    }
    out
}
