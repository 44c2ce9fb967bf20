//! `runs.csv`, `summary.json` and the printed table. The summary is always
//! computed from the table's text, so a merged table of shards gives the
//! unsharded summary exactly.

use super::runner::{Columns, RunRow};
use super::Error;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

pub use super::stats::{quantile, wilson, Stats, STATS};

/// The table of runs as CSV cells (header + one row per run); a cell that
/// needed quotes keeps them, so the text is written back unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct RunsTable {
    /// Column names: `run`, `seed`, the varied keys, `outcome`, `sim_time_s`, the metrics.
    pub header: Vec<String>,
    /// One row of cells per run, as many as the header.
    pub rows: Vec<Vec<String>>,
}

/// A number as the table writes it: the shortest text that reads back
/// to the same f64 (exponent form for tiny and huge values); empty for none.
fn num(x: Option<f64>) -> String {
    x.map_or(String::new(), |x| format!("{x:?}"))
}

fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => quote(s),
        toml::Value::Float(x) => format!("{x:?}"),
        other => quote(&other.to_string()),
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl RunsTable {
    /// The table of `rows` under the header of `cols`.
    pub fn new(cols: &Columns, rows: &[RunRow]) -> RunsTable {
        let mut header = vec!["run".to_string(), "seed".to_string()];
        header.extend(cols.keys.iter().cloned());
        header.push("outcome".into());
        header.push("sim_time_s".into());
        header.extend(cols.metrics.iter().cloned());
        let rows = rows
            .iter()
            .map(|r| {
                let mut c = vec![r.run.to_string(), r.seed.to_string()];
                c.extend(r.values.iter().map(cell));
                c.push(r.outcome.clone());
                c.push(num(r.sim_time_s));
                c.extend(r.metrics.iter().map(|m| num(*m)));
                c
            })
            .collect();
        RunsTable { header, rows }
    }

    /// The table as `runs.csv` text (one line per row, `parse` reads it back).
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        for line in std::iter::once(&self.header).chain(&self.rows) {
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// Reads a `runs.csv` back (as `to_csv` writes it).
    pub fn parse(text: &str) -> Result<RunsTable, OutputError> {
        let mut lines = text.lines().filter(|l| !l.is_empty()).map(split_csv);
        let header = lines.next().ok_or(OutputError::Empty)??;
        if header.first().map(String::as_str) != Some("run") || !header.contains(&"outcome".into())
        {
            return Err(OutputError::NotARunsTable);
        }
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            let l = l?;
            if l.len() != header.len() {
                return Err(OutputError::CellCount {
                    line: i + 2,
                    cells: l.len(),
                    header: header.len(),
                });
            }
            rows.push(l);
        }
        Ok(RunsTable { header, rows })
    }

    /// The run index of each row.
    pub fn run_indices(&self) -> Result<Vec<u64>, OutputError> {
        self.rows
            .iter()
            .map(|r| {
                r[0].parse()
                    .map_err(|_| OutputError::RunIndex(r[0].clone()))
            })
            .collect()
    }
}

fn split_csv(line: &str) -> Result<Vec<String>, OutputError> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for ch in line.chars() {
        match ch {
            '"' => {
                quoted = !quoted;
                cur.push(ch);
            }
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(ch),
        }
    }
    if quoted {
        return Err(OutputError::UnterminatedQuote(line.to_string()));
    }
    out.push(cur);
    Ok(out)
}

/// Why a shard's `runs.csv` or `summary.json` does not read back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OutputError {
    /// No header line.
    #[error("empty file")]
    Empty,
    /// The header lacks `run` first or `outcome`.
    #[error("not a campaign table (no `run` and `outcome` columns)")]
    NotARunsTable,
    /// A row with another number of cells than the header.
    #[error("line {line}: {cells} cells, the header has {header}")]
    CellCount {
        /// 1-based line number.
        line: usize,
        /// Cells on the line.
        cells: usize,
        /// Cells in the header.
        header: usize,
    },
    /// A `run` cell that is not a whole number.
    #[error("bad run index `{0}`")]
    RunIndex(String),
    /// A line whose quotes do not pair up.
    #[error("unterminated quote in `{0}`")]
    UnterminatedQuote(String),
    /// `summary.json` is not JSON (serde_json's message).
    #[error("{0}")]
    Json(String),
    /// `summary.json` has no run count.
    #[error("no `planned_runs`")]
    NoPlannedRuns,
    /// A shard whose columns or run count differ from the first shard's.
    #[error("not a shard of the same campaign (other columns or run count)")]
    OtherCampaign,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The campaign's name.
    pub name: String,
    /// Rows of this table.
    pub runs: u64,
    /// Runs of the whole campaign (all shards).
    pub planned_runs: u64,
    /// Shard `(k, n)` (1-based `k` of `n`) this table holds, if sharded.
    pub shard: Option<(u64, u64)>,
    /// Runs with outcome `completed`.
    pub completed: u64,
    /// `completed / runs` (0 for no runs).
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate.
    pub success_ci95: (f64, f64),
    /// Run count of each outcome.
    pub outcomes: BTreeMap<String, u64>,
    /// Every column after `outcome`, in table order.
    pub metrics: Vec<(String, Option<Stats>)>,
}

impl Summary {
    /// The summary of table `t`, from its text alone (so merged shards
    /// give the unsharded summary).
    pub fn of(name: &str, t: &RunsTable, planned_runs: u64, shard: Option<(u64, u64)>) -> Summary {
        let oc = t
            .header
            .iter()
            .position(|h| h == "outcome")
            .expect("checked");
        let mut outcomes = BTreeMap::new();
        for r in &t.rows {
            *outcomes.entry(r[oc].clone()).or_insert(0) += 1;
        }
        let completed = outcomes.get("completed").copied().unwrap_or(0);
        let n = t.rows.len() as u64;
        let metrics = t.header[oc + 1..]
            .iter()
            .enumerate()
            .map(|(j, name)| {
                let vals: Vec<f64> = t
                    .rows
                    .iter()
                    .filter_map(|r| r[oc + 1 + j].parse::<f64>().ok())
                    .collect();
                (name.clone(), Stats::of(&vals))
            })
            .collect();
        Summary {
            name: name.into(),
            runs: n,
            planned_runs,
            shard,
            completed,
            success_rate: if n == 0 {
                0.0
            } else {
                completed as f64 / n as f64
            },
            success_ci95: wilson(completed, n),
            outcomes,
            metrics,
        }
    }

    /// The metric's statistic, or `success_rate`.
    pub fn value(&self, metric: &str, stat: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(m, _)| m == metric)
            .and_then(|(_, s)| s.as_ref())
            .and_then(|s| s.get(stat))
    }

    /// The summary as `summary.json` text.
    pub fn to_json(&self) -> String {
        use serde_json::{json, Map, Value};
        let mut metrics = Map::new();
        for (m, s) in &self.metrics {
            let v = match s {
                None => json!({ "count": 0 }),
                Some(s) => json!({
                    "count": s.count, "mean": s.mean, "p5": s.p5, "p50": s.p50,
                    "p95": s.p95, "max": s.max,
                }),
            };
            metrics.insert(m.clone(), v);
        }
        let v = json!({
            "campaign": self.name,
            "runs": self.runs,
            "planned_runs": self.planned_runs,
            "shard": self.shard.map(|(k, n)| format!("{k}/{n}")),
            "completed": self.completed,
            "success_rate": self.success_rate,
            "success_ci95": [self.success_ci95.0, self.success_ci95.1],
            "outcomes": self.outcomes,
            "metrics": Value::Object(metrics),
        });
        serde_json::to_string_pretty(&v).expect("plain JSON") + "\n"
    }

    /// Reads the fields `merge` needs back from `summary.json`.
    pub fn planned_from_json(text: &str) -> Result<(String, u64), OutputError> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| OutputError::Json(e.to_string()))?;
        let planned = v["planned_runs"]
            .as_u64()
            .ok_or(OutputError::NoPlannedRuns)?;
        let name = v["campaign"].as_str().unwrap_or("campaign").to_string();
        Ok((name, planned))
    }

    /// The table printed at the end of a sweep.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let shard = self
            .shard
            .map_or(String::new(), |(k, n)| format!(" (shard {k}/{n})"));
        let _ = writeln!(
            s,
            "campaign `{}`{shard}: {} runs, {} completed — success rate {:.1} % (95 % CI {:.1}–{:.1} %)",
            self.name,
            self.runs,
            self.completed,
            100.0 * self.success_rate,
            100.0 * self.success_ci95.0,
            100.0 * self.success_ci95.1
        );
        let oc: Vec<String> = self
            .outcomes
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let _ = writeln!(s, "outcomes: {}", oc.join(", "));
        let w = self
            .metrics
            .iter()
            .map(|(m, _)| m.chars().count())
            .max()
            .unwrap_or(6)
            .max(6);
        let _ = writeln!(
            s,
            "{:<w$} {:>5} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "metric", "n", "mean", "p5", "p50", "p95", "max"
        );
        for (m, st) in &self.metrics {
            match st {
                None => {
                    let _ = writeln!(s, "{m:<w$} {:>5} {:>10}", 0, "—");
                }
                Some(st) => {
                    let _ = writeln!(
                        s,
                        "{m:<w$} {:>5} {:>10} {:>10} {:>10} {:>10} {:>10}",
                        st.count,
                        sig(st.mean),
                        sig(st.p5),
                        sig(st.p50),
                        sig(st.p95),
                        sig(st.max)
                    );
                }
            }
        }
        s
    }
}

/// Four significant digits, without an exponent for everyday magnitudes.
fn sig(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    let digits = if a == 0.0 {
        0
    } else {
        a.log10().floor() as i32
    };
    let dec = (3 - digits).clamp(0, 6) as usize;
    format!("{x:.dec$}")
}

/// Writes `runs.csv` and `summary.json` into `dir` (created); returns the summary.
pub fn write_dir(
    dir: &Path,
    name: &str,
    t: &RunsTable,
    planned_runs: u64,
    shard: Option<(u64, u64)>,
) -> Result<Summary, Error> {
    std::fs::create_dir_all(dir).map_err(Error::io("creating", dir))?;
    let s = Summary::of(name, t, planned_runs, shard);
    let w = |f: &str, text: String| {
        let p = dir.join(f);
        std::fs::write(&p, text).map_err(Error::io("writing", p))
    };
    w("runs.csv", t.to_csv())?;
    w("summary.json", s.to_json())?;
    Ok(s)
}

/// Merges shard directories into one table: the same header everywhere,
/// every run of the campaign exactly once, in run order.
pub fn merge(dirs: &[&Path]) -> Result<(String, RunsTable, u64), Error> {
    let mut all: Option<(String, RunsTable, u64)> = None;
    let mut idx = Vec::new();
    for d in dirs {
        let read = |f: &str| {
            let p = d.join(f);
            std::fs::read_to_string(&p).map_err(Error::io("reading", p))
        };
        let bad = |f: &str| {
            let path = d.join(f);
            move |reason| Error::Output { path, reason }
        };
        let t = RunsTable::parse(&read("runs.csv")?).map_err(bad("runs.csv"))?;
        idx.extend(t.run_indices().map_err(bad("runs.csv"))?);
        let (name, planned) =
            Summary::planned_from_json(&read("summary.json")?).map_err(bad("summary.json"))?;
        match &mut all {
            None => all = Some((name, t, planned)),
            Some((_, acc, p)) => {
                if acc.header != t.header || *p != planned {
                    return Err(Error::Output {
                        path: d.to_path_buf(),
                        reason: OutputError::OtherCampaign,
                    });
                }
                acc.rows.extend(t.rows);
            }
        }
    }
    let (name, mut t, planned) = all.ok_or(Error::NoShards)?;
    let mut order: Vec<(u64, Vec<String>)> = idx.into_iter().zip(t.rows).collect();
    order.sort_by_key(|(i, _)| *i);
    for (want, (i, _)) in order.iter().enumerate() {
        let want = want as u64;
        if *i != want {
            return Err(if *i < want {
                Error::DuplicateRun(*i)
            } else {
                Error::MissingRun { run: want, planned }
            });
        }
    }
    if order.len() as u64 != planned {
        return Err(Error::RunCount {
            found: order.len() as u64,
            planned,
        });
    }
    t.rows = order.into_iter().map(|(_, r)| r).collect();
    Ok((name, t, planned))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_ranks() {
        let v: Vec<f64> = (1..=11).map(|i| i as f64).collect();
        assert_eq!(quantile(&v, 0.5), 6.0);
        assert_eq!(quantile(&v, 0.05), 1.5);
        assert!((quantile(&v, 0.95) - 10.5).abs() < 1e-12);
        assert_eq!(quantile(&[3.0], 0.95), 3.0);
    }

    #[test]
    fn csv_cells_with_commas_are_quoted_and_read_back() {
        let l = split_csv("1,\"a,b\",x").unwrap();
        assert_eq!(l, vec!["1", "\"a,b\"", "x"]);
        assert_eq!(quote("a,b"), "\"a,b\"");
        assert_eq!(quote("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(split_csv("\"say \"\"hi,\"\"\",2").unwrap().len(), 2);
    }
}
