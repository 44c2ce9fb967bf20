//! `[wind]` checked by the atmosphere's own rules, each problem located at
//! `wind.<path>` in the file.

use super::located::Ctx;
use super::{MissionError, WindSpec};
use crate::problem::Validate;

/// The first problem of `[wind]`, in file order, as a located error.
pub(super) fn check(ctx: &Ctx, wind: &WindSpec) -> Result<(), MissionError> {
    match wind.problems("wind").into_iter().next() {
        Some(p) => Err(ctx.err(p.path, p.message)),
        None => Ok(()),
    }
}
