//! The distributions of a campaign's `[vary]` entries, and the per-run
//! seeds: a run's values depend only on the campaign seed and its index.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// ChaCha stream of the campaign's own draws, apart from the streams the
/// mission's random processes use with the same (run) seed.
pub const SAMPLING_STREAM: u64 = 0xCA3F_A16E;

/// Truncated draws are resampled; a truncation must keep at least this
/// much of a normal (the interval overlaps mean ± 3 sd), so a draw ends.
const MAX_REJECTIONS: u32 = 1_000_000;

/// The i-th output of a SplitMix64 generator seeded with `seed`: each run
/// has its own well-mixed seed, computed without the others. Kept to 63
/// bits so that it fits a TOML integer (the mission's `seed`).
pub fn run_seed(seed: u64, run: u64) -> u64 {
    let mut z = seed.wrapping_add(run.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) >> 1
}

/// The generator of one run's draws.
pub fn run_rng(run_seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(run_seed);
    rng.set_stream(SAMPLING_STREAM);
    rng
}

/// A `[vary]` distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    /// `{ normal = [mean, sd] }`.
    Normal {
        /// Mean, in the field's unit.
        mean: f64,
        /// Standard deviation, in the field's unit.
        sd: f64,
    },
    /// `{ uniform = [lo, hi] }`.
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// `{ choice = [a, b, …] }`: one of the values, equally likely.
    Choice(Vec<toml::Value>),
}

/// A distribution with its optional truncation `truncate = [lo, hi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The distribution drawn from.
    pub(crate) dist: Dist,
    /// `(lo, hi)`: draws outside are resampled.
    pub(crate) truncate: Option<(f64, f64)>,
}

/// The keys a `[vary]` entry may have.
const KEYS: [&str; 4] = ["normal", "uniform", "choice", "truncate"];

/// What is wrong with a `[vary]` entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VaryError {
    /// The entry is not a table.
    #[error(
        "expected a distribution like {{ normal = [mean, sd] }}, {{ uniform = [lo, hi] }} \
         or {{ choice = [...] }}, got a {found}"
    )]
    NotATable {
        /// The TOML type given.
        found: &'static str,
    },
    /// A negative standard deviation.
    #[error("normal: the sd must be ≥ 0, got {sd}")]
    NegativeSd {
        /// The sd given.
        sd: f64,
    },
    /// A range with lo ≥ hi.
    #[error("{what}: needs lo < hi, got [{lo}, {hi}]")]
    EmptyRange {
        /// `uniform` or `truncate`.
        what: &'static str,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A choice among nothing.
    #[error("choice: expected a non-empty array of values")]
    EmptyChoice,
    /// A key that is not a distribution or `truncate`.
    #[error(
        "unknown key `{key}`{suggestion} (valid keys: `normal`, `uniform`, `choice`, `truncate`)"
    )]
    UnknownKey {
        /// The key given.
        key: String,
        /// ", did you mean …?" or nothing.
        suggestion: String,
    },
    /// More than one distribution.
    #[error("give one distribution: `normal`, `uniform` or `choice`")]
    SeveralDistributions,
    /// Only `truncate`.
    #[error("no distribution: give `normal`, `uniform` or `choice`")]
    NoDistribution,
    /// A truncation that keeps almost nothing of a normal.
    #[error(
        "truncate [{lo}, {hi}] keeps almost none of normal({mean}, {sd}): it must overlap mean ± 3 sd"
    )]
    TruncateOutsideNormal {
        /// Truncation's lower end.
        lo: f64,
        /// Truncation's upper end.
        hi: f64,
        /// The normal's mean.
        mean: f64,
        /// The normal's sd.
        sd: f64,
    },
    /// A truncation disjoint from a uniform.
    #[error("truncate [{lo}, {hi}] does not overlap uniform [{a}, {b}]")]
    TruncateOutsideUniform {
        /// Truncation's lower end.
        lo: f64,
        /// Truncation's upper end.
        hi: f64,
        /// The uniform's lower end.
        a: f64,
        /// The uniform's upper end.
        b: f64,
    },
    /// `truncate` on a `choice`.
    #[error("truncate applies to `normal` and `uniform` only")]
    TruncatedChoice,
    /// Not two finite numbers.
    #[error("{key}: expected two finite numbers [a, b]")]
    NotAPair {
        /// The key whose value it is.
        key: String,
    },
}

impl Vary {
    /// Reads `{ normal = [m, sd] }` and the like; the message says what is
    /// wrong with the entry.
    pub fn from_toml(v: &toml::Value) -> Result<Vary, VaryError> {
        let t = v.as_table().ok_or(VaryError::NotATable {
            found: v.type_str(),
        })?;
        let mut dist = None;
        let mut truncate = None;
        for (k, v) in t {
            match k.as_str() {
                "normal" => {
                    let [mean, sd] = pair(k, v)?;
                    if sd < 0.0 {
                        return Err(VaryError::NegativeSd { sd });
                    }
                    dist = Some(Dist::Normal { mean, sd });
                }
                "uniform" => {
                    let [lo, hi] = pair(k, v)?;
                    if lo >= hi {
                        return Err(VaryError::EmptyRange {
                            what: "uniform",
                            lo,
                            hi,
                        });
                    }
                    dist = Some(Dist::Uniform { lo, hi });
                }
                "choice" => {
                    let a = v
                        .as_array()
                        .filter(|a| !a.is_empty())
                        .ok_or(VaryError::EmptyChoice)?;
                    dist = Some(Dist::Choice(a.clone()));
                }
                "truncate" => {
                    let [lo, hi] = pair(k, v)?;
                    if lo >= hi {
                        return Err(VaryError::EmptyRange {
                            what: "truncate",
                            lo,
                            hi,
                        });
                    }
                    truncate = Some((lo, hi));
                }
                other => {
                    return Err(VaryError::UnknownKey {
                        key: other.to_string(),
                        suggestion: crate::mission::suggest(other, &KEYS),
                    })
                }
            }
        }
        if t.keys()
            .filter(|k| ["normal", "uniform", "choice"].contains(&k.as_str()))
            .count()
            > 1
        {
            return Err(VaryError::SeveralDistributions);
        }
        let dist = dist.ok_or(VaryError::NoDistribution)?;
        if let Some((lo, hi)) = truncate {
            match &dist {
                Dist::Normal { mean, sd } => {
                    if hi < mean - 3.0 * sd || lo > mean + 3.0 * sd {
                        return Err(VaryError::TruncateOutsideNormal {
                            lo,
                            hi,
                            mean: *mean,
                            sd: *sd,
                        });
                    }
                }
                Dist::Uniform { lo: a, hi: b } => {
                    if hi <= *a || lo >= *b {
                        return Err(VaryError::TruncateOutsideUniform {
                            lo,
                            hi,
                            a: *a,
                            b: *b,
                        });
                    }
                }
                Dist::Choice(_) => return Err(VaryError::TruncatedChoice),
            }
        }
        Ok(Vary { dist, truncate })
    }

    /// One draw.
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> toml::Value {
        let (lo, hi) = self.truncate.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        match &self.dist {
            Dist::Normal { mean, sd } => {
                let n = Normal::new(*mean, *sd).expect("sd checked ≥ 0");
                for _ in 0..MAX_REJECTIONS {
                    let x = n.sample(rng);
                    if (lo..=hi).contains(&x) {
                        return toml::Value::Float(x);
                    }
                }
                // Unreachable in practice: the interval overlaps mean ± 3 sd.
                toml::Value::Float(mean.clamp(lo, hi))
            }
            Dist::Uniform { lo: a, hi: b } => {
                // Truncating a uniform is the uniform on the intersection.
                let (a, b) = (a.max(lo), b.min(hi));
                toml::Value::Float(rng.random_range(a..b))
            }
            Dist::Choice(values) => values[rng.random_range(0..values.len())].clone(),
        }
    }

    /// A typical value, to check the key against the mission loader before
    /// flying: the mean, the middle, the first choice (within the truncation).
    pub fn representative(&self) -> toml::Value {
        let (lo, hi) = self.truncate.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        match &self.dist {
            Dist::Normal { mean, .. } => toml::Value::Float(mean.clamp(lo, hi)),
            Dist::Uniform { lo: a, hi: b } => {
                toml::Value::Float((0.5 * (a.max(lo) + b.min(hi))).clamp(lo, hi))
            }
            Dist::Choice(v) => v[0].clone(),
        }
    }
}

fn pair(key: &str, v: &toml::Value) -> Result<[f64; 2], VaryError> {
    let a = v.as_array().filter(|a| a.len() == 2);
    let nums: Option<Vec<f64>> = a.map(|a| {
        a.iter()
            .filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
            .collect()
    });
    match nums {
        Some(n) if n.len() == 2 && n.iter().all(|x| x.is_finite()) => Ok([n[0], n[1]]),
        _ => Err(VaryError::NotAPair {
            key: key.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vary(src: &str) -> Result<Vary, VaryError> {
        let t: toml::Table = format!("v = {src}").parse().unwrap();
        Vary::from_toml(&t["v"])
    }

    #[test]
    fn run_seeds_differ_and_do_not_depend_on_each_other() {
        let s: Vec<u64> = (0..1000).map(|i| run_seed(7, i)).collect();
        let mut u = s.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), 1000);
        assert!(s.iter().all(|x| *x < 1 << 63));
        assert_ne!(run_seed(7, 0), run_seed(8, 0));
        // SplitMix64 of 0: the first output of the reference generator is
        // 0xE220A8397B1DCDAF (Vigna's splitmix64.c), halved here.
        assert_eq!(run_seed(0, 0), 0xE220_A839_7B1D_CDAF >> 1);
    }

    #[test]
    fn bad_distributions_say_why() {
        for (src, why) in [
            ("{ normal = [1, -1] }", "sd must be ≥ 0"),
            ("{ uniform = [2, 1] }", "lo < hi"),
            ("{ choice = [] }", "non-empty"),
            ("{ nromal = [1, 1] }", "did you mean `normal`"),
            ("{ normal = [0, 1], truncate = [5, 6] }", "mean ± 3 sd"),
            ("3", "expected a distribution"),
        ] {
            let e = vary(src).unwrap_err().to_string();
            assert!(e.contains(why), "{src}: {e}");
        }
        assert!(vary("{ choice = [1, 2], truncate = [0, 1] }").is_err());
        assert!(vary("{ normal = [0, 1], uniform = [0, 1] }").is_err());
    }
}
