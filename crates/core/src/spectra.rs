//! Power spectral densities of logged signals (Welch's method), so that an
//! oscillation — a limit cycle, noise reaching the servos — shows as a
//! peak at its frequency rather than as a thick line in a time plot.
//!
//! Welch: the signal is cut into segments overlapping by half, each has
//! its mean removed and a periodic Hann window applied, and the squared
//! magnitudes of their FFTs are averaged. The averaging trades frequency
//! resolution (`fs / segment`) for a spectrum whose peaks stand out of the
//! noise. The density is one-sided, in units² per Hz, scaled so that its
//! integral over frequency is the signal's variance (Parseval), as
//! `scipy.signal.welch(..., scaling="density")` does.

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// A one-sided power spectral density.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies (Hz): 0, fs/n, …, fs/2.
    pub freq_hz: Vec<f64>,
    /// Density at each bin (units² / Hz).
    pub density: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

impl Psd {
    /// Frequency spacing of the bins (Hz).
    pub fn resolution_hz(&self) -> f64 {
        self.freq_hz.get(1).copied().unwrap_or(0.0)
    }

    /// The frequency of the largest density above DC (Hz).
    pub fn peak_hz(&self) -> Option<f64> {
        self.density
            .iter()
            .enumerate()
            .skip(1)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| self.freq_hz[i])
    }

    /// The integral of the density over frequency: the signal's variance.
    pub fn power(&self) -> f64 {
        self.density.iter().sum::<f64>() * self.resolution_hz()
    }
}

/// Shortest segment worth a spectrum (a resolution of fs/16).
pub const MIN_SEGMENT: usize = 16;

/// Welch PSD of `x` sampled at `fs_hz`, with segments of `segment` samples
/// (shortened to the signal when it is shorter). `None` when fewer than
/// [`MIN_SEGMENT`] samples, a non-finite sample or a non-positive rate
/// leave nothing to estimate.
pub fn welch(x: &[f64], fs_hz: f64, segment: usize) -> Option<Psd> {
    let n = segment.min(x.len());
    if n < MIN_SEGMENT || !(fs_hz > 0.0 && fs_hz.is_finite()) || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    // Periodic Hann: the window of a length-n DFT (no zero at both ends).
    let window: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / n as f64).cos())
        .collect();
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(n);
    let bins = n / 2 + 1;
    let mut acc = vec![0.0; bins];
    let step = (n / 2).max(1);
    let mut segments = 0;
    let mut buf = vec![Complex::new(0.0, 0.0); n];
    let mut start = 0;
    while start + n <= x.len() {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((b, v), w) in buf.iter_mut().zip(seg).zip(&window) {
            *b = Complex::new((v - mean) * w, 0.0);
        }
        fft.process(&mut buf);
        for (a, b) in acc.iter_mut().zip(&buf) {
            *a += b.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let scale = 1.0 / (fs_hz * window_power * segments as f64);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            // One-sided: the negative frequencies fold onto the positive
            // ones, except DC and (n even) the Nyquist bin, which have no twin.
            let twin = k != 0 && !(n.is_multiple_of(2) && k == n / 2);
            a * scale * if twin { 2.0 } else { 1.0 }
        })
        .collect();
    let freq_hz = (0..bins).map(|k| k as f64 * fs_hz / n as f64).collect();
    Some(Psd {
        freq_hz,
        density,
        segments,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(f: f64, amp: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| 0.3 + amp * (std::f64::consts::TAU * f * k as f64 / fs).sin())
            .collect()
    }

    #[test]
    fn a_sine_peaks_at_its_frequency_with_its_power() {
        // 7.3 Hz at 50 Hz over 40 s, 256-sample segments (0.195 Hz bins).
        let (fs, f, amp) = (50.0, 7.3, 2.0);
        let psd = welch(&sine(f, amp, fs, 2000), fs, 256).unwrap();
        let peak = psd.peak_hz().unwrap();
        assert!(
            (peak - f).abs() <= psd.resolution_hz() / 2.0,
            "peak at {peak} Hz"
        );
        assert_eq!(psd.segments, 14, "half-overlapping segments");
        assert_eq!(psd.freq_hz.len(), 129);
        assert!((psd.freq_hz[128] - 25.0).abs() < 1e-12, "up to Nyquist");
        // Parseval: the density integrates to the sine's variance amp²/2
        // (the mean 0.3 is removed).
        assert!(
            (psd.power() - amp * amp / 2.0).abs() < 0.02,
            "{}",
            psd.power()
        );
        let top = psd.density.iter().copied().fold(0.0, f64::max);
        assert!(psd.density[0] < 1e-4 * top, "the mean is removed");
    }

    #[test]
    fn two_tones_are_told_apart_and_too_little_is_none() {
        let fs = 100.0;
        let x: Vec<f64> = sine(3.0, 1.0, fs, 4096)
            .iter()
            .zip(sine(20.0, 0.3, fs, 4096))
            .map(|(a, b)| a + b)
            .collect();
        let psd = welch(&x, fs, 512).unwrap();
        let at = |hz: f64| psd.density[(hz / psd.resolution_hz()).round() as usize];
        assert!(at(3.0) > 100.0 * at(10.0) && at(20.0) > 100.0 * at(10.0));
        assert!(at(3.0) > at(20.0));
        assert!(welch(&x[..10], fs, 512).is_none());
        assert!(welch(&[f64::NAN; 64], fs, 32).is_none());
        assert!(welch(&x, 0.0, 32).is_none());
        // A short signal: one segment as long as itself.
        assert_eq!(welch(&x[..100], fs, 512).unwrap().segments, 1);
    }
}
