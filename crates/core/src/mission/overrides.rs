//! Gain, transition and airframe overrides: their names checked against
//! the loops that exist, with suggestions, and merged onto the defaults.

use super::*;
use crate::problem::{Problem, Validate};

/// Manoeuvre parameters (the transitions') that a `[controller.SECTION]`
/// table may override: serde gives their names and types, [`Validate`]
/// their ranges, and `RESERVED` names keys set elsewhere.
pub trait ManoeuvreParams:
    Validate + Default + serde::Serialize + serde::de::DeserializeOwned
{
    /// The table's name under `[controller]`.
    const SECTION: &'static str;
    /// Keys that may not be set in the table, with the reason.
    const RESERVED: &'static [(&'static str, &'static str)] = &[];
}

impl ManoeuvreParams for crate::autopilot::transition::TransitionParams {
    const SECTION: &'static str = "transition";
    // One place decides the strategy, so none is silently ignored.
    const RESERVED: &'static [(&'static str, &'static str)] = &[(
        "strategy",
        "set `strategy` on the `transition` phase, not in [controller.transition]",
    )];
}

impl ManoeuvreParams for crate::autopilot::back_transition::BackTransitionParams {
    const SECTION: &'static str = "back_transition";
}

impl ManoeuvreParams for crate::autopilot::landing::LandingParams {
    const SECTION: &'static str = "landing";
}

impl ManoeuvreParams for crate::autopilot::failsafe::FailsafeParams {
    const SECTION: &'static str = "failsafe";
}

impl ManoeuvreParams for crate::autopilot::wind_laws::WindParams {
    const SECTION: &'static str = "wind";
}

/// `P`'s defaults with a `[controller.SECTION]` table applied; an error
/// names the field (dotted path) and the reason.
pub fn manoeuvre_params<P: ManoeuvreParams>(over: &toml::Table) -> Result<P, Problem> {
    let section = format!("controller.{}", P::SECTION);
    let at = |k: &str| format!("{section}.{k}");
    let mut table =
        toml::Table::try_from(P::default()).map_err(|e| Problem::new(&section, e.to_string()))?;
    let known: Vec<String> = table.keys().cloned().collect();
    let known: Vec<&str> = known.iter().map(|s| s.as_str()).collect();
    for (k, v) in over {
        if let Some((_, why)) = P::RESERVED.iter().find(|(name, _)| name == k) {
            return Err(Problem::new(at(k), *why));
        }
        if !table.contains_key(k) {
            return Err(Problem::new(
                at(k),
                format!(
                    "unknown {} parameter `{k}`{}",
                    P::SECTION.replace('_', "-"),
                    suggest(k, &known)
                ),
            ));
        }
        if let toml::Value::Float(x) = v {
            if !x.is_finite() {
                return Err(Problem::new(
                    at(k),
                    format!("must be a finite number, got {x}"),
                ));
            }
        }
        // Whole numbers are welcome where a float is meant (`hold_s = 1`).
        let v = match (v, &table[k]) {
            (toml::Value::Integer(i), toml::Value::Float(_)) => toml::Value::Float(*i as f64),
            (o, _) => o.clone(),
        };
        // One key at a time, so a type error names its key.
        let mut one = table.clone();
        one.insert(k.clone(), v.clone());
        toml::Value::Table(one)
            .try_into::<P>()
            .map_err(|e| Problem::new(at(k), explain_serde(e.message())))?;
        table.insert(k.clone(), v);
    }
    let params: P = toml::Value::Table(table)
        .try_into()
        .map_err(|e| Problem::new(&section, explain_serde(e.message())))?;
    params.check(&section)?;
    Ok(params)
}

/// Names a gain table accepts: loop → its keys (empty for a scalar).
pub(super) type GainNames = Vec<(String, Vec<String>)>;

pub(super) fn names_of(table: &toml::Table) -> GainNames {
    table
        .iter()
        .map(|(k, v)| match v {
            toml::Value::Table(t) => (k.clone(), t.keys().cloned().collect()),
            _ => (k.clone(), Vec::new()),
        })
        .collect()
}

pub(super) fn pid_keys() -> Vec<String> {
    let t = toml::Table::try_from(crate::control::PidGains::new(1.0, 0.0, 0.0, -1.0, 1.0))
        .unwrap_or_default();
    t.keys().cloned().collect()
}

/// The VTOL loop names of `gains` (a heading loop may always be added).
pub(super) fn vtol_loop_names(gains: &crate::autopilot::vtol::VtolGains) -> GainNames {
    let mut names = toml::Table::try_from(gains)
        .map(|t| names_of(&t))
        .unwrap_or_default();
    if !names.iter().any(|(k, _)| k == "heading") {
        names.push(("heading".into(), pid_keys()));
    }
    names
}

/// The fixed-wing gain names of the design, or `None` (names not
/// checked) when the design cannot run on this airframe.
pub(super) fn fixed_wing_names(
    design: Option<&crate::autopilot::fixed_wing::FixedWingGains>,
) -> Option<GainNames> {
    design
        .and_then(|g| toml::Table::try_from(g).ok())
        .map(|t| names_of(&t))
}

/// `[controller.vtol]` / `[controller.fixed_wing]`: every loop and gain a
/// known name (nearest one suggested), every value a finite number.
pub(super) fn check_gain_overrides(
    ctx: &Ctx,
    at: &str,
    over: &toml::Table,
    names: Option<&GainNames>,
) -> Result<(), MissionError> {
    for (loop_name, v) in over {
        let field = format!("{at}.{loop_name}");
        let known = names.and_then(|n| n.iter().find(|(k, _)| k == loop_name));
        if let (Some(n), None) = (names, known) {
            let all: Vec<&str> = n.iter().map(|(k, _)| k.as_str()).collect();
            return Err(ctx.err(
                field,
                format!(
                    "unknown loop or parameter `{loop_name}`{}",
                    suggest(loop_name, &all)
                ),
            ));
        }
        match v {
            toml::Value::Table(gains) => {
                if known.is_some_and(|(_, keys)| keys.is_empty()) {
                    return Err(ctx.err(field, "is a number, not a table of gains"));
                }
                for (k, g) in gains {
                    let gfield = format!("{field}.{k}");
                    if let Some((_, keys)) = known {
                        if !keys.iter().any(|x| x == k) {
                            let all: Vec<&str> = keys.iter().map(|s| s.as_str()).collect();
                            let valid: Vec<String> = all.iter().map(|k| format!("`{k}`")).collect();
                            return Err(ctx.err(
                                gfield,
                                format!(
                                    "unknown gain `{k}`{} (valid gains: {})",
                                    suggest(k, &all),
                                    valid.join(", ")
                                ),
                            ));
                        }
                    }
                    gain_value(ctx, &gfield, k, g)?;
                }
            }
            other => {
                if known.is_some_and(|(_, keys)| !keys.is_empty()) {
                    return Err(ctx.err(
                        &field,
                        format!(
                            "must be a table of gains (e.g. [{field}] kc = …), got a {}",
                            other.type_str()
                        ),
                    ));
                }
                gain_value(ctx, &field, loop_name, other)?;
            }
        }
    }
    Ok(())
}

pub(super) fn gain_value(
    ctx: &Ctx,
    field: &str,
    key: &str,
    v: &toml::Value,
) -> Result<(), MissionError> {
    match v {
        toml::Value::Boolean(_) => Ok(()),
        toml::Value::Integer(_) => Ok(()),
        // An infinite integral time means no integral.
        toml::Value::Float(x) if key == "ti" && x.is_infinite() && *x > 0.0 => Ok(()),
        toml::Value::Float(x) => finite(ctx, field, *x).map(|_| ()),
        other => Err(ctx.err(
            field,
            format!("must be a number, got a {}", other.type_str()),
        )),
    }
}

/// An integer written where a real is meant (`thrust_scale = [1, 1]`).
fn as_float(v: &toml::Value) -> toml::Value {
    match v {
        toml::Value::Integer(i) => toml::Value::Float(*i as f64),
        toml::Value::Array(xs) => toml::Value::Array(xs.iter().map(as_float).collect()),
        other => other.clone(),
    }
}

/// Built-in defaults ← `base` ← `overrides`, then checked by serde (unknown
/// keys rejected).
pub fn merge_airframe(
    base: Option<&toml::Table>,
    overrides: Option<&toml::Table>,
) -> Result<Airframe, Problem> {
    let at = |m: String| Problem::new("airframe", m);
    let mut table = toml::Table::try_from(Airframe::default()).map_err(|e| at(e.to_string()))?;
    for layer in [base, overrides].into_iter().flatten() {
        for (k, v) in layer {
            if !table.contains_key(k) {
                let known: Vec<&str> = table.keys().map(|s| s.as_str()).collect();
                return Err(at(format!(
                    "unknown airframe parameter `{k}`{}",
                    suggest(k, &known)
                )));
            }
            table.insert(k.clone(), as_float(v));
        }
    }
    toml::Value::Table(table)
        .try_into::<Airframe>()
        .map_err(|e| at(e.message().trim().to_string()))
}
