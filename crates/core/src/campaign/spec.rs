//! The campaign file: which mission, how many runs, which seed, the fixed
//! edits (`[set]`), the dispersions (`[vary]`) and the grid (`[grid]`).
//! Every error is located (file:line:col, the key, the reason), including a
//! varied key the mission loader rejects.

use super::design::{pin_design, Design};
use super::dist::{run_rng, run_seed, Vary};
use super::edit::{EditError, KeyPath};
use crate::mission::{line_col, Mission};
use std::path::{Path, PathBuf};

/// A campaign error with its location in the campaign file: the mission
/// error's shape (file:line:col, the entry such as `vary."airframe.mass_kg"`,
/// the reason), so both print alike.
pub type CampaignError = crate::mission::MissionError;

/// The keys a campaign file may have at the top level.
const TOP_KEYS: &[&str] = &[
    "name", "mission", "runs", "seed", "design", "set", "vary", "grid", "optimize",
];

/// A varied key: a distribution (`[vary]`) or a list of grid values.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// Drawn per run from a distribution.
    Vary(Vary),
    /// Each of these values in turn, `runs` samples at each.
    Grid(Vec<toml::Value>),
}

/// One column of `runs.csv` that a campaign varies.
#[derive(Debug, Clone, PartialEq)]
pub struct Varied {
    /// The mission field it sets (dotted path, as written).
    pub key: KeyPath,
    /// Where its values come from.
    pub source: Source,
}

/// A loaded campaign: the mission table with `[set]` applied and what
/// each run changes in it.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The campaign's `name`.
    pub name: String,
    /// The campaign file as given (for messages).
    pub file: String,
    /// The campaign file's text, to locate errors in it.
    pub(crate) src: String,
    /// The mission file (its `mission` key, resolved against the campaign file's directory).
    pub mission_path: PathBuf,
    /// The mission's table with `[set]` applied.
    pub base: toml::Table,
    /// Monte-Carlo samples per grid point.
    pub runs: u64,
    /// The campaign seed every run's seed derives from (`run_seed`).
    pub seed: u64,
    /// Grid keys first (the last varies fastest), then the `[vary]` keys,
    /// each group in the file's (alphabetical) key order: the CSV columns.
    pub varied: Vec<Varied>,
    /// The rest of the file (e.g. an optimisation study's `[optimize]`).
    pub optimize: Option<toml::Value>,
    /// Which airframe the runs' autopilot is designed on.
    pub design: Design,
}

impl Campaign {
    /// Reads and checks a campaign file.
    pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
        let file = path.display().to_string();
        let src = std::fs::read_to_string(path)
            .map_err(|e| CampaignError::in_file(&file, format!("cannot read: {e}")))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml(&src, &file, dir)
    }

    /// Parses and checks campaign text; `mission` is relative to `dir`.
    pub fn from_toml(src: &str, file: &str, dir: &Path) -> Result<Campaign, CampaignError> {
        let ctx = Ctx { file, src };
        let root: toml::Table = src.parse().map_err(|e: toml::de::Error| {
            CampaignError::at_offset(file, src, e.span().map(|s| s.start), e.message().trim())
        })?;
        ctx.check_top_keys(&root)?;
        let mission_rel = match root.get("mission") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(other) => {
                return Err(ctx.err(
                    &["mission"],
                    format!("expected a path (string), got a {}", other.type_str()),
                ))
            }
            None => {
                return Err(ctx.err(
                    &[],
                    "no `mission`: give the mission file, relative to this file",
                ))
            }
        };
        let count = |key: &str, default: u64, min: u64| -> Result<u64, CampaignError> {
            match root.get(key) {
                None => Ok(default),
                Some(toml::Value::Integer(i)) if *i >= min as i64 => Ok(*i as u64),
                Some(v) => {
                    Err(ctx.err(&[key], format!("expected a whole number ≥ {min}, got {v}")))
                }
            }
        };
        let runs = count("runs", 1, 1)?;
        let seed = count("seed", 0, 0)?;
        let name = match root.get("name") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => return Err(ctx.err(&["name"], format!("expected a string, got {v}"))),
            None => Path::new(file)
                .file_stem()
                .map_or("campaign".into(), |s| s.to_string_lossy().into_owned()),
        };
        let design = Design::from_toml(root.get("design")).map_err(|m| ctx.err(&["design"], m))?;
        let mission_path = dir.join(&mission_rel);
        let mission_file = mission_path.display().to_string();
        let mut base = ctx.read_mission(&mission_path)?;

        let set = ctx.section(&root, "set")?;
        for (k, v) in &set {
            let key = ctx.key("set", k)?;
            key.set(&mut base, v.clone())
                .map_err(|m| ctx.err(&["set", k], m.to_string()))?;
            check_mission(&base, &mission_file).map_err(|m| ctx.err(&["set", k], m.to_string()))?;
        }
        let mut varied = Vec::new();
        for (k, v) in ctx.section(&root, "grid")? {
            let key = ctx.key("grid", &k)?;
            let values = v
                .as_array()
                .filter(|a| !a.is_empty())
                .ok_or_else(|| {
                    ctx.err(
                        &["grid", &k],
                        "expected a non-empty array of the values to fly",
                    )
                })?
                .clone();
            varied.push(Varied {
                key,
                source: Source::Grid(values),
            });
        }
        for (k, v) in ctx.section(&root, "vary")? {
            let key = ctx.key("vary", &k)?;
            if varied.iter().any(|w| w.key == key) {
                return Err(ctx.err(&["vary", &k], "is already a [grid] key"));
            }
            let vary = Vary::from_toml(&v).map_err(|m| ctx.err(&["vary", &k], m.to_string()))?;
            varied.push(Varied {
                key,
                source: Source::Vary(vary),
            });
        }
        let airframe_varied = varied.iter().any(|w| w.key.text.starts_with("airframe."));
        if design == Design::Nominal && airframe_varied {
            pin_design(&mut base, &mission_file)
                .map_err(|m| ctx.err(&["design"], m.to_string()))?;
        }
        ctx.check_varied(&base, &varied, &mission_file)?;
        Ok(Campaign {
            name,
            file: file.into(),
            src: src.into(),
            mission_path,
            base,
            runs,
            seed,
            varied,
            optimize: root.get("optimize").cloned(),
            design,
        })
    }

    /// Grid points × Monte-Carlo samples.
    pub fn total_runs(&self) -> u64 {
        self.grid_points() * self.runs
    }

    fn grid_points(&self) -> u64 {
        self.varied
            .iter()
            .filter_map(|w| match &w.source {
                Source::Grid(v) => Some(v.len() as u64),
                Source::Vary(_) => None,
            })
            .product()
    }

    /// The run's own seed.
    pub fn run_seed(&self, run: u64) -> u64 {
        run_seed(self.seed, run)
    }

    /// The values run `run` flies, in column order: its grid point (run /
    /// `runs`, the last grid key fastest), then one draw per `[vary]` key
    /// from the run's own generator.
    pub fn values(&self, run: u64) -> Vec<toml::Value> {
        let mut point = run / self.runs;
        let mut grid: Vec<toml::Value> = Vec::new();
        for w in self.varied.iter().rev() {
            if let Source::Grid(v) = &w.source {
                let n = v.len() as u64;
                grid.push(v[(point % n) as usize].clone());
                point /= n;
            }
        }
        grid.reverse();
        let mut rng = run_rng(self.run_seed(run));
        let mut grid = grid.into_iter();
        self.varied
            .iter()
            .map(|w| match &w.source {
                Source::Grid(_) => grid.next().expect("one value per grid key"),
                Source::Vary(d) => d.sample(&mut rng),
            })
            .collect()
    }

    /// The mission table of run `run` (its values and seed applied), with
    /// `extra` edits (an optimiser's parameters) applied first.
    pub fn mission_table(
        &self,
        run: u64,
        extra: &[(KeyPath, toml::Value)],
    ) -> Result<(toml::Table, Vec<toml::Value>), MissionTableError> {
        let mut t = self.base.clone();
        for (k, v) in extra {
            k.set(&mut t, v.clone())?;
        }
        let values = self.values(run);
        for (w, v) in self.varied.iter().zip(&values) {
            w.key.set(&mut t, v.clone())?;
        }
        t.insert(
            "seed".into(),
            toml::Value::Integer(self.run_seed(run) as i64),
        );
        Ok((t, values))
    }

    /// An error located at an entry of the campaign file (a top-level key,
    /// or a section and a key in it, e.g. `["optimize", "objective"]`).
    pub fn err(&self, path: &[&str], message: impl Into<String>) -> CampaignError {
        Ctx {
            file: &self.file,
            src: &self.src,
        }
        .err(path, message)
    }

    /// Whether the mission table `t` loads and can be flown.
    pub fn check_table(&self, t: &toml::Table) -> Result<(), MissionTableError> {
        check_mission(t, &self.mission_file())
    }

    /// The name the runs' missions are loaded under (in their messages).
    pub fn mission_file(&self) -> String {
        self.mission_path.display().to_string()
    }
}

/// Loads a mission table through the mission loader (its text form), so
/// an edited mission is checked exactly like a file.
pub fn load_table(t: &toml::Table, file: &str) -> Result<Mission, MissionTableError> {
    let text = toml::to_string(t).map_err(|e| MissionTableError::Toml(e.to_string()))?;
    Mission::from_toml(&text, file, None).map_err(|e| MissionTableError::Refused {
        field: e.field,
        message: e.message,
    })
}

fn check_mission(t: &toml::Table, file: &str) -> Result<(), MissionTableError> {
    let m = load_table(t, file)?;
    crate::sim::Simulation::new(m)?;
    Ok(())
}

/// Why an edited mission table is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionTableError {
    /// A campaign's edit does not apply to the table.
    #[error(transparent)]
    Edit(#[from] EditError),
    /// The table does not print as TOML.
    #[error("the mission as TOML: {0}")]
    Toml(String),
    /// The mission loader refuses it. The location would be in the
    /// regenerated text, not the file: only the field and the reason.
    #[error("{}", refused(.field.as_deref(), .message))]
    Refused {
        /// The dotted field, when the loader names one.
        field: Option<String>,
        /// The loader's reason.
        message: String,
    },
    /// It loads but this build cannot fly it.
    #[error(transparent)]
    NotFlyable(#[from] crate::sim::SimError),
}

fn refused(field: Option<&str>, message: &str) -> String {
    match field {
        Some(f) => format!("`{f}`: {message}"),
        None => message.to_string(),
    }
}

struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    /// No key but the known ones at the top level.
    fn check_top_keys(&self, root: &toml::Table) -> Result<(), CampaignError> {
        for k in root.keys() {
            if !TOP_KEYS.contains(&k.as_str()) {
                return Err(self.err(
                    &[k],
                    format!(
                        "unknown key `{k}`{} (valid keys: {})",
                        crate::mission::suggest(k, TOP_KEYS),
                        TOP_KEYS
                            .iter()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The mission file's table; it must load as it is, before anything
    /// is changed.
    fn read_mission(&self, path: &Path) -> Result<toml::Table, CampaignError> {
        let mission_file = path.display().to_string();
        let mission_src = std::fs::read_to_string(path)
            .map_err(|e| self.err(&["mission"], format!("cannot read {}: {e}", path.display())))?;
        let base: toml::Table = mission_src.parse().map_err(|e: toml::de::Error| {
            self.err(
                &["mission"],
                format!("{mission_file}: {}", e.message().trim()),
            )
        })?;
        Mission::from_toml(&mission_src, &mission_file, None)
            .map_err(|e| self.err(&["mission"], e.to_string()))?;
        Ok(base)
    }

    /// The entries of section `name`, in alphabetical order whatever the
    /// TOML map keeps: the column order.
    fn section(
        &self,
        root: &toml::Table,
        name: &str,
    ) -> Result<Vec<(String, toml::Value)>, CampaignError> {
        match root.get(name) {
            None => Ok(Vec::new()),
            Some(toml::Value::Table(t)) => {
                let mut e: Vec<_> = t.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
                e.sort_by(|a, b| a.0.cmp(&b.0));
                Ok(e)
            }
            Some(v) => Err(self.err(
                &[name],
                format!("expected a table [{name}], got a {}", v.type_str()),
            )),
        }
    }

    /// The key `k` of section `sec`, parsed; never the mission seed.
    fn key(&self, sec: &str, k: &str) -> Result<KeyPath, CampaignError> {
        let key = KeyPath::parse(k).map_err(|m| self.err(&[sec, k], m.to_string()))?;
        if k == "seed" {
            return Err(self.err(
                &[sec, k],
                "the mission seed is the run's own seed (from the campaign `seed` and the run index): vary the campaign `seed` instead",
            ));
        }
        Ok(key)
    }

    /// Each varied key alone, at each of its grid values or a typical
    /// draw, must give a mission the loader accepts.
    fn check_varied(
        &self,
        base: &toml::Table,
        varied: &[Varied],
        mission_file: &str,
    ) -> Result<(), CampaignError> {
        for w in varied {
            let sec = match w.source {
                Source::Grid(_) => "grid",
                Source::Vary(_) => "vary",
            };
            let values = match &w.source {
                Source::Grid(v) => v.clone(),
                Source::Vary(d) => vec![d.representative()],
            };
            for v in values {
                let mut t = base.clone();
                w.key
                    .set(&mut t, v.clone())
                    .map_err(|m| self.err(&[sec, &w.key.text], m.to_string()))?;
                check_mission(&t, mission_file).map_err(|m| {
                    self.err(
                        &[sec, &w.key.text],
                        format!("the mission loader rejects `{}` = {v}: {m}", w.key),
                    )
                })?;
            }
        }
        Ok(())
    }
    /// An error at the entry `path` (top-level key, or section and key).
    fn err(&self, path: &[&str], message: impl Into<String>) -> CampaignError {
        let (line, col) = entry_pos(self.src, path).unwrap_or((1, 1));
        // Dotted keys inside a section are quoted, as written in the file.
        let field = (!path.is_empty()).then(|| {
            path.iter()
                .enumerate()
                .map(|(i, k)| {
                    if i > 0 && k.contains(['.', '[']) {
                        format!("\"{k}\"")
                    } else {
                        k.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join(".")
        });
        CampaignError {
            file: self.file.into(),
            line: Some(line),
            col: Some(col),
            field,
            message: message.into(),
        }
    }
}

/// Line and column of a top-level key or of a key inside a section
/// (keys of `[vary]` are quoted dotted paths, which `mission::locate`
/// would split).
fn entry_pos(src: &str, path: &[&str]) -> Option<(usize, usize)> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(src).ok()?;
    fn find<'a>(t: &DeTable<'a>, k: &str) -> Option<(usize, toml::Spanned<DeValue<'a>>)> {
        t.iter()
            .find(|(kk, _)| kk.get_ref().as_ref() == k)
            .map(|(kk, v)| (kk.span().start, v.clone()))
    }
    let (mut pos, mut v) = find(root.get_ref(), path.first()?)?;
    for k in &path[1..] {
        let DeValue::Table(t) = v.get_ref() else {
            break;
        };
        match find(t, k) {
            Some((p, vv)) => {
                pos = p;
                v = vv;
            }
            None => break,
        }
    }
    Some(line_col(src, pos))
}
