//! The mission keys `compare` lists as differing: a flight's mission as
//! dotted keys (`controller.landing.hold_s`) with their values *after the
//! defaults are resolved*, so that a file stating a key at its default and
//! a file leaving it out read the same.
//!
//! The parts of a mission that resolve to values (the airframe, the gains,
//! the transition, back-transition, landing and wind-law parameters, the
//! timing, the wind, the sensors, the estimator) are serialised from the
//! resolved [`Mission`]; the gains are the ones flown, so varying the
//! airframe also lists the fixed-wing gains designed from it. The parts
//! that resolve to a plan rather than to values (`initial`, `phases`,
//! `inputs`, `faults`, `actuators`) are compared as written.

use anyhow::{Context, Result};
use serde::Serialize;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use vskye_core::mission::Mission;

/// The file's sections compared as written.
const AS_WRITTEN: [&str; 5] = ["initial", "phases", "inputs", "faults", "actuators"];

/// A key a flight's mission does not have (a phase the other has not).
pub const NOT_SET: &str = "(not set)";

fn value(what: &str, v: &impl Serialize) -> Result<Value> {
    serde_json::to_value(v).with_context(|| format!("writing the resolved `{what}` as keys"))
}

/// The mission flown (`mission`, loaded from `table`) as dotted keys and
/// their values (JSON text: strings quoted).
pub fn resolved_keys(mission: &Mission, table: &toml::Table) -> Result<BTreeMap<String, String>> {
    let fixed_wing = match &mission.gains.fixed_wing {
        Ok(g) => value("controller.fixed_wing", g)?,
        Err(e) => json!(format!("(no design: {e})")),
    };
    let resolved = [
        ("name", json!(mission.name)),
        ("description", json!(mission.description)),
        ("duration", json!(mission.duration_s)),
        ("seed", json!(mission.seed)),
        ("airframe", value("airframe", &mission.airframe)?),
        ("controller.gains", json!(mission.gains.set.name())),
        (
            "controller.vtol",
            value("controller.vtol", &mission.gains.vtol)?,
        ),
        ("controller.fixed_wing", fixed_wing),
        (
            "controller.transition",
            value("controller.transition", &mission.transition)?,
        ),
        (
            "controller.back_transition",
            value("controller.back_transition", &mission.back_transition)?,
        ),
        (
            "controller.wind",
            value("controller.wind", &mission.wind_control)?,
        ),
        (
            "controller.landing",
            value("controller.landing", &mission.landing)?,
        ),
        ("timing", value("timing", &mission.timing)?),
        ("wind", value("wind", &mission.wind)?),
        ("sensors", value("sensors", &mission.sensors)?),
        ("estimator", value("estimator", &mission.estimator)?),
    ];
    let mut out = BTreeMap::new();
    for (key, v) in &resolved {
        flatten(key, v, &mut out);
    }
    for key in AS_WRITTEN {
        if let Some(v) = table.get(key) {
            flatten(key, &value(key, v)?, &mut out);
        }
    }
    Ok(out)
}

/// The value's leaves as dotted keys (`phases[1].speed_m_s`); arrays of
/// numbers stay one value (`position_ned`).
fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, String>) {
    match v {
        Value::Object(t) => {
            for (k, v) in t {
                flatten(&format!("{prefix}.{k}"), v, out);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_object()) => {
            for (i, v) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), v, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// The keys whose values differ between the flights, with each flight's
/// value ([`NOT_SET`] where it has none), in key order.
pub fn differing(flights: &[&BTreeMap<String, String>]) -> Vec<(String, Vec<String>)> {
    let mut keys: Vec<&String> = flights.iter().flat_map(|f| f.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter_map(|k| {
            let vals: Vec<String> = flights
                .iter()
                .map(|f| f.get(k).cloned().unwrap_or_else(|| NOT_SET.into()))
                .collect();
            vals.iter()
                .any(|v| *v != vals[0])
                .then(|| (k.clone(), vals))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const STEPS: &str = include_str!("../../missions/vtol-steps.toml");

    fn keys(text: &str) -> BTreeMap<String, String> {
        let table: toml::Table = text.parse().unwrap();
        let m = vskye_core::campaign::spec::load_table(&table, "test.toml").unwrap();
        resolved_keys(&m, &table).unwrap()
    }

    fn diff(a: &str, b: &str) -> Vec<String> {
        differing(&[&keys(a), &keys(b)])
            .into_iter()
            .map(|d| d.0)
            .collect()
    }

    #[test]
    fn a_key_stated_at_its_default_differs_from_nothing() {
        let stated = format!(
            "{STEPS}\n[controller.landing]\nhold_s = 0.5\n[airframe]\nmass_kg = {}\n",
            vskye_core::params::Airframe::default().mass_kg
        );
        assert_eq!(diff(STEPS, &stated), Vec::<String>::new());
        // The default gain set stated or left out: the same.
        let unstated = STEPS.replace("gains = \"tuned\"", "");
        assert_ne!(unstated, STEPS);
        assert_eq!(diff(STEPS, &unstated), Vec::<String>::new());
        // Another set: its name, and the loop gains it brings.
        let published = STEPS.replace("gains = \"tuned\"", "gains = \"published\"");
        let d = diff(&published, &unstated);
        assert_eq!(d[0], "controller.gains", "{d:?}");
        assert!(d.len() > 1, "the set's gains differ too: {d:?}");
        assert!(
            d[1..].iter().all(|k| k.starts_with("controller.vtol.")),
            "{d:?}"
        );
    }

    #[test]
    fn a_nested_key_that_differs_is_named() {
        let other = format!("{STEPS}\n[controller.landing]\nhold_s = 0.8\n");
        assert_eq!(diff(STEPS, &other), ["controller.landing.hold_s"]);
        let d = differing(&[&keys(STEPS), &keys(&other)]);
        assert_eq!(d[0].1, ["0.5", "0.8"]);
        // A phase one mission has and the other has not.
        let more = format!("{STEPS}\n[[phases]]\nkind = \"land\"\n");
        let d = diff(STEPS, &more);
        assert!(d.contains(&"phases[1].kind".to_string()), "{d:?}");
    }
}
