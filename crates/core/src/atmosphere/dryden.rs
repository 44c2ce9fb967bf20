//! Dryden continuous turbulence, MIL-F-8785C form (§3.7.2): scale lengths
//! and intensities against height, and the three shaping filters.
//!
//! The filters march in *normalised distance* ξ = s/L (s = distance flown
//! through the air mass), where each component is a stationary process
//! with fixed parameters:
//! - u: z' = −z + √2 η (first order), u = σ_u z, so
//!   Φ_u(Ω) = σ_u² (2L_u/π) / (1 + (L_u Ω)²);
//! - v, w: z'' + 2z' + z = η, y = z + √3 z' (second order, double pole,
//!   zero at −1/√3), v = σ_v y, so Φ_v(Ω) = σ_v² (L_v/π)(1 + 3(L_v Ω)²)/(1 + (L_v Ω)²)².
//!
//! Each step is the exact discretisation of that stochastic system for the
//! step taken (dξ = V dt / L): the state transition e^{A dξ} and the
//! covariance of the integrated white noise Q = ∫₀^dξ e^{Aτ} B Bᵀ e^{Aᵀτ} dτ
//! (Van Loan), drawn through its Cholesky factor. The sampled sequence then
//! has exactly the continuous autocovariance at the sample times, for any
//! step — a zero-order hold would be exact only for a held input, which
//! white noise is not, and Tustin (JSBSim's ttTustin) warps the spectrum.
//! A varying L (the aircraft climbing) keeps the dimensionless state and
//! only changes how far it is marched per step (coefficients recomputed
//! every step); σ scales the output. The state starts in its stationary
//! distribution, so there is no start-up transient.

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::StandardNormal;

/// Feet to metres.
pub const FT: f64 = 0.3048;
/// Height (ft) below which the low-altitude model applies.
const LOW_TOP_FT: f64 = 1000.0;
/// Height (ft) above which the medium/high-altitude model applies.
const HIGH_BOTTOM_FT: f64 = 2000.0;
/// The standard clamps the low-altitude formulas at 10 ft.
const H_MIN_FT: f64 = 10.0;
/// Medium/high-altitude scale length, all components (MIL-F-8785C 3.7.2.1).
const L_HIGH_FT: f64 = 1750.0;

/// Altitudes (ft) of the exceedance table.
const POE_ALT_FT: [f64; 12] = [
    500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0, 75000.0,
    80000.0,
];
/// σ (ft/s) of MIL-F-8785C Fig. 7 (p. 49) for the light (1e-2), moderate
/// (1e-3) and severe (1e-5) exceedance curves, as tabulated in JSBSim
/// (JSBSim-Team/jsbsim `src/models/atmosphere/FGWinds.cpp`, `POE_Table`
/// rows 3, 4 and 6, commit 057361ed).
const POE_SIGMA_FT_S: [[f64; 12]; 3] = [
    [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    [
        15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1,
    ],
];
/// The W20 (kt) that names each table row: light, moderate, severe.
const POE_W20_KT: [f64; 3] = [15.0, 30.0, 45.0];

/// Intensities (m/s) and scale lengths (m) at one height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenScales {
    /// Longitudinal intensity σ_u (m/s).
    pub sigma_u: f64,
    /// Lateral intensity σ_v (m/s).
    pub sigma_v: f64,
    /// Vertical intensity σ_w (m/s).
    pub sigma_w: f64,
    /// Longitudinal scale length L_u (m).
    pub l_u: f64,
    /// Lateral scale length L_v (m).
    pub l_v: f64,
    /// Vertical scale length L_w (m).
    pub l_w: f64,
}

/// Piecewise-linear interpolation, held at the ends.
fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    for i in 1..xs.len() {
        if x <= xs[i] {
            let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
            return ys[i - 1] + t * (ys[i] - ys[i - 1]);
        }
    }
    ys[ys.len() - 1]
}

/// Medium/high-altitude σ (m/s) at `h_ft` for a W20 (m/s). The table is
/// indexed by exceedance probability, not W20: the named levels take their
/// curve exactly; another W20 interpolates linearly between the curves of
/// its neighbouring levels (through zero below light) and scales the
/// severe curve in proportion above 45 kt.
pub fn sigma_high_m_s(h_ft: f64, w20_m_s: f64) -> f64 {
    let w20_kt = w20_m_s / super::spec::KT_TO_M_S;
    let row = |i: usize| interp(&POE_ALT_FT, &POE_SIGMA_FT_S[i], h_ft) * FT;
    let sigma = if w20_kt >= POE_W20_KT[2] {
        row(2) * w20_kt / POE_W20_KT[2]
    } else if w20_kt <= POE_W20_KT[0] {
        row(0) * w20_kt / POE_W20_KT[0]
    } else {
        let i = if w20_kt <= POE_W20_KT[1] { 0 } else { 1 };
        let t = (w20_kt - POE_W20_KT[i]) / (POE_W20_KT[i + 1] - POE_W20_KT[i]);
        row(i) + t * (row(i + 1) - row(i))
    };
    sigma.max(0.0)
}

/// Low-altitude model at `h_ft` (clamped at 10 ft): (σ_u, σ_w, L_u, L_w),
/// σ in units of W20's, L in ft.
fn low(h_ft: f64, w20: f64) -> (f64, f64, f64, f64) {
    let h = h_ft.max(H_MIN_FT);
    let k04 = (0.177 + 0.000823 * h).powf(0.4);
    let sigma_w = 0.1 * w20;
    (sigma_w / k04, sigma_w, h / (k04 * k04 * k04), h)
}

/// MIL-F-8785C scales at `h_agl_m` for the wind speed at 20 ft `w20_m_s`:
/// the low-altitude model below 1000 ft, L = 1750 ft and the exceedance
/// table above 2000 ft, and between them a linear blend (in height) of the
/// two models' values at 1000 and 2000 ft (as MathWorks' Dryden block).
/// σ_v = σ_u and L_v = L_u throughout (8785C; not the 1797 halved scales).
pub fn dryden_scales(h_agl_m: f64, w20_m_s: f64) -> DrydenScales {
    let h_ft = h_agl_m / FT;
    let (su, sw, lu, lw) = if h_ft <= LOW_TOP_FT {
        low(h_ft, w20_m_s)
    } else {
        let s_high = sigma_high_m_s(h_ft.max(HIGH_BOTTOM_FT), w20_m_s);
        if h_ft >= HIGH_BOTTOM_FT {
            (s_high, s_high, L_HIGH_FT, L_HIGH_FT)
        } else {
            let (su0, sw0, lu0, lw0) = low(LOW_TOP_FT, w20_m_s);
            let t = (h_ft - LOW_TOP_FT) / (HIGH_BOTTOM_FT - LOW_TOP_FT);
            let mix = |a: f64, b: f64| a + t * (b - a);
            (
                mix(su0, s_high),
                mix(sw0, s_high),
                mix(lu0, L_HIGH_FT),
                mix(lw0, L_HIGH_FT),
            )
        }
    };
    DrydenScales {
        sigma_u: su,
        sigma_v: su,
        sigma_w: sw,
        l_u: lu * FT,
        l_v: lu * FT,
        l_w: lw * FT,
    }
}

/// ∫₀^d τ^m e^{−2τ} dτ for m = 0, 1, 2. The closed forms lose everything
/// to cancellation at the small steps a hover gives (d ≈ 1e-4: I₂ ≈ d³/3),
/// so below d = 0.1 the Taylor series is summed (terms fall as (2d)^k/k!;
/// 13 terms leave < 1e-17 relative).
fn moments(d: f64) -> [f64; 3] {
    if d < 0.1 {
        moments_series(d)
    } else {
        moments_closed(d)
    }
}

const SERIES_TERMS: usize = 13;

/// Coefficients (−2)^k / (k! (k + m + 1)) of I_m = d^{m+1} Σ_k c_{m,k} d^k.
const SERIES: [[f64; SERIES_TERMS]; 3] = {
    let mut c = [[0.0; SERIES_TERMS]; 3];
    let mut m = 0;
    while m < 3 {
        let mut a = 1.0;
        let mut k = 0;
        while k < SERIES_TERMS {
            c[m][k] = a / (k + m + 1) as f64;
            a *= -2.0 / (k + 1) as f64;
            k += 1;
        }
        m += 1;
    }
    c
};

fn moments_series(d: f64) -> [f64; 3] {
    let horner = |c: &[f64; SERIES_TERMS]| c.iter().rev().fold(0.0, |acc, &ck| acc * d + ck);
    [
        d * horner(&SERIES[0]),
        d * d * horner(&SERIES[1]),
        d * d * d * horner(&SERIES[2]),
    ]
}

fn moments_closed(d: f64) -> [f64; 3] {
    let e2 = (-2.0 * d).exp();
    [
        -0.5 * (-2.0 * d).exp_m1(),
        0.25 - e2 * (0.5 * d + 0.25),
        0.25 - e2 * (0.5 * d * d + 0.5 * d + 0.25),
    ]
}

/// One exact step of the second-order (v, w) filter over normalised
/// distance d: transition matrix and the Cholesky factor of Q.
#[derive(Debug, Clone, Copy)]
struct SecondOrderStep {
    /// e^{−d}.
    decay: f64,
    a: [[f64; 2]; 2],
    l11: f64,
    l21: f64,
    l22: f64,
}

impl SecondOrderStep {
    fn new(d: f64) -> Self {
        let e = (-d).exp();
        let a = [[e * (1.0 + d), e * d], [-e * d, e * (1.0 - d)]];
        // e^{Aτ}B = e^{−τ}(τ, 1 − τ): Q's entries from the moments.
        let [i0, i1, i2] = moments(d);
        let (q11, q12, q22) = (i2, i1 - i2, i0 - 2.0 * i1 + i2);
        let l11 = q11.max(0.0).sqrt();
        let (l21, l22) = if l11 > 0.0 {
            let l21 = q12 / l11;
            (l21, (q22 - l21 * l21).max(0.0).sqrt())
        } else {
            (0.0, 0.0)
        };
        SecondOrderStep {
            decay: e,
            a,
            l11,
            l21,
            l22,
        }
    }

    fn apply(&self, z: &mut [f64; 2], n1: f64, n2: f64) {
        let z0 = self.a[0][0] * z[0] + self.a[0][1] * z[1] + self.l11 * n1;
        let z1 = self.a[1][0] * z[0] + self.a[1][1] * z[1] + self.l21 * n1 + self.l22 * n2;
        *z = [z0, z1];
    }
}

/// √3: the zero of the v, w filters.
const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// The three shaping filters' dimensionless states.
#[derive(Debug, Clone, PartialEq)]
pub struct DrydenFilter {
    z_u: f64,
    z_v: [f64; 2],
    z_w: [f64; 2],
}

impl DrydenFilter {
    /// Drawn from the stationary distribution: z_u ~ N(0, 1), z_v, z_w ~
    /// N(0, I/4).
    pub fn stationary<R: Rng>(rng: &mut R) -> Self {
        let mut n = || -> f64 { rng.sample(StandardNormal) };
        DrydenFilter {
            z_u: n(),
            z_v: [0.5 * n(), 0.5 * n()],
            z_w: [0.5 * n(), 0.5 * n()],
        }
    }

    /// Marches the field `ds` metres through the air mass with the scales of
    /// the current height and returns (u, v, w) (m/s, turbulence axes).
    /// Five normals are drawn every call, whatever ds, so the stream stays
    /// aligned with the step count.
    pub fn step<R: Rng>(&mut self, ds: f64, s: &DrydenScales, rng: &mut R) -> Vector3<f64> {
        let n: [f64; 5] = std::array::from_fn(|_| rng.sample(StandardNormal));
        let du = ds / s.l_u;
        let dv = ds / s.l_v;
        let step_v = SecondOrderStep::new(dv);
        // L_u = L_v in MIL-F-8785C: the v step's e^{−d} is the u filter's.
        let a = if dv == du { step_v.decay } else { (-du).exp() };
        self.z_u = a * self.z_u + (-(-2.0 * du).exp_m1()).sqrt() * n[0];
        step_v.apply(&mut self.z_v, n[1], n[2]);
        SecondOrderStep::new(ds / s.l_w).apply(&mut self.z_w, n[3], n[4]);
        self.output(s)
    }

    /// (u, v, w) of the current state (m/s, turbulence axes).
    pub fn output(&self, s: &DrydenScales) -> Vector3<f64> {
        Vector3::new(
            s.sigma_u * self.z_u,
            s.sigma_v * (self.z_v[0] + SQRT_3 * self.z_v[1]),
            s.sigma_w * (self.z_w[0] + SQRT_3 * self.z_w[1]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn low_altitude_scales_follow_the_standard() {
        // The notes' table (V-Skye heights), from the formulas in feet.
        for (h_m, l_u_m, ratio) in [
            (10.0, 67.0, 1.89),
            (50.0, 202.0, 1.59),
            (300.0, 305.0, 1.00),
        ] {
            let s = dryden_scales(h_m, 10.0);
            assert!((s.l_u - l_u_m).abs() < 1.0, "L_u {} at {h_m} m", s.l_u);
            assert!((s.l_w - h_m).abs() < 1e-9);
            assert!((s.sigma_w - 1.0).abs() < 1e-12);
            assert!((s.sigma_u / s.sigma_w - ratio).abs() < 0.01);
            assert_eq!((s.sigma_u, s.l_u), (s.sigma_v, s.l_v));
        }
        // Clamped at 10 ft.
        assert_eq!(dryden_scales(0.0, 5.0), dryden_scales(10.0 * FT, 5.0));
        assert_eq!(dryden_scales(-4.0, 5.0), dryden_scales(1.0, 5.0));
    }

    #[test]
    fn high_altitude_uses_the_table_and_the_blend_is_continuous() {
        let w20 = super::super::spec::TurbulenceLevel::Moderate.w20_m_s();
        // 3750 ft is a table column: moderate 10.6 ft/s.
        let s = dryden_scales(3750.0 * FT, w20);
        assert!((s.sigma_w - 10.6 * FT).abs() < 1e-12);
        assert!((s.sigma_u - 10.6 * FT).abs() < 1e-12);
        assert!((s.l_u - 1750.0 * FT).abs() < 1e-9 && (s.l_w - 1750.0 * FT).abs() < 1e-9);
        // Continuous at 1000 and 2000 ft; halfway is the mean of the ends.
        let lo = dryden_scales(1000.0 * FT, w20);
        let hi = dryden_scales(2000.0 * FT, w20);
        for (a, b) in [
            (dryden_scales(1000.0 * FT + 1e-9, w20), lo),
            (dryden_scales(2000.0 * FT - 1e-9, w20), hi),
        ] {
            assert!((a.sigma_u - b.sigma_u).abs() < 1e-9 && (a.l_w - b.l_w).abs() < 1e-6);
        }
        let mid = dryden_scales(1500.0 * FT, w20);
        assert!((mid.sigma_w - 0.5 * (lo.sigma_w + hi.sigma_w)).abs() < 1e-12);
        assert!((mid.l_u - 0.5 * (lo.l_u + hi.l_u)).abs() < 1e-9);
        // 2000 ft interpolates the table between 1750 and 3750 ft.
        let t = 250.0 / 2000.0;
        assert!((hi.sigma_w - (9.6 + t * (10.6 - 9.6)) * FT).abs() < 1e-12);
    }

    #[test]
    fn numeric_w20_interpolates_between_the_named_curves() {
        let kt = super::super::spec::KT_TO_M_S;
        let h = 7500.0;
        assert!((sigma_high_m_s(h, 15.0 * kt) - 6.7 * FT).abs() < 1e-12);
        assert!((sigma_high_m_s(h, 45.0 * kt) - 23.6 * FT).abs() < 1e-12);
        assert!((sigma_high_m_s(h, 37.5 * kt) - 0.5 * (10.1 + 23.6) * FT).abs() < 1e-12);
        assert!((sigma_high_m_s(h, 90.0 * kt) - 2.0 * 23.6 * FT).abs() < 1e-12);
        assert_eq!(sigma_high_m_s(h, 0.0), 0.0);
    }

    #[test]
    fn noise_covariance_matches_its_closed_form_and_the_stationary_limit() {
        // Series and closed form agree where they meet (the closed form
        // loses ≈ 1e-16/I₂ to cancellation there) ...
        for d in [0.05, 0.1, 0.2] {
            let (a, b) = (moments_series(d), moments_closed(d));
            for m in 0..3 {
                assert!(
                    (a[m] - b[m]).abs() < 1e-11 * b[m].abs(),
                    "{d} {m}: {a:?} {b:?}"
                );
            }
        }
        // ... the leading terms hold at a hover's step ...
        let d = 1e-4;
        let q = moments(d);
        assert!((q[2] / (d * d * d / 3.0) - 1.0).abs() < 2e-4);
        // ... and a long step reaches the stationary covariance I/4:
        // Q = P∞ − A P∞ Aᵀ.
        for d in [0.05, 0.3, 2.0] {
            let s = SecondOrderStep::new(d);
            let a = s.a;
            let aat = |i: usize, j: usize| a[i][0] * a[j][0] + a[i][1] * a[j][1];
            let q11 = s.l11 * s.l11;
            let q12 = s.l11 * s.l21;
            let q22 = s.l21 * s.l21 + s.l22 * s.l22;
            assert!((q11 - 0.25 * (1.0 - aat(0, 0))).abs() < 1e-15);
            assert!((q12 + 0.25 * aat(0, 1)).abs() < 1e-15);
            assert!((q22 - 0.25 * (1.0 - aat(1, 1))).abs() < 1e-15);
        }
    }

    #[test]
    fn zero_distance_freezes_the_field() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut f = DrydenFilter::stationary(&mut rng);
        let s = dryden_scales(50.0, 15.0);
        let before = f.output(&s);
        let after = f.step(0.0, &s, &mut rng);
        assert_eq!(before, after);
    }
}
