//! Which airframe a campaign's autopilot is designed on: by default once,
//! on the nominal mission, so that `[vary]`/`[grid]` keys under `airframe.`
//! disperse the real aircraft and not the autopilot's model of it.

use super::spec::{load_table, MissionTableError};

/// Which airframe a campaign's autopilot is designed on (`design`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Design {
    /// Once, on the nominal mission (with `[set]`, each varied airframe key
    /// at the mission's own value): the runs' `airframe.` keys change the
    /// real aircraft only, as a controller tuned once flies a fleet whose
    /// builds it does not know.
    #[default]
    Nominal,
    /// `"per_run"`: each run designed on its own dispersed airframe, which
    /// measures the design method rather than one flight controller.
    PerRun,
}

impl Design {
    /// The campaign's `design` key (absent: `Nominal`).
    pub fn from_toml(v: Option<&toml::Value>) -> Result<Design, String> {
        match v {
            None => Ok(Design::Nominal),
            Some(toml::Value::String(s)) if s == "nominal" => Ok(Design::Nominal),
            Some(toml::Value::String(s)) if s == "per_run" => Ok(Design::PerRun),
            Some(v) => Err(format!("expected \"nominal\" or \"per_run\", got {v}")),
        }
    }
}

/// Writes the nominal mission's design airframe, every field, as its
/// `[controller.design_airframe]`: laid over each run's dispersed
/// `[airframe]`, it gives the autopilot the nominal model whatever the run
/// draws (the mission loader designs on it, the same gains every run).
pub(super) fn pin_design(base: &mut toml::Table, file: &str) -> Result<(), MissionTableError> {
    let nominal = load_table(base, file)?.design_airframe;
    let design =
        toml::Table::try_from(nominal).map_err(|e| MissionTableError::Toml(e.to_string()))?;
    let controller = base
        .entry("controller")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let toml::Value::Table(c) = controller else {
        return Err(MissionTableError::Toml(
            "`controller` is not a table".into(),
        ));
    };
    c.insert("design_airframe".into(), toml::Value::Table(design));
    Ok(())
}
