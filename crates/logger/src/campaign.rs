//! Campaign recordings (`sweep --save`, `optimize --save`, feature `viz`):
//! every run's trajectory overlaid in the 3D world coloured by outcome, a
//! histogram of every metric, each headline metric against each varied
//! key, the outcome counts, and a layout made for them
//! ([`super::campaign_layout`]); and a study's convergence, evaluation by
//! evaluation.

use super::campaign_layout as layout;
use rerun::{
    BarChart, EntityPath, EntityPathPart, LineStrips3D, RecordingStream, RecordingStreamBuilder,
    Scalars, TextDocument, ViewCoordinates,
};
use std::path::Path;
use vskye_core::campaign::optimize::{OptResult, Quantity, Study};
use vskye_core::campaign::runner::{Track, FIXED_METRICS};
use vskye_core::campaign::spec::Campaign;
use vskye_core::campaign::{Error, Sweep};

/// Application id of campaign recordings (their layout matches it).
pub const APP_ID: &str = "vskye-viz-campaign";
/// Control steps between the kept positions of a run (2 Hz at 50 Hz).
pub const TRACK_EVERY: u64 = 25;
/// Bins of a histogram.
const BINS: usize = 20;

/// The colour of an outcome: green completed, red crashed, orange timed
/// out, grey not flown.
pub fn outcome_color(outcome: &str) -> [u8; 4] {
    match outcome {
        "completed" => [60, 180, 75, 255],
        "crashed" => [230, 25, 75, 255],
        "timed_out" => [245, 130, 48, 255],
        "stopped" => [0, 130, 200, 255],
        _ => [150, 150, 150, 255],
    }
}

fn path(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

/// The error of writing the recording `p`.
fn failed<E: std::error::Error + Send + Sync + 'static>(p: &Path) -> impl FnOnce(E) -> Error + '_ {
    move |e| Error::Recording {
        path: p.to_path_buf(),
        source: Box::new(e),
    }
}

fn open(p: &Path, name: &str) -> Result<RecordingStream, Error> {
    let rec = RecordingStreamBuilder::new(APP_ID)
        .recording_name(name)
        .save(p)
        .map_err(failed(p))?;
    rec.set_log_time_enabled(false);
    Ok(rec)
}

fn finish(rec: RecordingStream, p: &Path) -> Result<(), Error> {
    rec.flush_blocking().map_err(failed(p))?;
    drop(rec);
    Ok(())
}

/// Histogram of `v` (non-empty, finite): bin centres, counts, width.
pub fn histogram(v: &[f64]) -> (Vec<f64>, Vec<f64>, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = if hi > lo {
        (hi - lo) / BINS as f64
    } else {
        1.0
    };
    let n = if hi > lo { BINS } else { 1 };
    let mut counts = vec![0.0; n];
    for x in v {
        let b = (((x - lo) / width) as usize).min(n - 1);
        counts[b] += 1.0;
    }
    let centres = (0..n).map(|i| lo + (i as f64 + 0.5) * width).collect();
    (centres, counts, width)
}

/// `sweep --save FILE.rrd`.
pub fn save_campaign(p: &Path, c: &Campaign, s: &Sweep, tracks: &[Track]) -> Result<(), Error> {
    let rec = open(p, &c.name)?;
    let e = |r: rerun::RecordingStreamResult<()>| r.map_err(failed(p));
    e(rec.log_static("world", &ViewCoordinates::FRD()))?;
    for (row, track) in s.rows.iter().zip(tracks) {
        if track.len() < 2 {
            continue;
        }
        e(rec.log_static(
            path(&["world", "runs", &row.outcome, &format!("run {}", row.run)]),
            &LineStrips3D::new([track.clone()])
                .with_colors([outcome_color(&row.outcome)])
                .with_radii([0.3f32]),
        ))?;
    }
    // The outcome counts: a bar per outcome, named (the chart's legend) and coloured.
    for (i, (outcome, n)) in s.summary.outcomes.iter().enumerate() {
        e(rec.log_static(
            path(&["outcomes", outcome]),
            &BarChart::new(vec![*n as f64])
                .with_abscissa(vec![i as f64])
                .with_color(outcome_color(outcome)),
        ))?;
    }
    let mut contents = layout::Contents {
        app_id: APP_ID,
        histograms: Vec::new(),
        versus: Vec::new(),
    };
    let colors: Vec<[u8; 4]> = s.rows.iter().map(|r| outcome_color(&r.outcome)).collect();
    for (j, m) in s.columns.metrics.iter().enumerate() {
        let v: Vec<f64> = s
            .rows
            .iter()
            .filter_map(|r| r.metrics[j])
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        let (centres, counts, width) = histogram(&v);
        contents
            .histograms
            .push((m.clone(), path(&["histograms", m])));
        e(rec.log_static(
            path(&["histograms", m]),
            &BarChart::new(counts)
                .with_abscissa(centres)
                .with_widths(std::iter::repeat_n(width as f32, BINS)),
        ))?;
        // Each headline metric against each numeric varied key.
        if !FIXED_METRICS.contains(&m.as_str()) {
            continue;
        }
        for (k, key) in s.columns.keys.iter().enumerate() {
            let pts: Vec<([f64; 2], [u8; 4])> = s
                .rows
                .iter()
                .zip(&colors)
                .filter_map(|(r, col)| {
                    let x = r.values[k]
                        .as_float()
                        .or(r.values[k].as_integer().map(|i| i as f64))?;
                    Some(([x, r.metrics[j]?], *col))
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            let (xy, col): (Vec<_>, Vec<_>) = pts.into_iter().unzip();
            let at = path(&["versus", m, key]);
            e(layout::log_versus(&rec, &at, (key, m), &xy, &col))?;
            contents.versus.push((m.clone(), key.clone(), at));
        }
    }
    e(rec.log_static(
        "campaign",
        &TextDocument::from_markdown(format!(
            "# Campaign `{}`\n\nTrajectories in `world/runs/<outcome>`: green completed, red crashed, \
             orange timed out. `histograms/<metric>`: every metric; `versus/<metric>/<key>`: \
             a metric (y) against a varied key (x), coloured by outcome.\n\n```text\n{}```\n",
            c.name,
            s.summary.table()
        )),
    ))?;
    layout::send(&rec, &contents).map_err(failed(p))?;
    finish(rec, p)
}

/// `optimize --save FILE.rrd`: per evaluation (sequence timeline
/// `evaluation`) the objective, the best so far, the success rate and
/// every parameter.
pub fn save_convergence(p: &Path, s: &Study, r: &OptResult) -> Result<(), Error> {
    let rec = open(p, "optimisation study")?;
    let e = |r: rerun::RecordingStreamResult<()>| r.map_err(failed(p));
    let name = match &s.objective {
        Quantity::SuccessRate => "success_rate".to_string(),
        Quantity::Stat { metric, stat } => format!("{stat} of {metric}"),
    };
    let mut best = f64::INFINITY;
    for (i, ev) in r.history.iter().enumerate() {
        rec.set_time_sequence("evaluation", i as i64);
        if let Some(o) = ev.objective {
            e(rec.log(path(&["objective", &name]), &Scalars::single(o)))?;
            if ev.feasible {
                best = best.min(o);
            }
        }
        if best.is_finite() {
            e(rec.log(
                path(&["objective", "best feasible"]),
                &Scalars::single(best),
            ))?;
        }
        e(rec.log("success_rate", &Scalars::single(ev.success_rate)))?;
        for (p, x) in s.parameters.iter().zip(&ev.params) {
            e(rec.log(path(&["parameters", &p.key.text]), &Scalars::single(*x)))?;
        }
    }
    finish(rec, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_value_once() {
        let v: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let (c, n, w) = histogram(&v);
        assert_eq!(n.iter().sum::<f64>(), 100.0);
        assert_eq!(n, vec![5.0; BINS]);
        assert!((w - 99.0 / 20.0).abs() < 1e-12 && (c[0] - w / 2.0).abs() < 1e-12);
        assert_eq!(histogram(&[2.0, 2.0]).1, vec![2.0]);
    }
}
