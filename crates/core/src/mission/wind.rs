//! `[wind]` checked by the atmosphere's own rules, each problem located at
//! `wind.<path>` in the file.

use super::located::Ctx;
use super::{MissionError, WindSpec};

/// The first problem of `[wind]`, in file order, as a located error.
pub(super) fn check(ctx: &Ctx, wind: &WindSpec) -> Result<(), MissionError> {
    match wind.validate().into_iter().next() {
        Some((path, message)) => Err(ctx.err(format!("wind.{path}"), message)),
        None => Ok(()),
    }
}
