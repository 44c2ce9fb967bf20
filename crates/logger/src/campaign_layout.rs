//! The campaign recording's layout (`sweep --save`): the 3D overlay of every
//! run large, the outcome counts beside the campaign's table, and tabs of
//! the headline histograms (transition height loss and duration, touch-down
//! speed and miss), of one scatter chart per headline metric and varied key
//! (`versus`, with labelled axes), and of the per-phase ISE histograms.
//!
//! A 2D view has no axes of its own, so each `versus` chart is drawn in
//! chart units (both axes 0…100 over the data's range, y up) with its axis
//! lines, the key's and the metric's names and their range end values.

use super::blueprint::{send_blueprint, Bp, Node};
use super::Result;
use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::{EntityPath, LineStrips2D, Points2D, RecordingStream, RecordingStreamBuilder};

/// The headline histograms, in the order a user asks about them.
pub const HEADLINE: [&str; 4] = [
    "transition.altitude_lost_m",
    "transition.duration_s",
    "touchdown.speed_m_s",
    "touchdown.miss_m",
];
/// The chart's extent in chart units.
const SPAN: f32 = 100.0;

/// What the campaign recording holds, for its layout.
pub struct Contents {
    pub app_id: &'static str,
    /// Histograms logged: (metric, entity path).
    pub histograms: Vec<(String, EntityPath)>,
    /// Scatter charts logged: (metric, key, entity path).
    pub versus: Vec<(String, String, EntityPath)>,
}

/// One scatter chart in chart units: the points, its axes and their labels,
/// logged under `at` (the points) and `at/axes`.
pub fn log_versus(
    rec: &RecordingStream,
    at: &EntityPath,
    (key, metric): (&str, &str),
    points: &[[f64; 2]],
    colors: &[[u8; 4]],
) -> rerun::RecordingStreamResult<()> {
    let range = |i: usize| {
        let lo = points.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min);
        let hi = points
            .iter()
            .map(|p| p[i])
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, if hi > lo { hi } else { lo + 1.0 })
    };
    let (x, y) = (range(0), range(1));
    let to = |v: f64, (lo, hi): (f64, f64)| ((v - lo) / (hi - lo)) as f32 * SPAN;
    let xy: Vec<[f32; 2]> = points.iter().map(|p| [to(p[0], x), -to(p[1], y)]).collect();
    let labels: Vec<String> = points
        .iter()
        .map(|p| format!("{key} = {:.4}, {metric} = {:.4}", p[0], p[1]))
        .collect();
    rec.log_static(
        at.clone(),
        &Points2D::new(xy)
            .with_colors(colors.to_vec())
            .with_radii([1.2_f32])
            .with_labels(labels)
            .with_show_labels(false),
    )?;
    let axes = at.join(&EntityPath::from_single_string("axes"));
    rec.log_static(
        axes.clone(),
        &LineStrips2D::new([[[0.0, -SPAN], [0.0, 0.0], [SPAN, 0.0]]])
            .with_colors([[200, 200, 200, 255]])
            .with_radii([0.3_f32]),
    )?;
    let g = |v: f64| format!("{v:.4}");
    rec.log_static(
        axes.join(&EntityPath::from_single_string("labels")),
        &Points2D::new([
            [0.0, 6.0],
            [SPAN, 6.0],
            [0.5 * SPAN, 14.0],
            [-4.0, 0.0],
            [-4.0, -SPAN],
            [-4.0, -0.5 * SPAN],
        ])
        .with_radii([0.0_f32])
        .with_labels([
            g(x.0),
            g(x.1),
            format!("{key} →"),
            g(y.0),
            g(y.1),
            format!("↑ {metric}"),
        ])
        .with_show_labels(true),
    )?;
    Ok(())
}

/// Builds and sends the layout to `rec`.
pub fn send(rec: &RecordingStream, c: &Contents) -> Result<()> {
    let (bp_rec, storage) = RecordingStreamBuilder::new(c.app_id).blueprint().memory()?;
    bp_rec.set_time_sequence("blueprint", 0);
    let mut bp = Bp {
        rec: bp_rec,
        seed: 7,
        time_range: rerun::datatypes::TimeRange::EVERYTHING,
    };
    let world = bp.view(
        "3D",
        "every run (green completed, red crashed, orange timed out)",
        "/world",
        &["/world/**"],
    )?;
    let outcomes = bp.view("BarChart", "outcomes (runs)", "/outcomes", &["$origin/**"])?;
    let table = bp.view("TextDocument", "campaign", "/campaign", &["$origin"])?;
    let below = bp.container(
        bpc::ContainerKind::Horizontal,
        "outcomes and table",
        &[&outcomes, &table],
        &[0.4, 0.6],
        None,
    )?;
    let left = bp.container(
        bpc::ContainerKind::Vertical,
        "left",
        &[&world, &below],
        &[0.7, 0.3],
        None,
    )?;
    let histogram = |bp: &mut Bp, (m, p): &(String, EntityPath)| {
        bp.view(
            "BarChart",
            &format!("{m} (runs per bin)"),
            &p.to_string(),
            &["$origin"],
        )
    };
    let headline: Vec<Node> = HEADLINE
        .iter()
        .filter_map(|h| c.histograms.iter().find(|(m, _)| m == h))
        .map(|h| histogram(&mut bp, h))
        .collect::<Result<_>>()?;
    let ise: Vec<Node> = c
        .histograms
        .iter()
        .filter(|(m, _)| m.starts_with("ise."))
        .map(|h| histogram(&mut bp, h))
        .collect::<Result<_>>()?;
    let mut versus = Vec::new();
    for (m, k, p) in &c.versus {
        let v = bp.view(
            "2D",
            &format!("{m} vs {k}"),
            &p.to_string(),
            &["$origin/**"],
        )?;
        bp.prop(
            &v,
            "VisualBounds2D",
            &bpa::VisualBounds2D::new(rerun::datatypes::Range2D {
                x_range: [-30.0, 110.0].into(),
                y_range: [-110.0, 22.0].into(),
            }),
        )?;
        versus.push(v);
    }
    let mut tabs = Vec::new();
    for (name, nodes) in [("headline", &headline), ("versus", &versus), ("ISE", &ise)] {
        if !nodes.is_empty() {
            let refs: Vec<&Node> = nodes.iter().collect();
            tabs.push(bp.container(bpc::ContainerKind::Grid, name, &refs, &[], None)?);
        }
    }
    let tab_refs: Vec<&Node> = tabs.iter().collect();
    let right = bp.container(
        bpc::ContainerKind::Tabs,
        "metrics",
        &tab_refs,
        &[],
        tab_refs.first().copied(),
    )?;
    bp.root(&left, &right, [0.55, 0.45], "building the campaign layout")?;
    send_blueprint(rec, &storage.take());
    Ok(())
}
