//! `[sensors]` and `[estimator]` checked: each table validates itself
//! into located problems; the first problem becomes a located error.

use super::*;
use crate::problem::Validate;

/// The first bad sensor or estimator value, located at its key.
pub(super) fn check_sensing(
    ctx: &Ctx,
    sensors: &crate::sensors::SensorsConfig,
    estimator: &crate::estimator::EstimatorParams,
) -> Result<(), MissionError> {
    let first = sensors
        .problems("sensors")
        .into_iter()
        .chain(estimator.problems("estimator"))
        .next();
    match first {
        Some(p) => Err(ctx.err(p.path, p.message)),
        None => Ok(()),
    }
}
