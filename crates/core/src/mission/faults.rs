//! `[[faults]]` as written and checked: each entry's kind decides which
//! keys it needs and which it may not have; every problem is located at
//! `faults[i].<key>`.

use super::located::{finite, Ctx};
use super::MissionError;
use crate::faults::{Axis, Effect, Fault, FaultKind, ImuSensor, Side};
use serde::Deserialize;

/// One `[[faults]]` entry as written; [`Fault`] is the checked form.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// When it begins (s from the start of the flight).
    pub t_s: f64,
    /// What fails.
    pub kind: FaultKind,
    /// How long it lasts (s); left out: to the end of the flight.
    pub duration_s: Option<f64>,
    /// The kind's amount (its unit depends on the kind).
    pub value: Option<f64>,
    /// The rotor or tilt servo, for the actuator kinds.
    pub side: Option<Side>,
    /// `imu_bias_step`: the gyro or the accelerometer.
    pub sensor: Option<ImuSensor>,
    /// `imu_bias_step`: the body axis.
    pub axis: Option<Axis>,
}

/// The checked faults; sensor faults need `sensors_on`.
pub(super) fn check(
    ctx: &Ctx,
    specs: &[FaultSpec],
    sensors_on: bool,
) -> Result<Vec<Fault>, MissionError> {
    specs
        .iter()
        .enumerate()
        .map(|(i, f)| check_one(ctx, i, f, sensors_on))
        .collect()
}

fn check_one(ctx: &Ctx, i: usize, f: &FaultSpec, sensors_on: bool) -> Result<Fault, MissionError> {
    let at = |key: &str| format!("faults[{i}].{key}");
    let kind = f.kind;
    finite(ctx, &at("t_s"), f.t_s)?;
    if f.t_s < 0.0 {
        return Err(ctx.err(at("t_s"), format!("must be ≥ 0, got {}", f.t_s)));
    }
    if let Some(d) = f.duration_s {
        if !(d.is_finite() && d > 0.0) {
            return Err(ctx.err(
                at("duration_s"),
                format!(
                    "must be a finite number > 0 (leave it out for a fault that stays), got {d}"
                ),
            ));
        }
    }
    if kind.is_sensor() && !sensors_on {
        return Err(ctx.err(
            at("kind"),
            format!("`{kind}` is a sensor fault: it needs `[sensors] enabled = true` on a closed-loop mission (without sensors the controllers read the true state)"),
        ));
    }
    let needs_side = !kind.is_sensor();
    let needs_value = !matches!(
        kind,
        FaultKind::GnssLoss | FaultKind::PitotBlocked | FaultKind::MotorOut | FaultKind::ServoStuck
    );
    let optional_value = kind == FaultKind::PitotBlocked;
    let is_imu = kind == FaultKind::ImuBiasStep;
    let unexpected = |key: &str| ctx.err(at(key), format!("`{kind}` takes no `{key}`"));
    let missing =
        |key: &str, what: &str| ctx.err(at(key), format!("`{kind}` needs `{key}` ({what})"));
    let side = match (f.side, needs_side) {
        (Some(s), true) => Some(s),
        (None, true) => return Err(missing("side", "\"right\" or \"left\"")),
        (Some(_), false) => return Err(unexpected("side")),
        (None, false) => None,
    };
    let side = || side.expect("checked above");
    if !is_imu {
        if f.sensor.is_some() {
            return Err(unexpected("sensor"));
        }
        if f.axis.is_some() {
            return Err(unexpected("axis"));
        }
    }
    let value = match f.value {
        Some(v) if needs_value || optional_value => Some(finite(ctx, &at("value"), v)?),
        Some(_) => return Err(unexpected("value")),
        None if needs_value => return Err(missing("value", value_unit(kind))),
        None => None,
    };
    let v = || value.expect("checked above");
    let effect = match kind {
        FaultKind::GnssLoss => Effect::GnssLoss,
        FaultKind::PitotBlocked => {
            if let Some(a) = value.filter(|a| *a < 0.0) {
                return Err(ctx.err(at("value"), format!("an airspeed must be ≥ 0, got {a}")));
            }
            Effect::PitotBlocked {
                airspeed_m_s: value,
            }
        }
        FaultKind::MagDisturbance => Effect::MagDisturbance {
            heading_error_deg: v(),
        },
        FaultKind::BaroStep => Effect::BaroStep { altitude_m: v() },
        FaultKind::ImuBiasStep => {
            let sensor = f
                .sensor
                .ok_or_else(|| missing("sensor", "\"gyro\" or \"accel\""))?;
            let axis = f
                .axis
                .ok_or_else(|| missing("axis", "\"x\", \"y\" or \"z\""))?;
            Effect::ImuBiasStep {
                sensor,
                axis,
                value: v(),
            }
        }
        FaultKind::MotorDegraded => {
            if !(0.0..=1.0).contains(&v()) {
                return Err(ctx.err(
                    at("value"),
                    format!("a thrust fraction must be within [0, 1], got {}", v()),
                ));
            }
            Effect::MotorDegraded {
                side: side(),
                fraction: v(),
            }
        }
        FaultKind::MotorOut => Effect::MotorOut { side: side() },
        FaultKind::ServoStuck => Effect::ServoStuck { side: side() },
        FaultKind::ServoOffset => Effect::ServoOffset {
            side: side(),
            offset_deg: v(),
        },
    };
    Ok(Fault {
        t_s: f.t_s,
        duration_s: f.duration_s,
        effect,
    })
}

/// What a kind's `value` means, for the message that asks for it.
fn value_unit(kind: FaultKind) -> &'static str {
    match kind {
        FaultKind::MagDisturbance => "the heading error, degrees",
        FaultKind::BaroStep => "the altitude step, m",
        FaultKind::ImuBiasStep => "the bias, rad/s for the gyro or m/s² for the accelerometer",
        FaultKind::MotorDegraded => "the thrust fraction, 0 to 1",
        FaultKind::ServoOffset => "the tilt offset, degrees",
        _ => "a number",
    }
}
