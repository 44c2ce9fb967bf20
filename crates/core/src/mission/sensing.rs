//! `[sensors]` and `[estimator]` checked: each table validates itself
//! into (dotted path, message); the first problem becomes a located error.

use super::*;

/// The first bad sensor or estimator value, located at its key.
pub(super) fn check_sensing(
    ctx: &Ctx,
    sensors: &crate::sensors::SensorsConfig,
    estimator: &crate::estimator::EstimatorParams,
) -> Result<(), MissionError> {
    let first = sensors
        .validate()
        .into_iter()
        .chain(estimator.validate())
        .next();
    match first {
        Some((field, message)) => Err(ctx.err(field, message)),
        None => Ok(()),
    }
}
