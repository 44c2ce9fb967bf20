//! The statistics of a campaign's metrics: per-metric quantiles and the
//! success rate's confidence interval.

/// z of a two-sided 95 % normal interval.
const Z95: f64 = 1.959_963_984_540_054;

/// mean, p5, p50, p95, max of one metric over the runs that have it.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    /// Runs that have the metric.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// 5th percentile (`quantile`).
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// The statistics of `values`; `None` when there are none.
    pub(crate) fn of(values: &[f64]) -> Option<Stats> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        Some(Stats {
            count: v.len(),
            mean: v.iter().sum::<f64>() / v.len() as f64,
            p5: quantile(&v, 0.05),
            p50: quantile(&v, 0.50),
            p95: quantile(&v, 0.95),
            max: v[v.len() - 1],
        })
    }

    /// `mean`, `p5`, `p50`, `p95` or `max` by name.
    pub fn get(&self, stat: &str) -> Option<f64> {
        Some(match stat {
            "mean" => self.mean,
            "p5" => self.p5,
            "p50" => self.p50,
            "p95" => self.p95,
            "max" => self.max,
            _ => return None,
        })
    }
}

/// The statistics a summary gives per metric.
pub const STATS: &[&str] = &["mean", "p5", "p50", "p95", "max"];

/// The `p` quantile of sorted values, interpolated linearly between the
/// closest ranks (position `p·(n−1)`: numpy's default, R's type 7).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = p * (sorted.len() - 1) as f64;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    match sorted.get(lo + 1) {
        Some(hi) if frac > 0.0 => sorted[lo] + frac * (hi - sorted[lo]),
        _ => sorted[lo],
    }
}

/// The Wilson score interval (95 %) of `k` successes in `n` trials.
pub fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (n, p, z2) = (n as f64, k as f64 / n as f64, Z95 * Z95);
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}
