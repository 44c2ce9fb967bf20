//! Optimisation studies: mission parameters (dotted keys with bounds)
//! chosen to minimise a statistic of a metric over a campaign, under
//! constraints, with argmin's Nelder-Mead (derivative-free). Every
//! evaluation flies the whole campaign with the same run seeds (common
//! random numbers), so two parameter sets are compared on the same winds
//! and masses and the objective is a deterministic function of them.

use super::edit::KeyPath;
use super::output::{RunsTable, Summary};
use super::quantity::{constraint, quantity};
pub use super::quantity::{Cmp, Constraint, Quantity};
use super::runner::{fly_all, Columns};
use super::spec::{Campaign, CampaignError};
use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;

/// Cost of a parameter set that breaks a constraint: above any objective,
/// growing with the violation so the search is led back to feasibility.
const INFEASIBLE: f64 = 1e9;
/// Cost added per unit (of the normalised range) outside the bounds.
const OUT_OF_BOUNDS: f64 = 1e3;

/// One parameter: its key and bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The mission field it sets (dotted path).
    pub key: KeyPath,
    /// Lower bound, in the field's unit.
    pub(crate) lo: f64,
    /// Upper bound, in the field's unit.
    pub(crate) hi: f64,
    /// Where the search starts: the mission's value when inside the
    /// bounds, else the middle.
    pub start: f64,
}

/// The `[optimize]` table of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// What the search may change.
    pub parameters: Vec<Parameter>,
    /// The summary statistic minimised.
    pub objective: Quantity,
    /// Bounds on summary statistics a result must keep.
    pub constraints: Vec<Constraint>,
    /// Campaign evaluations at most.
    pub budget: u32,
    /// The campaign's table columns (probed once, shared by every evaluation).
    pub columns: Columns,
}

const KEYS: &[&str] = &[
    "objective",
    "statistic",
    "constraints",
    "parameters",
    "budget",
    "method",
];

impl Study {
    /// Reads the campaign's `[optimize]` table; errors are located there.
    pub fn from_campaign(c: &Campaign) -> Result<Study, CampaignError> {
        let t = match &c.optimize {
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(c.err(&["optimize"], "expected a table [optimize]")),
            None => {
                return Err(c.err(
                    &[],
                    "not a study: an [optimize] table is needed (objective, statistic, parameters, budget)",
                ))
            }
        };
        let e = |k: &str, m: String| c.err(&["optimize", k], m);
        for k in t.keys() {
            if !KEYS.contains(&k.as_str()) {
                return Err(e(
                    k,
                    format!("unknown key `{k}`{}", crate::mission::suggest(k, KEYS)),
                ));
            }
        }
        if let Some(m) = t.get("method") {
            if m.as_str() != Some("nelder_mead") {
                return Err(e("method", format!("only `nelder_mead` is built, got {m}")));
            }
        }
        let columns = Columns::probe(c).map_err(|m| c.err(&["mission"], m.to_string()))?;
        let metric = t.get("objective").and_then(|v| v.as_str()).ok_or_else(|| {
            e(
                "objective",
                "give the metric to minimise, e.g. \"transition.altitude_lost_m\"".into(),
            )
        })?;
        let stat = t
            .get("statistic")
            .and_then(|v| v.as_str())
            .unwrap_or("mean");
        let objective =
            quantity(&columns, metric, stat).map_err(|m| e("objective", m.to_string()))?;
        let mut constraints = Vec::new();
        if let Some(v) = t.get("constraints") {
            let a = v
                .as_array()
                .ok_or_else(|| e("constraints", "expected an array of strings".into()))?;
            for x in a {
                let s = x.as_str().ok_or_else(|| {
                    e(
                        "constraints",
                        "expected strings like \"success_rate >= 0.99\"".into(),
                    )
                })?;
                constraints
                    .push(constraint(&columns, s).map_err(|m| e("constraints", m.to_string()))?);
            }
        }
        let budget = match t.get("budget") {
            Some(toml::Value::Integer(i)) if *i >= 2 => *i as u32,
            None => 40,
            Some(v) => return Err(e("budget", format!("expected a whole number ≥ 2, got {v}"))),
        };
        let params = match t.get("parameters") {
            Some(toml::Value::Table(p)) if !p.is_empty() => p,
            _ => {
                return Err(e(
                    "parameters",
                    "give [optimize.parameters] with \"dotted.key\" = [lo, hi]".into(),
                ))
            }
        };
        let mut keys: Vec<_> = params.iter().collect();
        keys.sort_by(|a, b| a.0.cmp(b.0));
        let mut parameters = Vec::new();
        for (k, v) in keys {
            let pe = |m: String| c.err(&["optimize", "parameters", k], m);
            let key = KeyPath::parse(k).map_err(|e| pe(e.to_string()))?;
            let b: Option<Vec<f64>> = v.as_array().map(|a| {
                a.iter()
                    .filter_map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect()
            });
            let (lo, hi) = match b.as_deref() {
                Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
                _ => return Err(pe("expected bounds [lo, hi] with lo < hi".into())),
            };
            let current = key
                .get(&c.base)
                .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
            let start = current
                .filter(|x| (lo..=hi).contains(x))
                .unwrap_or(0.5 * (lo + hi));
            for x in [lo, start, hi] {
                let mut t = c.base.clone();
                key.set(&mut t, toml::Value::Float(x))
                    .map_err(|e| pe(e.to_string()))?;
                c.check_table(&t)
                    .map_err(|m| pe(format!("the mission loader rejects `{k}` = {x}: {m}")))?;
            }
            parameters.push(Parameter { key, lo, hi, start });
        }
        Ok(Study {
            parameters,
            objective,
            constraints,
            budget,
            columns,
        })
    }

    fn edits(&self, x: &[f64]) -> Vec<(KeyPath, toml::Value)> {
        self.parameters
            .iter()
            .zip(x)
            .map(|(p, v)| (p.key.clone(), toml::Value::Float(*v)))
            .collect()
    }
}

/// One campaign flown at one parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The parameter values flown, in `Study::parameters` order.
    pub params: Vec<f64>,
    /// The objective's value; `None` when no run has the metric.
    pub objective: Option<f64>,
    /// Share of runs that completed.
    pub success_rate: f64,
    /// The left-hand side of each constraint.
    pub constraint_values: Vec<Option<f64>>,
    /// Every constraint holds and the objective exists.
    pub feasible: bool,
    /// What the optimiser minimised.
    pub cost: f64,
}

/// Every evaluation, in order, and which was best.
#[derive(Debug, Clone, PartialEq)]
pub struct OptResult {
    /// Every evaluation, in the order flown.
    pub history: Vec<Evaluation>,
    /// Index in `history` of the lowest cost.
    pub best: usize,
}

/// Flies the campaign at `x` (physical values, inside the bounds).
pub fn evaluate(
    c: &Campaign,
    s: &Study,
    x: &[f64],
    jobs: usize,
) -> Result<Evaluation, super::Error> {
    let runs: Vec<u64> = (0..c.total_runs()).collect();
    let rows = fly_all(c, &s.columns, &runs, &s.edits(x), jobs)?;
    let table = RunsTable::new(&s.columns, &rows);
    let sum = Summary::of(&c.name, &table, c.total_runs(), None);
    let objective = s.objective.of(&sum);
    let constraint_values: Vec<Option<f64>> =
        s.constraints.iter().map(|k| k.lhs.of(&sum)).collect();
    let violation: f64 = s
        .constraints
        .iter()
        .zip(&constraint_values)
        .map(|(k, v)| match (v, k.cmp) {
            (None, _) => 1.0,
            (Some(v), Cmp::Le) => (v - k.rhs).max(0.0),
            (Some(v), Cmp::Ge) => (k.rhs - v).max(0.0),
        })
        .sum();
    let feasible = violation == 0.0 && objective.is_some();
    let cost = match objective {
        Some(o) if feasible => o,
        _ => INFEASIBLE * (1.0 + violation) + if objective.is_none() { INFEASIBLE } else { 0.0 },
    };
    Ok(Evaluation {
        params: x.to_vec(),
        objective,
        success_rate: sum.success_rate,
        constraint_values,
        feasible,
        cost,
    })
}

struct Problem<'a> {
    c: &'a Campaign,
    s: &'a Study,
    jobs: usize,
    history: Mutex<Vec<Evaluation>>,
    /// Why an evaluation could not fly (argmin's errors are strings: the
    /// typed error is kept here and returned by `run`).
    failed: Mutex<Option<super::Error>>,
    progress: &'a dyn super::Progress,
}

const BUDGET_SPENT: &str = "evaluation budget spent";

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    /// `u` is the parameters scaled to [0, 1] over their bounds (so the
    /// simplex is well shaped whatever the units); outside, the nearest
    /// bound is flown and the distance is added to the cost.
    fn cost(&self, u: &Vec<f64>) -> Result<f64, Error> {
        let mut h = self.history.lock().expect("not poisoned");
        if h.len() >= self.s.budget as usize {
            return Err(Error::msg(BUDGET_SPENT));
        }
        let outside: f64 = u.iter().map(|x| (x - x.clamp(0.0, 1.0)).abs()).sum();
        let x: Vec<f64> = self
            .s
            .parameters
            .iter()
            .zip(u)
            .map(|(p, u)| p.lo + u.clamp(0.0, 1.0) * (p.hi - p.lo))
            .collect();
        let e = match evaluate(self.c, self.s, &x, self.jobs) {
            Ok(e) => e,
            Err(e) => {
                let msg = Error::msg(e.to_string());
                *self.failed.lock().expect("not poisoned") = Some(e);
                return Err(msg);
            }
        };
        let cost = e.cost + OUT_OF_BOUNDS * outside;
        h.push(e);
        self.progress.step("");
        Ok(cost)
    }
}

/// Runs the study: Nelder-Mead from the start point, a simplex of a
/// quarter of each range, until the budget is spent or the simplex has
/// converged.
pub fn run(
    c: &Campaign,
    s: &Study,
    jobs: usize,
    progress: &dyn super::Progress,
) -> Result<OptResult, super::Error> {
    let u0: Vec<f64> = s
        .parameters
        .iter()
        .map(|p| (p.start - p.lo) / (p.hi - p.lo))
        .collect();
    let mut simplex = vec![u0.clone()];
    for j in 0..u0.len() {
        let mut u = u0.clone();
        u[j] += if u[j] + 0.25 <= 1.0 { 0.25 } else { -0.25 };
        simplex.push(u);
    }
    progress.start(u64::from(s.budget), "evaluations");
    let problem = Problem {
        c,
        s,
        jobs,
        history: Mutex::new(Vec::new()),
        failed: Mutex::new(None),
        progress,
    };
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-9)
        .map_err(|e| super::Error::Optimizer(e.to_string()))?;
    let history = {
        let err = Executor::new(&problem, solver)
            .configure(|st| st.max_iters(s.budget as u64))
            .run()
            .err()
            .map(|e| e.to_string());
        if let Some(e) = err.filter(|e| e != BUDGET_SPENT) {
            return Err(match problem.failed.into_inner().expect("not poisoned") {
                Some(failed) => failed,
                None => super::Error::Optimizer(e),
            });
        }
        problem.progress.finish();
        problem.history.into_inner().expect("not poisoned")
    };
    let best = history
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
        .map(|(i, _)| i)
        .ok_or(super::Error::NoEvaluation)?;
    Ok(OptResult { history, best })
}

impl CostFunction for &Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> Result<f64, Error> {
        (*self).cost(u)
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |x| format!("{x}"))
}

impl OptResult {
    /// `history.csv`: one row per evaluation.
    pub fn history_csv(&self, s: &Study) -> String {
        let mut out = String::from("evaluation");
        for p in &s.parameters {
            out.push(',');
            out.push_str(&p.key.text);
        }
        out.push_str(",objective,success_rate");
        for k in &s.constraints {
            let _ = write!(out, ",\"{}\"", k.text.replace('"', "\"\""));
        }
        out.push_str(",feasible,cost\n");
        for (i, e) in self.history.iter().enumerate() {
            let _ = write!(out, "{i}");
            for x in &e.params {
                let _ = write!(out, ",{x}");
            }
            let _ = write!(out, ",{},{}", opt(e.objective), e.success_rate);
            for v in &e.constraint_values {
                let _ = write!(out, ",{}", opt(*v));
            }
            let _ = writeln!(out, ",{},{}", e.feasible, e.cost);
        }
        out
    }

    /// The best values as a mission fragment: tables for plain keys, a
    /// comment for array elements (which `best-mission.toml` has in place).
    pub fn best_toml(&self, s: &Study, objective: &str) -> String {
        let b = &self.history[self.best];
        let mut t = toml::Table::new();
        let mut indexed = String::new();
        for (p, x) in s.parameters.iter().zip(&b.params) {
            if p.key
                .segs
                .iter()
                .any(|g| matches!(g, super::edit::Seg::Index(_)))
            {
                let _ = writeln!(indexed, "# {} = {x}", p.key);
            } else {
                p.key
                    .set(&mut t, toml::Value::Float(*x))
                    .expect("a plain key sets into a new table");
            }
        }
        let mut out = format!(
            "# Best of {} evaluations: {objective} = {}{}\n",
            self.history.len(),
            opt(b.objective),
            if b.feasible {
                ""
            } else {
                " (NO evaluation met the constraints)"
            }
        );
        if !indexed.is_empty() {
            out.push_str("# In the mission's arrays (see best-mission.toml):\n");
            out.push_str(&indexed);
        }
        out.push_str(&toml::to_string(&t).expect("plain values"));
        out
    }

    /// What the study found, printed at the end.
    pub fn describe(&self, s: &Study) -> String {
        let name = objective_name(s);
        let (e0, b) = (&self.history[0], &self.history[self.best]);
        let mut out = String::new();
        let _ = writeln!(out, "{} evaluations; objective {name}:", self.history.len());
        let _ = writeln!(
            out,
            "  start: {}{}",
            e0.objective.map_or("—".into(), |x| format!("{x:.4}")),
            if e0.feasible { "" } else { "  (infeasible)" }
        );
        let change = match (e0.objective, b.objective) {
            (Some(a), Some(z)) if a != 0.0 => format!("  ({:+.1} %)", 100.0 * (z - a) / a.abs()),
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "  best:  {}{change}{}  at evaluation {}",
            b.objective.map_or("—".into(), |x| format!("{x:.4}")),
            if b.feasible { "" } else { "  (infeasible)" },
            self.best
        );
        for (p, (x0, x)) in s.parameters.iter().zip(e0.params.iter().zip(&b.params)) {
            let _ = writeln!(out, "  {} = {x:.4} (start {x0})", p.key);
        }
        for (k, v) in s.constraints.iter().zip(&b.constraint_values) {
            let v = v.map_or("—".into(), |v| format!("{v:.4}"));
            let _ = writeln!(out, "  constraint {}: {v}", k.text);
        }
        out
    }
}

fn objective_name(s: &Study) -> String {
    match &s.objective {
        Quantity::SuccessRate => "success_rate".into(),
        Quantity::Stat { metric, stat } => format!("{stat} of {metric}"),
    }
}

/// Writes `history.csv`, `best.toml` and `best-mission.toml` into `dir`.
pub fn write_dir(dir: &Path, c: &Campaign, s: &Study, r: &OptResult) -> Result<(), super::Error> {
    use super::Error;
    std::fs::create_dir_all(dir).map_err(Error::io("creating", dir))?;
    let w = |f: &str, text: String| {
        let p = dir.join(f);
        std::fs::write(&p, text).map_err(Error::io("writing", p))
    };
    w("history.csv", r.history_csv(s))?;
    w("best.toml", r.best_toml(s, &objective_name(s)))?;
    let mut t = c.base.clone();
    for (k, v) in s.edits(&r.history[r.best].params) {
        k.set(&mut t, v).map_err(Error::Edit)?;
    }
    w(
        "best-mission.toml",
        format!(
            "# {} with the study's [set] edits and its best parameters.\n{}",
            c.mission_file(),
            toml::to_string(&t)?
        ),
    )
}
