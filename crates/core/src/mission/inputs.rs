//! The scripted `[[inputs]]`: timed setpoint changes on control steps,
//! read straight into `SetpointCommand` by serde.

use super::*;

pub(super) fn check_inputs(
    ctx: &Ctx,
    inputs: &[InputSpec],
    ts: f64,
    duration_s: Option<f64>,
) -> Result<Vec<TimedInput>, MissionError> {
    let mut prev = 0.0;
    let mut out = Vec::new();
    for (i, s) in inputs.iter().enumerate() {
        check_time(ctx, i, s.t, prev, ts, duration_s)?;
        prev = s.t;
        out.push(TimedInput {
            t: s.t,
            command: command(ctx, i, &s.command)?,
        });
    }
    Ok(out)
}

/// An input's time: not backwards, on a control step, within the flight.
fn check_time(
    ctx: &Ctx,
    i: usize,
    t: f64,
    prev: f64,
    ts: f64,
    duration_s: Option<f64>,
) -> Result<(), MissionError> {
    let f = format!("inputs[{i}].t");
    finite(ctx, &f, t)?;
    if t < 0.0 {
        return Err(ctx.err(f, format!("must be ≥ 0 s, got {t}")));
    }
    if t < prev {
        return Err(ctx.err(
            f,
            format!("input times must not go backwards ({t} after {prev})"),
        ));
    }
    let k = (t / ts).round();
    if (t / ts - k).abs() > 1e-6 {
        return Err(ctx.err(
            f,
            format!("must fall on a control step (a multiple of {ts} s), got {t}"),
        ));
    }
    if let Some(d) = duration_s {
        if t > d + 1e-9 {
            return Err(ctx.err(
                f,
                format!("is after the end of the flight (duration = {d} s), got {t}"),
            ));
        }
    }
    Ok(())
}

/// The command of an input: serde reads it; a key it does not take, or a
/// value that is not a finite number, is an error naming that key.
fn command(ctx: &Ctx, i: usize, table: &toml::Table) -> Result<SetpointCommand, MissionError> {
    let f = |n: &str| format!("inputs[{i}].{n}");
    let cmd: SetpointCommand =
        toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| {
                let field = if table.contains_key("command") {
                    f("command")
                } else {
                    format!("inputs[{i}]")
                };
                ctx.err(field, explain_serde(e.message()))
            })?;
    let takes = cmd.fields();
    for (k, v) in table {
        if k == "command" {
            continue;
        }
        if !takes.contains(k) {
            let takes = if takes.is_empty() {
                "no fields".to_string()
            } else {
                takes
                    .iter()
                    .map(|w| format!("`{w}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            return Err(ctx.err(
                f(k),
                format!(
                    "is not used by a `{}` command (it takes {takes})",
                    cmd.name()
                ),
            ));
        }
        if let Some(x) = v.as_float() {
            finite(ctx, &f(k), x)?;
        }
    }
    Ok(cmd)
}
