//! Classical stability margins of a SISO loop: gain, phase and delay
//! margins of `L(s) = num(s)/den(s) · e^{−sτ}`, broken at one point with
//! the other loops closed (the caller builds that `L`).
//!
//! Found on the frequency response: a log-spaced sweep (10⁻³ to 10⁴
//! rad/s, unwrapped phase), each crossing refined by bisection. A loop
//! whose phase crosses −180° where |L| > 1 (an integrating plant under a
//! PID: conditionally stable) has a *lower* gain margin, the gain
//! reduction that destabilises it; both are reported.

use nalgebra::Complex;

/// A loop transfer function: polynomials highest power first, a pure
/// delay (s).
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// Numerator coefficients.
    pub num: Vec<f64>,
    /// Denominator coefficients.
    pub den: Vec<f64>,
    /// Pure delay τ (s).
    pub delay_s: f64,
}

/// The margins of a [`Loop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain increase (dB, > 0) that destabilises the loop; ∞ when the
    /// phase never crosses −180° below unit gain.
    pub gain_up_db: f64,
    /// Gain reduction (dB, < 0) that destabilises it; −∞ when none does.
    pub gain_down_db: f64,
    /// Smallest phase margin over the gain crossovers (deg); ∞ without one.
    pub phase_deg: f64,
    /// The gain crossover of that phase margin (rad/s).
    pub crossover_rad_s: Option<f64>,
    /// Smallest extra delay that destabilises the loop (s): phase margin
    /// over crossover frequency, the minimum over the crossovers; ∞
    /// without one.
    pub delay_s: f64,
}

impl Margins {
    /// Each margin the worse of `self` and `other`.
    pub fn worst(self, other: Margins) -> Margins {
        let (phase_deg, crossover_rad_s) = if other.phase_deg < self.phase_deg {
            (other.phase_deg, other.crossover_rad_s)
        } else {
            (self.phase_deg, self.crossover_rad_s)
        };
        Margins {
            gain_up_db: self.gain_up_db.min(other.gain_up_db),
            gain_down_db: self.gain_down_db.max(other.gain_down_db),
            phase_deg,
            crossover_rad_s,
            delay_s: self.delay_s.min(other.delay_s),
        }
    }
}

fn poly(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    c.iter().fold(Complex::new(0.0, 0.0), |acc, &x| acc * s + x)
}

/// `a·b` (coefficients highest power first).
pub fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// `a + b`, aligned at the constant term.
pub fn poly_add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let mut out = vec![0.0; n];
    for (i, x) in a.iter().enumerate() {
        out[n - a.len() + i] += x;
    }
    for (i, x) in b.iter().enumerate() {
        out[n - b.len() + i] += x;
    }
    out
}

impl Loop {
    /// `num/den` without delay.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Self {
        Self {
            num,
            den,
            delay_s: 0.0,
        }
    }

    /// The series connection `self · other` (delays add).
    pub fn then(&self, other: &Loop) -> Loop {
        Loop {
            num: poly_mul(&self.num, &other.num),
            den: poly_mul(&self.den, &other.den),
            delay_s: self.delay_s + other.delay_s,
        }
    }

    /// The closed loop `L/(1 + L)` of a delay-free loop (an inner loop seen
    /// by an outer one).
    pub fn closed(&self) -> Loop {
        Loop::new(self.num.clone(), poly_add(&self.den, &self.num))
    }

    /// `L(jω)`.
    pub fn at(&self, omega: f64) -> Complex<f64> {
        let s = Complex::new(0.0, omega);
        poly(&self.num, s) / poly(&self.den, s) * Complex::from_polar(1.0, -omega * self.delay_s)
    }

    /// The loop's margins.
    pub fn margins(&self) -> Margins {
        const N: usize = 7000;
        let (lo, hi) = (-3.0f64, 4.0f64);
        let w = |i: usize| 10f64.powf(lo + (hi - lo) * i as f64 / (N - 1) as f64);
        let mut m = Margins {
            gain_up_db: f64::INFINITY,
            gain_down_db: f64::NEG_INFINITY,
            phase_deg: f64::INFINITY,
            crossover_rad_s: None,
            delay_s: f64::INFINITY,
        };
        let mut prev = (w(0), self.at(w(0)));
        let mut phase = prev.1.arg();
        for i in 1..N {
            let (w1, l1) = (w(i), self.at(w(i)));
            let phase1 = phase + (l1 / prev.1).arg();
            let (w0, l0) = prev;
            // Gain crossover: |L| through 1.
            if (l0.norm() - 1.0) * (l1.norm() - 1.0) <= 0.0 && l0.norm() != l1.norm() {
                let wc = bisect(w0, w1, |x| self.at(x).norm().ln());
                let pm = wrap_deg(self.at(wc).arg().to_degrees() + 180.0);
                if pm < m.phase_deg {
                    m.phase_deg = pm;
                    m.crossover_rad_s = Some(wc);
                }
                let dm = if pm > 0.0 { pm.to_radians() / wc } else { 0.0 };
                m.delay_s = m.delay_s.min(dm);
            }
            // Phase crossover: the unwrapped phase through an odd multiple of π.
            let k0 = ((phase + std::f64::consts::PI) / std::f64::consts::TAU).floor();
            let k1 = ((phase1 + std::f64::consts::PI) / std::f64::consts::TAU).floor();
            if k0 != k1 {
                let target = k0.max(k1) * std::f64::consts::TAU - std::f64::consts::PI;
                let unwrapped = |x: f64| phase + (self.at(x) / l0).arg() - target;
                let w180 = bisect(w0, w1, unwrapped);
                let gm = -20.0 * self.at(w180).norm().log10();
                if gm >= 0.0 {
                    m.gain_up_db = m.gain_up_db.min(gm);
                } else {
                    m.gain_down_db = m.gain_down_db.max(gm);
                }
            }
            prev = (w1, l1);
            phase = phase1;
        }
        m
    }
}

/// The root of `f` between `a` and `b` (a sign change), in log ω.
fn bisect(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (a.ln(), b.ln());
    let fa = f(a.exp());
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if (f(m.exp()) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    (0.5 * (a + b)).exp()
}

/// An angle in degrees into (−180, 180].
fn wrap_deg(x: f64) -> f64 {
    let y = x.rem_euclid(360.0);
    if y > 180.0 {
        y - 360.0
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    /// K/(s(s+1)(s+2)) at K = 1: the phase crosses −180° at ω = √2 where
    /// |L| = 1/6 (the critical gain 6: 15.56 dB); the gain crossover is the
    /// root of x³ + 5x² + 4x − 1 = 0 (x = ω²), PM = 90° − atan ω − atan ω/2.
    #[test]
    fn margins_of_a_third_order_type_one_loop() {
        let l = Loop::new(vec![1.0], vec![1.0, 3.0, 2.0, 0.0]);
        let m = l.margins();
        close(m.gain_up_db, 20.0 * 6f64.log10(), 1e-6);
        assert_eq!(m.gain_down_db, f64::NEG_INFINITY);
        let (mut a, mut b) = (0.0f64, 1.0f64);
        for _ in 0..100 {
            let x = 0.5 * (a + b);
            if x * x * x + 5.0 * x * x + 4.0 * x - 1.0 > 0.0 {
                b = x;
            } else {
                a = x;
            }
        }
        let wc = a.sqrt();
        let pm = 90.0 - wc.atan().to_degrees() - (wc / 2.0).atan().to_degrees();
        close(m.crossover_rad_s.unwrap(), wc, 1e-9);
        close(m.phase_deg, pm, 1e-6);
        close(m.delay_s, pm.to_radians() / wc, 1e-6);
        // Just below six times the gain, the stability limit: almost no
        // margin left.
        let near = Loop::new(vec![6.0 * 0.999], l.den.clone()).margins();
        close(near.gain_up_db, -20.0 * 0.999f64.log10(), 1e-6);
        assert!(near.phase_deg > 0.0 && near.phase_deg < 0.1, "{near:?}");
    }

    /// K e^{−sτ}/s: crossover ω = K, PM = 90° − Kτ, phase crossover at
    /// π/(2τ) with GM = π/(2τK); the delay margin π/(2K) − τ is the extra
    /// delay that reaches the limit.
    #[test]
    fn margins_of_an_integrator_with_a_pure_delay() {
        let (k, tau) = (2.0, 0.1);
        let l = Loop {
            delay_s: tau,
            ..Loop::new(vec![k], vec![1.0, 0.0])
        };
        let m = l.margins();
        close(m.crossover_rad_s.unwrap(), k, 1e-9);
        close(m.phase_deg, 90.0 - (k * tau).to_degrees(), 1e-6);
        let gm = std::f64::consts::FRAC_PI_2 / (tau * k);
        close(m.gain_up_db, 20.0 * gm.log10(), 1e-6);
        close(m.delay_s, std::f64::consts::FRAC_PI_2 / k - tau, 1e-9);
        let limit = Loop {
            delay_s: tau + m.delay_s,
            ..l.clone()
        };
        close(limit.margins().phase_deg, 0.0, 1e-6);
    }

    /// A PID on a double integrator: the phase starts at −270°, so it
    /// crosses −180° above unit gain: a lower gain margin, no upper one.
    #[test]
    fn a_pid_on_a_double_integrator_has_a_lower_gain_margin() {
        // C = kd s² + kp s + ki over s, plant 1/s²: L = (s² + 4 s + 2)/s³.
        let l = Loop::new(vec![1.0, 4.0, 2.0], vec![1.0, 0.0, 0.0, 0.0]);
        let m = l.margins();
        assert_eq!(m.gain_up_db, f64::INFINITY);
        // L(jω) = −4/ω² + j(2 − ω²)/ω³ is real at ω² = 2, L = −2: half the
        // gain is the limit (s³ + K(s² + 4s + 2) is stable for K > 1/2).
        close(m.gain_down_db, 20.0 * 0.5f64.log10(), 1e-6);
        assert!(m.phase_deg > 0.0 && m.phase_deg < 90.0, "{m:?}");
        let worst = m.worst(Margins {
            phase_deg: 10.0,
            crossover_rad_s: Some(1.0),
            ..m
        });
        assert_eq!((worst.phase_deg, worst.crossover_rad_s), (10.0, Some(1.0)));
    }

    #[test]
    fn series_and_closed_loops() {
        let a = Loop::new(vec![2.0], vec![1.0, 1.0]);
        let b = Loop::new(vec![1.0, 0.0], vec![1.0, 3.0]);
        let ab = a.then(&b);
        assert_eq!(
            (ab.num.clone(), ab.den.clone()),
            (vec![2.0, 0.0], vec![1.0, 4.0, 3.0])
        );
        let t = a.closed();
        assert_eq!((t.num, t.den), (vec![2.0], vec![1.0, 3.0]));
        close((ab.at(2.0) - a.at(2.0) * b.at(2.0)).norm(), 0.0, 1e-12);
    }
}
