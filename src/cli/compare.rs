//! `vskye-viz compare`: flies several missions (and, with `--vary`, each
//! value of a dotted mission key, as a campaign's `[grid]` would) in
//! parallel, and writes one recording with every flight (`--save`,
//! `--spawn`, `--connect`, `--serve`) and a JSON report (`--report`): the
//! mission keys whose values differ between the flights once the defaults
//! are resolved (`compare_keys`), and their metrics side by side with the
//! better one marked.

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vskye_core::campaign::runner::{fly, FIXED_METRICS};
use vskye_core::campaign::spec::load_table;
use vskye_core::campaign::KeyPath;
use vskye_core::mission::Mission;
use vskye_core::sim::Report;
use vskye_core::telemetry::Sample;

use super::compare_keys::resolved_keys;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Mission files (TOML) to compare.
    #[arg(required = true)]
    pub missions: Vec<PathBuf>,
    /// `KEY=TOML_ARRAY`: fly each value of a dotted mission key, e.g.
    /// `controller.gains=["tuned","published"]` (several: every combination).
    #[arg(long = "vary", value_name = "KEY=TOML_ARRAY")]
    pub vary: Vec<String>,
    /// Write the recording to this .rrd file.
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Send the recording to a viewer (started if none listens on --grpc-port).
    #[arg(long)]
    pub spawn: bool,
    /// Send the recording to a running viewer [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = super::args::DEFAULT_CONNECT_URL)]
    pub connect: Option<String>,
    /// Serve the web viewer and the recording to a browser; keeps serving
    /// after the flights until Ctrl-C.
    #[arg(long)]
    pub serve: bool,
    /// Address --serve listens on (0.0.0.0 for other machines).
    #[arg(long, value_name = "IP", default_value = "127.0.0.1")]
    pub bind: String,
    /// gRPC port of the viewer for --spawn and --serve.
    #[arg(long, value_name = "PORT", default_value_t = 9876)]
    pub grpc_port: u16,
    /// HTTP port of the web viewer for --serve.
    #[arg(long, value_name = "PORT", default_value_t = 9090)]
    pub web_port: u16,
    /// Write the differing keys and the metrics as JSON.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// One flight to fly: its label, its resolved mission keys, the mission.
struct Planned {
    label: String,
    flat: BTreeMap<String, String>,
    mission: Mission,
}

/// A flown flight.
struct Flown {
    planned: Planned,
    /// Every control step, for the recording (unused without the logger).
    #[cfg_attr(not(feature = "viz"), allow(dead_code))]
    samples: Vec<Sample>,
    report: Report,
    metrics: Vec<(String, Option<f64>)>,
}

/// `KEY=TOML_ARRAY`.
fn parse_vary(text: &str) -> Result<(KeyPath, Vec<toml::Value>)> {
    let (key, values) = text
        .split_once('=')
        .ok_or_else(|| anyhow!("--vary `{text}`: expected KEY=TOML_ARRAY"))?;
    let key = KeyPath::parse(key.trim()).map_err(|e| anyhow!("--vary `{text}`: {e}"))?;
    let doc: toml::Table = format!("v = {values}")
        .parse()
        .map_err(|e: toml::de::Error| anyhow!("--vary `{text}`: {}", e.message().trim()))?;
    match doc.get("v") {
        Some(toml::Value::Array(a)) if !a.is_empty() => Ok((key, a.clone())),
        _ => bail!("--vary `{text}`: the values must be a non-empty TOML array"),
    }
}

/// A value as a label shows it: strings without their quotes.
fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Every mission × every combination of the varied values.
fn plan(a: &CompareArgs) -> Result<Vec<Planned>> {
    let vary = a
        .vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<Result<Vec<_>>>()?;
    let mut combos: Vec<Vec<(usize, &toml::Value)>> = vec![Vec::new()];
    for (k, (_, values)) in vary.iter().enumerate() {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((k, v));
                    c
                })
            })
            .collect();
    }
    let mut out = Vec::new();
    for path in &a.missions {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| anyhow!("{}: {}", path.display(), e.message().trim()))?;
        let name = table
            .get("name")
            .and_then(toml::Value::as_str)
            .map(str::to_owned)
            .unwrap_or_else(|| {
                path.file_stem()
                    .map_or("mission".into(), |s| s.to_string_lossy().into())
            });
        for combo in &combos {
            let mut t = table.clone();
            let mut parts = Vec::new();
            if a.missions.len() > 1 || combo.is_empty() {
                parts.push(name.clone());
            }
            for (k, v) in combo {
                let key = &vary[*k].0;
                key.set(&mut t, (*v).clone())
                    .map_err(|e| anyhow!("--vary {}: {e}", key.text))?;
                parts.push(format!("{}={}", key.text, show(v)));
            }
            let label = parts.join(" ");
            let file = path.to_string_lossy();
            let mission = load_table(&t, &file).map_err(|e| anyhow!("{label}: {e}"))?;
            let flat = resolved_keys(&mission, &t).with_context(|| label.clone())?;
            out.push(Planned {
                label,
                flat,
                mission,
            });
        }
    }
    let mut seen = std::collections::HashSet::new();
    for p in &mut out {
        let mut label = p.label.clone();
        let mut n = 2;
        while !seen.insert(vskye_core::campaign::edit::label_part(&label)) {
            label = format!("{} #{n}", p.label);
            n += 1;
        }
        p.label = label;
    }
    Ok(out)
}

/// The metrics compared, lower is better for all of them: the headline
/// figures, then per phase and variable the ISE, settling time, overshoot.
fn metrics_of(flight: &vskye_core::campaign::runner::Flight) -> Vec<(String, Option<f64>)> {
    let r = &flight.report;
    let tr = r
        .transitions
        .iter()
        .find(|t| t.strategy != "back_transition");
    let mut out: Vec<(String, Option<f64>)> = FIXED_METRICS
        .iter()
        .map(|m| {
            let v = match *m {
                "transition.altitude_lost_m" => tr.map(|t| t.altitude_loss_m),
                "transition.duration_s" => tr.and_then(|t| t.duration_s),
                "transition.peak_load_factor" => tr.map(|t| t.peak_load_factor),
                "touchdown.speed_m_s" => r.touchdowns.last().copied(),
                "touchdown.miss_m" => flight.touchdown_miss_m,
                _ => None,
            };
            (m.to_string(), v)
        })
        .collect();
    for (i, p) in r.phases.iter().enumerate() {
        for v in &p.variables {
            out.push((format!("ise.{i}.{}", v.name), Some(v.ise)));
            out.push((format!("settling_s.{i}.{}", v.name), v.settling_time_s));
            out.push((format!("overshoot_pct.{i}.{}", v.name), Some(v.overshoot)));
        }
    }
    out
}

/// The keys whose values differ between the flights, resolved.
fn differing(flights: &[Flown]) -> Vec<(String, Vec<String>)> {
    let maps: Vec<&BTreeMap<String, String>> = flights.iter().map(|f| &f.planned.flat).collect();
    super::compare_keys::differing(&maps)
}

/// The index of the best (lowest) value of a metric, when they differ.
fn best(values: &[Option<f64>]) -> Option<usize> {
    let known: Vec<(usize, f64)> = values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.filter(|x| x.is_finite()).map(|x| (i, x)))
        .collect();
    let (i, lo) = known.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1))?;
    (known.len() > 1 && known.iter().any(|(_, x)| *x != lo)).then_some(i)
}

fn markdown(flights: &[Flown], diff: &[(String, Vec<String>)]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("# What differs\n\n");
    let header: Vec<&str> = flights.iter().map(|f| f.planned.label.as_str()).collect();
    let row = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    let rule = format!("|{}\n", "---|".repeat(flights.len() + 1));
    if diff.is_empty() {
        s.push_str("No mission key differs between the flights.\n");
    } else {
        s.push_str(&row(std::iter::once("key".into())
            .chain(header.iter().map(|h| h.to_string()))
            .collect()));
        s.push_str(&rule);
        for (k, vals) in diff {
            s.push_str(&row(std::iter::once(format!("`{k}`"))
                .chain(vals.iter().map(|v| format!("`{v}`")))
                .collect()));
        }
    }
    let _ = write!(s, "\n# Metrics (lower is better; the best in bold ✓)\n\n");
    s.push_str(&row(std::iter::once("metric".into())
        .chain(header.iter().map(|h| h.to_string()))
        .collect()));
    s.push_str(&rule);
    s.push_str(&row(std::iter::once("outcome".into())
        .chain(flights.iter().map(|f| f.report.outcome.name().to_string()))
        .collect()));
    for (name, _) in &flights[0].metrics {
        let vals: Vec<Option<f64>> = flights
            .iter()
            .map(|f| f.metrics.iter().find(|m| m.0 == *name).and_then(|m| m.1))
            .collect();
        if vals.iter().all(Option::is_none) {
            continue;
        }
        let b = best(&vals);
        let cells = vals
            .iter()
            .enumerate()
            .map(|(i, v)| match (v, b == Some(i)) {
                (Some(x), true) => format!("**{x:.4}** ✓"),
                (Some(x), false) => format!("{x:.4}"),
                (None, _) => "—".into(),
            });
        s.push_str(&row(std::iter::once(format!("`{name}`"))
            .chain(cells)
            .collect()));
    }
    s
}

fn report_json(flights: &[Flown], diff: &[(String, Vec<String>)]) -> serde_json::Value {
    json!({
        "flights": flights.iter().map(|f| json!({
            "label": f.planned.label,
            "mission": f.planned.mission.name,
            "outcome": f.report.outcome.name(),
            "sim_time_s": f.report.sim_time_s,
            "metrics": f.metrics.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        })).collect::<Vec<_>>(),
        "differing_keys": diff.iter().map(|(k, v)| json!({"key": k, "values": v})).collect::<Vec<_>>(),
    })
}

pub fn main(a: CompareArgs) -> Result<i32> {
    let planned = plan(&a)?;
    // In parallel, one thread per flight: as a sweep flies its runs.
    let flown: Vec<Flown> = std::thread::scope(|scope| {
        let handles: Vec<_> = planned
            .into_iter()
            .map(|p| {
                scope.spawn(move || -> Result<Flown> {
                    let mut samples = Vec::new();
                    let f = fly(p.mission.clone(), |out| samples.push(out.sample.clone()))
                        .map_err(|e| anyhow!("{}: {e}", p.label))?;
                    Ok(Flown {
                        metrics: metrics_of(&f),
                        report: f.report,
                        samples,
                        planned: p,
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().map_err(|_| anyhow!("a flight panicked"))?)
            .collect::<Result<Vec<_>>>()
    })?;
    let diff = differing(&flown);
    if !a.quiet {
        for f in &flown {
            outln!(
                "{}: {} at {:.2} s",
                f.planned.label,
                f.report.outcome.name(),
                f.report.sim_time_s
            );
        }
        let keys: Vec<&str> = diff.iter().map(|d| d.0.as_str()).collect();
        outln!(
            "differing keys: {}",
            if keys.is_empty() {
                "none".into()
            } else {
                keys.join(", ")
            }
        );
    }
    if let Some(p) = &a.report {
        write(
            p,
            &serde_json::to_string_pretty(&report_json(&flown, &diff))?,
        )?;
    }
    log(&a, &flown, &markdown(&flown, &diff))?;
    Ok(0)
}

fn write(p: &Path, text: &str) -> Result<()> {
    std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))
}

/// Whether a viewer or a file was asked for.
fn recorded(a: &CompareArgs) -> bool {
    a.save.is_some() || a.spawn || a.connect.is_some() || a.serve
}

/// Logs the comparison; with `--serve`, serves it until Ctrl-C.
#[cfg(feature = "viz")]
fn log(a: &CompareArgs, flown: &[Flown], md: &str) -> Result<()> {
    use vskye_logger::compare::{save, CompareTarget, Compared};
    use vskye_logger::LiveTarget;
    if !recorded(a) {
        return Ok(());
    }
    let mut live = Vec::new();
    if a.spawn {
        live.push(LiveTarget::Spawn { port: a.grpc_port });
    }
    if let Some(url) = &a.connect {
        live.push(LiveTarget::Connect { url: url.clone() });
    }
    if a.serve {
        live.push(LiveTarget::Serve {
            bind: a.bind.clone(),
            grpc_port: a.grpc_port,
            web_port: a.web_port,
        });
    }
    let target = CompareTarget {
        save: a.save.clone(),
        live,
    };
    let flights: Vec<Compared> = flown
        .iter()
        .map(|f| Compared {
            label: f.planned.label.clone(),
            mission: &f.planned.mission,
            samples: &f.samples,
            report: &f.report,
        })
        .collect();
    let logged = save(&target, &flights, md).map_err(super::fly::viewer_error)?;
    if !a.quiet {
        for line in &logged.banner {
            eprintln!("{line}");
        }
    }
    if let Some(s) = logged.serving {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = stop.clone();
        ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst))
            .context("installing the Ctrl-C/SIGTERM handler")?;
        eprintln!(
            "the comparison is logged; serving {} (Ctrl-C to stop)",
            s.viewer_url
        );
        s.wait(&stop);
    }
    Ok(())
}

#[cfg(not(feature = "viz"))]
fn log(a: &CompareArgs, _: &[Flown], _: &str) -> Result<()> {
    if recorded(a) {
        bail!("this build has no Rerun logger (the `viz` feature is off): use --report");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_parses_and_the_best_is_the_lowest() {
        let (k, v) = parse_vary(r#"controller.gains=["tuned","published"]"#).unwrap();
        assert_eq!(k.text, "controller.gains");
        assert_eq!(v.len(), 2);
        assert!(parse_vary("a.b").is_err() && parse_vary("a=3").is_err());
        assert_eq!(best(&[Some(2.0), Some(1.0), None]), Some(1));
        assert_eq!(best(&[Some(1.0), Some(1.0)]), None, "a tie marks nothing");
    }
}
