//! The gains a mission flies with: the named VTOL set or the tuned design,
//! with the mission's `[controller.*]` overrides laid over them. Resolved
//! once, when the mission is loaded; the simulation only reads them.

use crate::autopilot::fixed_wing::{FixedWingGains, FwDesignError};
use crate::autopilot::vtol::VtolGains;
use crate::params::Airframe;
use crate::problem::{Problem, Validate};
use serde::{Deserialize, Serialize};

/// Which VTOL gain set to fly with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GainSet {
    /// This project's pole-placement design (default).
    #[default]
    Tuned,
    /// The authors' gains (limit-cycles in θ_v).
    Published,
}

impl GainSet {
    /// The set's name in a mission file.
    pub fn name(self) -> &'static str {
        match self {
            GainSet::Tuned => "tuned",
            GainSet::Published => "published",
        }
    }
}

/// Why a mission's gains do not resolve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainsError {
    /// A gain out of range, or an override that does not fit the gains,
    /// at its `controller.vtol…` / `controller.fixed_wing…` path.
    #[error(transparent)]
    Invalid(#[from] Problem),
    /// The fixed-wing design cannot run on this airframe.
    #[error("the fixed-wing design: {0}")]
    Design(#[from] FwDesignError),
    /// The gains do not convert to or from a TOML table.
    #[error("the gains as TOML: {0}")]
    Toml(String),
}

/// The path of the VTOL gains in a mission (and in `tuned_controller_toml`).
pub(crate) const VTOL_PATH: &str = "controller.vtol";
/// The path of the fixed-wing gains in a mission.
pub(crate) const FIXED_WING_PATH: &str = "controller.fixed_wing";

/// The resolved gains of a mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// The named VTOL set the VTOL gains start from.
    pub set: GainSet,
    /// The VTOL cascade's gains.
    pub vtol: VtolGains,
    /// The fixed-wing design with its overrides, or why it failed for this
    /// airframe (only an error when fixed-wing flight is asked for).
    pub fixed_wing: Result<FixedWingGains, GainsError>,
}

impl Gains {
    /// The named VTOL set and the fixed-wing design of `af`, no overrides;
    /// an error when the set alone is invalid for this airframe (a
    /// mission's overrides may be what makes it fly).
    pub fn named(af: &Airframe, set: GainSet) -> Result<Self, GainsError> {
        Self::resolve(af, set, None, None)
    }

    /// The named set and the fixed-wing design of `af` with a mission's
    /// `[controller.vtol]` and `[controller.fixed_wing]` tables overlaid.
    /// An error is a VTOL one; a fixed-wing one is kept in `fixed_wing`.
    pub fn resolve(
        af: &Airframe,
        set: GainSet,
        vtol_over: Option<&toml::Table>,
        fixed_wing_over: Option<&toml::Table>,
    ) -> Result<Self, GainsError> {
        Self::designed_or_pinned(af, set, vtol_over, fixed_wing_over)
            .overlaid(vtol_over, fixed_wing_over)
    }

    /// The named VTOL set and the fixed-wing design of `af`, unchecked and
    /// without overrides: the designs run here once, and a mission reads
    /// the loop names its overrides may use from the result before
    /// [`Gains::overlaid`] lays them on.
    pub fn designed(af: &Airframe, set: GainSet) -> Self {
        Self::designed_or_pinned(af, set, None, None)
    }

    /// [`Gains::designed`], except that a `[controller.vtol]` or
    /// `[controller.fixed_wing]` table complete on its own (every field
    /// the gains need, as `vskye-viz tune` writes them) is taken as the
    /// gains and that design is not run: pinned gains fly on an airframe
    /// the design would refuse, or one it would tune differently.
    pub fn designed_or_pinned(
        af: &Airframe,
        set: GainSet,
        vtol_over: Option<&toml::Table>,
        fixed_wing_over: Option<&toml::Table>,
    ) -> Self {
        let vtol = pinned(vtol_over).unwrap_or_else(|| match set {
            GainSet::Tuned => VtolGains::tuned(af),
            GainSet::Published => VtolGains::published(af),
        });
        let fixed_wing = match pinned(fixed_wing_over) {
            Some(g) => Ok(g),
            None => FixedWingGains::tuned(af).map_err(GainsError::from),
        };
        Self {
            set,
            vtol,
            fixed_wing,
        }
    }

    /// These gains with the overrides laid over and checked; an error is a
    /// VTOL one, a fixed-wing one is kept in `fixed_wing`.
    pub fn overlaid(
        self,
        vtol_over: Option<&toml::Table>,
        fixed_wing_over: Option<&toml::Table>,
    ) -> Result<Self, GainsError> {
        let vtol = with_overrides(self.vtol, vtol_over, VTOL_PATH)?;
        vtol.check(VTOL_PATH)?;
        let fixed_wing = self.fixed_wing.and_then(|g| {
            let g = with_overrides(g, fixed_wing_over, FIXED_WING_PATH)?;
            g.check(FIXED_WING_PATH)?;
            Ok(g)
        });
        Ok(Self {
            set: self.set,
            vtol,
            fixed_wing,
        })
    }
}

/// The tuned VTOL and fixed-wing gains of `af` as a mission `[controller]`
/// table (`vskye-viz tune`; committed as `assets/controller-tuned.toml`).
pub fn tuned_controller_toml(af: &Airframe) -> Result<String, GainsError> {
    let toml_err = |e: toml::ser::Error| GainsError::Toml(e.to_string());
    let mut controller = toml::Table::new();
    controller.insert("gains".into(), toml::Value::String("tuned".into()));
    let vtol = toml::Table::try_from(VtolGains::tuned(af)).map_err(toml_err)?;
    let fw = toml::Table::try_from(FixedWingGains::tuned(af)?).map_err(toml_err)?;
    controller.insert("vtol".into(), toml::Value::Table(vtol));
    controller.insert("fixed_wing".into(), toml::Value::Table(fw));
    let mut root = toml::Table::new();
    root.insert("controller".into(), toml::Value::Table(controller));
    let body = toml::to_string(&root).map_err(toml_err)?;
    Ok(format!(
        "# Tuned gains, regenerated by `vskye-viz tune` from the airframe:\n\
         # VTOL by pole placement on the linearised hover model (src/vtol.rs),\n\
         # fixed wing by pole placement on the linearised level-flight models\n\
         # seen through the rotor allocation (src/fixed_wing/design.rs). Paste into a\n\
         # mission to pin or edit them.\n\n{body}"
    ))
}

/// `base` with a mission's `[controller.*]` table overlaid (`merge_tables`).
/// Loop tables are located and checked field by field at mission check
/// time (mission/overrides.rs); here they are only overlaid.
fn with_overrides<G>(base: G, over: Option<&toml::Table>, path: &str) -> Result<G, GainsError>
where
    G: Serialize + serde::de::DeserializeOwned,
{
    let Some(over) = over else {
        return Ok(base);
    };
    let table = toml::Table::try_from(&base).map_err(|e| GainsError::Toml(e.to_string()))?;
    toml::Value::Table(merge_tables(table, over, path)?)
        .try_into::<G>()
        .map_err(|e| Problem::new(path, e.message().trim()).into())
}

/// `over` as gains on its own, when it gives every field they need (a
/// partial table, or one with a bad value, is an overlay: `None`).
fn pinned<G: serde::de::DeserializeOwned>(over: Option<&toml::Table>) -> Option<G> {
    let table = over?.iter().map(|(k, v)| (k.clone(), floats(v))).collect();
    toml::Value::Table(table).try_into().ok()
}

/// `v` with its integers, at any depth, turned into floats.
fn floats(v: &toml::Value) -> toml::Value {
    match v {
        toml::Value::Integer(i) => toml::Value::Float(*i as f64),
        toml::Value::Table(t) => {
            toml::Value::Table(t.iter().map(|(k, v)| (k.clone(), floats(v))).collect())
        }
        toml::Value::Array(xs) => toml::Value::Array(xs.iter().map(floats).collect()),
        other => other.clone(),
    }
}

/// Overlays `over` on `base` one level deep (tables of loop gains), turning
/// integers into floats; unknown names are errors with a suggestion.
fn merge_tables(
    mut base: toml::Table,
    over: &toml::Table,
    what: &str,
) -> Result<toml::Table, Problem> {
    let known: Vec<String> = base.keys().cloned().collect();
    for (k, v) in over {
        let v = match v {
            toml::Value::Integer(i) => toml::Value::Float(*i as f64),
            o => o.clone(),
        };
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(dst)), toml::Value::Table(src)) => {
                for (kk, vv) in src {
                    let vv = match vv {
                        toml::Value::Integer(i) => toml::Value::Float(i as f64),
                        o => o,
                    };
                    dst.insert(kk, vv);
                }
            }
            (Some(dst), v) => *dst = v,
            (None, _) => {
                let names: Vec<&str> = known.iter().map(|s| s.as_str()).collect();
                return Err(Problem::new(
                    what,
                    format!("unknown entry `{k}`{}", crate::params::suggest(k, &names)),
                ));
            }
        }
    }
    Ok(base)
}
