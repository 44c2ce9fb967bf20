//! A study's objective and constraints: the quantities a campaign summary
//! gives, parsed from `[optimize]`'s strings.

use super::output::{Summary, STATS};
use super::runner::Columns;

/// A comparison of a constraint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cmp {
    /// `<=`
    Le,
    /// `>=`
    Ge,
}

/// `success_rate >= 0.99` or `transition.duration_s.p95 <= 6`.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// The constraint as written.
    pub text: String,
    /// `success_rate`, or a metric and a statistic.
    pub lhs: Quantity,
    /// The comparison.
    pub cmp: Cmp,
    /// The bound.
    pub rhs: f64,
}

/// A number a summary gives.
#[derive(Debug, Clone, PartialEq)]
pub enum Quantity {
    /// The fraction of runs that succeeded.
    SuccessRate,
    /// A statistic (`p95`, …) of a metric over the runs.
    Stat {
        /// The metric's column.
        metric: String,
        /// The statistic's name.
        stat: String,
    },
}

impl Quantity {
    /// Its value in a summary, if the summary has it (and it is finite).
    pub fn of(&self, s: &Summary) -> Option<f64> {
        match self {
            Quantity::SuccessRate => Some(s.success_rate),
            Quantity::Stat { metric, stat } => s.value(metric, stat).filter(|x| x.is_finite()),
        }
    }
}

/// What is wrong with a study's objective or constraint.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(super) enum QuantityError {
    #[error("unknown statistic `{stat}` (valid: {})", STATS.join(", "))]
    UnknownStat { stat: String },
    #[error("unknown metric `{metric}`{suggestion} (this campaign's: {known})")]
    UnknownMetric {
        metric: String,
        suggestion: String,
        known: String,
    },
    #[error(
        "`{text}`: expected `QUANTITY >= VALUE` or `<=`, QUANTITY being `success_rate` or `METRIC.STAT` (e.g. `transition.duration_s.p95`)"
    )]
    NoComparison { text: String },
    #[error("`{text}`: `{value}` is not a number")]
    NotANumber { text: String, value: String },
    #[error("`{text}`: `{quantity}` is not `success_rate` or `METRIC.STAT`")]
    NotAQuantity { text: String, quantity: String },
    #[error("`{text}`: {source}")]
    InConstraint {
        text: String,
        source: Box<QuantityError>,
    },
}

pub(super) fn quantity(
    cols: &Columns,
    metric: &str,
    stat: &str,
) -> Result<Quantity, QuantityError> {
    if metric == "success_rate" {
        return Ok(Quantity::SuccessRate);
    }
    if !STATS.contains(&stat) {
        return Err(QuantityError::UnknownStat {
            stat: stat.to_string(),
        });
    }
    let mut known: Vec<&str> = vec!["sim_time_s"];
    known.extend(cols.metrics.iter().map(String::as_str));
    if !known.contains(&metric) {
        return Err(QuantityError::UnknownMetric {
            metric: metric.to_string(),
            suggestion: crate::mission::suggest(metric, &known),
            known: known.join(", "),
        });
    }
    Ok(Quantity::Stat {
        metric: metric.into(),
        stat: stat.into(),
    })
}

pub(super) fn constraint(cols: &Columns, s: &str) -> Result<Constraint, QuantityError> {
    let (lhs, cmp, rhs) = if let Some((l, r)) = s.split_once(">=") {
        (l, Cmp::Ge, r)
    } else if let Some((l, r)) = s.split_once("<=") {
        (l, Cmp::Le, r)
    } else {
        return Err(QuantityError::NoComparison {
            text: s.to_string(),
        });
    };
    let rhs: f64 = rhs.trim().parse().map_err(|_| QuantityError::NotANumber {
        text: s.to_string(),
        value: rhs.trim().to_string(),
    })?;
    let lhs = lhs.trim();
    let q = if lhs == "success_rate" {
        Quantity::SuccessRate
    } else {
        let (m, st) = lhs
            .rsplit_once('.')
            .ok_or_else(|| QuantityError::NotAQuantity {
                text: s.to_string(),
                quantity: lhs.to_string(),
            })?;
        quantity(cols, m, st).map_err(|e| QuantityError::InConstraint {
            text: s.to_string(),
            source: Box::new(e),
        })?
    };
    Ok(Constraint {
        text: s.trim().into(),
        lhs: q,
        cmp,
        rhs,
    })
}
