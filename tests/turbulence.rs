//! The generated turbulence has the intensities and spectra of MIL-F-8785C.
//!
//! Each check flies the atmosphere alone (no aircraft) straight north at
//! 15 m/s and a fixed height in calm mean air; with the aircraft heading
//! north, the NED components are u (north), v (east), w (down). Expected
//! values are written here from the standard's formulas, not taken from
//! the crate.
//!
//! Tolerances come from the record length against the correlation time
//! τ = L/V. For a stationary Gaussian sequence of N samples with known zero
//! mean and autocorrelation ρ_k, Var(σ̂²)/σ⁴ = (2/N) Σ_k ρ_k² (all lags), so
//! rel. std(σ̂) = ½ √((2/N) Σ ρ_k²); with the step d = Δt/τ,
//! ρ_k = e^{−|k|d} for u and (1 − |k|d/2) e^{−|k|d} for v, w (the
//! continuous limit: √(τ/(2T)) for u, √(5τ/(16T)) for v, w). Each estimate
//! must lie within 4 of its predicted standard deviations.
//!
//! The σ check samples every 0.1 s: the filters are exact for any step, so
//! the sample variance does not depend on it, and the dev profile's
//! unoptimised ChaCha makes 50 Hz records five times slower; the spectrum
//! check runs at the simulation's 50 Hz.

use nalgebra::Vector3;
use std::f64::consts::PI;
use vskye_core::atmosphere::{Atmosphere, TurbulenceLevel, WindSpec};

/// The control step (s): the spectrum check's sample interval.
const DT: f64 = 0.02;
/// The σ check's sample interval (s).
const DT_SIGMA: f64 = 0.1;
const V: f64 = 15.0;
const FT: f64 = 0.3048;
const KT: f64 = 1852.0 / 3600.0;
const SEEDS: [u64; 4] = [1, 2, 3, 0xdead_beef];

/// `n` samples (u, v, w) of the turbulence at `h_m` for one seed.
fn record(level: TurbulenceLevel, h_m: f64, seed: u64, n: usize, dt: f64) -> [Vec<f64>; 3] {
    let spec = WindSpec {
        turbulence: Some(level),
        ..WindSpec::default()
    };
    let mut atm = Atmosphere::new(&spec, seed);
    let v_ned = Vector3::new(V, 0.0, 0.0);
    let mut out = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for k in 0..n {
        let t = k as f64 * dt;
        let p_ned = Vector3::new(V * t, 0.0, -h_m);
        let s = atm.wind_ned(t, dt, &p_ned, &v_ned);
        assert_eq!(s.mean_ned, Vector3::zeros());
        for (o, x) in out.iter_mut().zip(s.turbulence_ned.iter()) {
            o.push(*x);
        }
    }
    out
}

/// The standard's expected (σ_u, σ_w, L_u, L_w) in m/s and m, low-altitude
/// formulas (h in ft).
fn low_altitude(h_m: f64, w20: f64) -> (f64, f64, f64, f64) {
    let h = (h_m / FT).max(10.0);
    let k = 0.177 + 0.000823 * h;
    let sw = 0.1 * w20;
    (sw / k.powf(0.4), sw, h / k.powf(1.2) * FT, h * FT)
}

/// Autocorrelation at lag k of u (first order) or v, w (second order),
/// d = Δt/τ.
fn rho(second_order: bool, d: f64, k: usize) -> f64 {
    let x = k as f64 * d;
    if second_order {
        (1.0 - 0.5 * x) * (-x).exp()
    } else {
        (-x).exp()
    }
}

/// Σ over all lags of f(ρ_k), summed until the terms vanish.
fn lag_sum(second_order: bool, d: f64, f: impl Fn(f64) -> f64) -> f64 {
    let kmax = (40.0 / d).ceil() as usize;
    f(rho(second_order, d, 0)) + 2.0 * (1..=kmax).map(|k| f(rho(second_order, d, k))).sum::<f64>()
}

#[test]
fn sigma_per_component_matches_the_standard() {
    let w20 = |l: TurbulenceLevel| match l {
        TurbulenceLevel::Light => 15.0 * KT,
        TurbulenceLevel::Moderate => 30.0 * KT,
        TurbulenceLevel::Severe => 45.0 * KT,
    };
    // (level, h, σ_u = σ_v, σ_w, L_u = L_v, L_w)
    let mut cases = Vec::new();
    for (level, h) in [
        (TurbulenceLevel::Light, 10.0),
        (TurbulenceLevel::Moderate, 50.0),
        (TurbulenceLevel::Severe, 150.0),
    ] {
        let (su, sw, lu, lw) = low_altitude(h, w20(level));
        cases.push((level, h, su, sw, lu, lw));
    }
    // 1000 m = 3281 ft, above 2000 ft: L = 1750 ft, σ from the moderate
    // (1e-3) curve of Fig. 7, linear between 1750 ft (9.6 ft/s) and
    // 3750 ft (10.6 ft/s).
    let h_ft = 1000.0 / FT;
    let s = (9.6 + (h_ft - 1750.0) / 2000.0 * (10.6 - 9.6)) * FT;
    cases.push((
        TurbulenceLevel::Moderate,
        1000.0,
        s,
        s,
        1750.0 * FT,
        1750.0 * FT,
    ));
    // 1500 ft: halfway between the low model at 1000 ft (σ = 0.1 W20,
    // L = 1000 ft) and the high model at 2000 ft (light curve: 6.9 ft/s at
    // 1750 ft, 7.4 at 3750 ft).
    let s_hi = (6.9 + 250.0 / 2000.0 * 0.5) * FT;
    let s = 0.5 * (0.1 * w20(TurbulenceLevel::Light) + s_hi);
    let l = 0.5 * (1000.0 + 1750.0) * FT;
    cases.push((TurbulenceLevel::Light, 1500.0 * FT, s, s, l, l));

    let mut report = String::new();
    let mut failed = false;
    for (level, h, su, sw, lu, lw) in cases {
        // Length for about 2.5 % (1σ) on σ_u: T = τ_u / (2 · 0.025²).
        let tau_u = lu / V;
        let tau_w = lw / V;
        let t_total = tau_u / (2.0 * 0.025f64.powi(2));
        let n = (t_total / DT_SIGMA / SEEDS.len() as f64).ceil() as usize;
        let mut sum_sq = [0.0; 3];
        let mut sum_cross = [0.0; 3]; // uv, uw, vw
        for seed in SEEDS {
            let r = record(level, h, seed, n, DT_SIGMA);
            for ((u, v), w) in r[0].iter().zip(&r[1]).zip(&r[2]) {
                sum_sq[0] += u * u;
                sum_sq[1] += v * v;
                sum_sq[2] += w * w;
                sum_cross[0] += u * v;
                sum_cross[1] += u * w;
                sum_cross[2] += v * w;
            }
        }
        let count = (n * SEEDS.len()) as f64;
        let sigma: Vec<f64> = sum_sq.iter().map(|s| (s / count).sqrt()).collect();
        let (du, dw) = (DT_SIGMA / tau_u, DT_SIGMA / tau_w);
        let rel_std_of =
            |second: bool, d: f64| 0.5 * (2.0 / count * lag_sum(second, d, |r| r * r)).sqrt();
        let rel_std = [
            rel_std_of(false, du),
            rel_std_of(true, du),
            rel_std_of(true, dw),
        ];
        let expect = [su, su, sw];
        for c in 0..3 {
            let err = sigma[c] / expect[c] - 1.0;
            let ok = err.abs() < 4.0 * rel_std[c];
            failed |= !ok;
            report.push_str(&format!(
                "{level:?} {h:.0} m {}: σ {:.4} expected {:.4} ({:+.2} %, tol ±{:.2} %){}\n",
                ["u", "v", "w"][c],
                sigma[c],
                expect[c],
                100.0 * err,
                400.0 * rel_std[c],
                if ok { "" } else { "  FAIL" }
            ));
        }
        // Independent components: the sample correlation of two
        // independent sequences has variance (1/N) Σ ρ_a,k ρ_b,k
        // ≤ (1/N) min(Σ |ρ_a,k|, Σ |ρ_b,k|).
        let abs_sum = [
            lag_sum(false, du, f64::abs),
            lag_sum(true, du, f64::abs),
            lag_sum(true, dw, f64::abs),
        ];
        for (i, (a, b)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
            let rho = sum_cross[i] / count / (sigma[a] * sigma[b]);
            let tol = 4.0 * (abs_sum[a].min(abs_sum[b]) / count).sqrt();
            let ok = rho.abs() < tol;
            failed |= !ok;
            report.push_str(&format!(
                "{level:?} {h:.0} m ρ_{}{}: {rho:+.4} (tol ±{tol:.4}){}\n",
                ["u", "v", "w"][a],
                ["u", "v", "w"][b],
                if ok { "" } else { "  FAIL" }
            ));
        }
    }
    println!("{report}");
    assert!(!failed, "{report}");
}

/// In-place radix-2 FFT of (re, im).
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    assert!(n.is_power_of_two());
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        let (ws, wc) = ang.sin_cos();
        for start in (0..n).step_by(len) {
            let (mut cr, mut ci) = (1.0, 0.0);
            for k in 0..len / 2 {
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * cr - im[b] * ci;
                let ti = re[b] * ci + im[b] * cr;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
                let nr = cr * wc - ci * ws;
                ci = cr * ws + ci * wc;
                cr = nr;
            }
        }
        len <<= 1;
    }
}

/// Welch's one-sided PSD (units²/Hz) with a Hann window and 50 % overlap,
/// summed into `acc` (bins 0..n/2); returns the number of segments.
fn welch_accumulate(x: &[f64], n: usize, acc: &mut [f64]) -> usize {
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 * (1.0 - (2.0 * PI * i as f64 / n as f64).cos()))
        .collect();
    let norm = 2.0 * DT / w.iter().map(|v| v * v).sum::<f64>();
    let mut segments = 0;
    let mut start = 0;
    let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
    while start + n <= x.len() {
        for i in 0..n {
            re[i] = x[start + i] * w[i];
            im[i] = 0.0;
        }
        fft(&mut re, &mut im);
        for k in 0..n / 2 {
            acc[k] += norm * (re[k] * re[k] + im[k] * im[k]);
        }
        segments += 1;
        start += n / 2;
    }
    segments
}

/// One-sided PSD of the process sampled every DT: the continuous one-sided
/// PSD folded from all its aliases (the discretisation is exact, so the
/// samples have exactly the continuous autocovariance).
fn aliased(s_one: impl Fn(f64) -> f64, f: f64) -> f64 {
    let fs = 1.0 / DT;
    (-400..=400).map(|k| s_one((f + k as f64 * fs).abs())).sum()
}

#[test]
fn power_spectra_match_the_dryden_forms() {
    // 10 m AGL, moderate: the shortest scales, so a record of a few hours
    // resolves both sides of the corner frequencies.
    let h = 10.0;
    let (su, sw, lu, lw) = low_altitude(h, 30.0 * KT);
    let (tau_u, tau_w) = (lu / V, lw / V);
    // Temporal one-sided PSDs per Hz (ω = ΩV, S(f) = 4π Φ(2πf/V)/V).
    let s_u = move |f: f64| su * su * 4.0 * tau_u / (1.0 + (2.0 * PI * f * tau_u).powi(2));
    let s_vw = |sigma: f64, tau: f64| {
        move |f: f64| {
            let x2 = (2.0 * PI * f * tau).powi(2);
            sigma * sigma * 2.0 * tau * (1.0 + 3.0 * x2) / (1.0 + x2).powi(2)
        }
    };
    type Psd = Box<dyn Fn(f64) -> f64>;
    let spectra: [(&str, Psd, f64); 3] = [
        ("u", Box::new(s_u), tau_u),
        ("v", Box::new(s_vw(su, tau_u)), tau_u),
        ("w", Box::new(s_vw(sw, tau_w)), tau_w),
    ];
    // Segments of 32768 samples (655 s ≥ 100 τ_u): bins of 1.5 mHz, the u
    // corner at bin 23.
    let nseg = 32768;
    let n = 17 * nseg / 2;
    let mut acc = vec![vec![0.0; nseg / 2]; 3];
    let mut k_total = 0;
    for seed in SEEDS {
        let r = record(TurbulenceLevel::Moderate, h, seed, n, DT);
        for c in 0..3 {
            let k = welch_accumulate(&r[c], nseg, &mut acc[c]);
            if c == 0 {
                k_total += k;
            }
        }
    }
    let df = 1.0 / (nseg as f64 * DT);
    let mut report = String::new();
    let mut failed = false;
    for (c, (name, s_one, tau)) in spectra.iter().enumerate() {
        let fc = 1.0 / (2.0 * PI * tau);
        for (lo, hi) in [(0.2, 0.6), (2.0, 6.0), (10.0, 30.0), (50.0, 150.0)] {
            let (f_lo, f_hi) = (lo * fc, (hi * fc).min(20.0));
            if f_lo >= f_hi {
                continue;
            }
            let bins: Vec<usize> =
                ((f_lo / df).ceil() as usize..=(f_hi / df).floor() as usize).collect();
            let ratio: f64 = bins
                .iter()
                .map(|&k| acc[c][k] / k_total as f64 / aliased(s_one, k as f64 * df))
                .sum::<f64>()
                / bins.len() as f64;
            // Per bin, Welch's estimate (Hann, 50 % overlap) over K
            // segments has rel. variance (1 + 2·0.167²)/K; neighbouring
            // bins of one segment correlate (Hann: 4/9, then 1/36), so the
            // mean over nb bins has rel. std ≈ √(1.06 · 1.94 / (K nb)).
            let std = (1.06 * 1.94 / (k_total as f64 * bins.len() as f64)).sqrt();
            let ok = (ratio - 1.0).abs() < 4.0 * std;
            failed |= !ok;
            report.push_str(&format!(
                "{name} {:.4}-{:.4} Hz ({lo}-{hi} × corner {:.4} Hz, {} bins): \
                 PSD / Dryden {ratio:.4} (tol ±{:.4}){}\n",
                f_lo,
                f_hi,
                fc,
                bins.len(),
                4.0 * std,
                if ok { "" } else { "  FAIL" }
            ));
        }
    }
    println!("K = {k_total} segments\n{report}");
    assert!(!failed, "{report}");
}
