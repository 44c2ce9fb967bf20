//! `vskye-viz compare`: several flights in one recording. Each flight is
//! logged under `flights/<label>/` with the same entities as a single
//! flight (the aircraft, its trajectory, every plot), every series of a
//! flight in its own colour; `compare/diff` holds the document of what
//! differs (written by the caller); the layout overlays the flights in one
//! 3D view and draws every plot with one series per flight.
//!
//! The flights are flown first (in parallel, by the caller) and logged
//! afterwards: a comparison is read once the flights are over.

use super::*;

/// Root of the compared flights.
pub const FLIGHTS: &str = "flights";
/// The document of differing keys and side-by-side metrics.
pub const DIFF: &str = "compare/diff";

/// One flown flight to compare.
pub struct Compared<'a> {
    /// Its label (`key=value`, or the mission's name); its entity path part
    /// is [`label_part`] of it.
    pub label: String,
    pub mission: &'a Mission,
    pub samples: &'a [Sample],
    pub report: &'a Report,
}

/// Where the comparison goes: a file and any live viewers (spawned,
/// connected, or served to a browser).
#[derive(Debug, Clone, Default)]
pub struct CompareTarget {
    pub save: Option<PathBuf>,
    pub live: Vec<LiveTarget>,
}

/// The comparison once logged: what the user is told, and the served web
/// viewer to keep up (`LiveTarget::Serve`) until they stop it.
pub struct Logged {
    /// One line per destination.
    pub banner: Vec<String>,
    pub serving: Option<Serving>,
}

pub use vskye_core::campaign::edit::label_part;

/// The colour of flight `i`.
pub fn flight_color(i: usize) -> (u8, u8, u8) {
    const PALETTE: [(u8, u8, u8); 6] = [
        (80, 170, 255),
        (255, 140, 50),
        (110, 220, 110),
        (235, 90, 200),
        (240, 220, 70),
        (160, 130, 255),
    ];
    PALETTE[i % PALETTE.len()]
}

/// A reference series: the flight's colour, paler.
fn pale(c: (u8, u8, u8)) -> (u8, u8, u8) {
    let m = |x: u8| ((x as u16 + 255) / 2) as u8;
    (m(c.0), m(c.1), m(c.2))
}

/// One stream per destination (all with one recording id), with the URL
/// of the web viewer it serves, if it does; the banner.
type Streams = (Vec<(RecordingStream, Option<String>)>, Vec<String>);

fn streams(target: &CompareTarget, name: &str) -> Result<Streams> {
    let id = new_recording_id();
    let builder = || {
        RecordingStreamBuilder::new(APP_ID)
            .recording_id(id.clone())
            .recording_name(name)
    };
    let mut out = Vec::new();
    let mut banner = Vec::new();
    let stats = Arc::new(LiveStats::default());
    for t in &target.live {
        let (fw, url) = open_live(t, &stats, &mut banner)?;
        let (_, store_info, props, batcher, hooks, _) = builder().into_args();
        out.push((
            RecordingStream::new(store_info, props, batcher, hooks, Box::new(fw))?,
            url,
        ));
    }
    // The file last: a viewer that cannot be opened leaves no stray file.
    if let Some(p) = &target.save {
        let rec = builder().save(p).map_err(|source| Error::Create {
            path: p.clone(),
            source,
        })?;
        out.push((rec, None));
        banner.push(format!("saving the comparison to {}", p.display()));
    }
    Ok((out, banner))
}

/// Logs the flights, the diff document and the layout to every target.
/// A served viewer's stream is kept in the [`Logged`] returned (the
/// browser may connect after the logging is over: the server holds the
/// recording for it).
pub fn save(target: &CompareTarget, flights: &[Compared], diff_markdown: &str) -> Result<Logged> {
    let (recs, banner) = streams(target, "comparison")?;
    let mut serving = None;
    for (rec, served) in recs {
        rec.set_log_tick_enabled(false);
        rec.set_log_time_enabled(false);
        rec.log_static(FLIGHTS, &ViewCoordinates::FRD())?;
        rec.log_static(DIFF, &TextDocument::from_markdown(diff_markdown))?;
        // One thread per flight (as they were flown): building the columns
        // is most of the cost, and a stream takes rows from any thread
        // (each thread has its own time cursor).
        std::thread::scope(|scope| {
            let handles: Vec<_> = flights
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let rec = &rec;
                    scope.spawn(move || log_flight(rec, f, flight_color(i)))
                })
                .collect();
            handles
                .into_iter()
                .try_for_each(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
        })?;
        let labels: Vec<&str> = flights.iter().map(|f| f.label.as_str()).collect();
        let sensors = flights.iter().any(|f| f.mission.sensors.enabled);
        send_blueprint(&rec, &layout(&labels, sensors)?);
        rec.flush_blocking().map_err(|source| Error::Finish {
            what: "writing the comparison".into(),
            source,
        })?;
        if let Some(url) = served {
            serving = Some(Serving::new(url, rec));
        }
    }
    Ok(Logged { banner, serving })
}

fn log_flight(rec: &RecordingStream, f: &Compared, color: (u8, u8, u8)) -> Result<()> {
    let pre = format!("{FLIGHTS}/{}/", label_part(&f.label));
    let c = rgb(color.0, color.1, color.2);
    rec.log_static(
        format!("{pre}{}", paths::MODEL),
        &Asset3D::from_file_contents(model::VSKYE_GLB.to_vec(), Some(rerun::MediaType::glb())),
    )?;
    // The whole trajectory, static (10 Hz of points).
    let every = ((0.1 / f.mission.timing.control_period_s).round() as usize).max(1);
    let strip: Vec<[f32; 3]> = f
        .samples
        .iter()
        .step_by(every)
        .map(|s| f3(&s.state.p_ned))
        .collect();
    rec.log_static(
        format!("{pre}{}", paths::TRAJECTORY),
        &LineStrips3D::new([strip])
            .with_colors([c])
            .with_radii([-2.0_f32])
            .with_labels([f.label.as_str()]),
    )?;
    for def in PLOTS {
        let n = def.series.len();
        rec.log_static(
            format!("{pre}{}", def.path),
            &SeriesLines::new()
                .with_names(def.series.iter().map(|s| format!("{}: {}", f.label, s.0)))
                .with_colors((0..n).map(|k| {
                    // Measured series in the flight's colour, the rest paler.
                    let (r, g, b) = if k == 0 || (n >= 4 && k == 1) {
                        color
                    } else {
                        pale(color)
                    };
                    rgb(r, g, b)
                }))
                .with_widths((0..n).map(|_| 1.5_f32))
                .with_visible_series((0..n).map(|k| k < def.hidden_from)),
        )?;
    }
    let mut rows = Rows::new();
    rows.prefix = pre.clone();
    for s in f.samples {
        rows.push(s, None);
        if rows.len() >= FILE_CHUNK_ROWS {
            rows.send(rec)?;
        }
    }
    rows.send(rec)?;
    rec.set_duration_secs(TIMELINE, f.report.sim_time_s);
    rec.log(
        format!("{pre}{}", paths::REPORT),
        &TextDocument::from_markdown(format!(
            "# {}\n\n```text\n{}```",
            f.label,
            f.report.summary()
        )),
    )?;
    Ok(())
}

/// The comparison's layout: the flights overlaid in 3D beside the diff
/// document, and tabs of plots with one series per flight.
fn layout(labels: &[&str], sensors: bool) -> Result<Vec<LogMsg>> {
    let (rec, storage) = RecordingStreamBuilder::new(APP_ID)
        .recording_id(format!("{}-compare-blueprint", new_recording_id()))
        .blueprint()
        .memory()?;
    rec.set_time_sequence("blueprint", 0);
    let mut bp = Bp {
        rec,
        seed: 3,
        time_range: rerun::datatypes::TimeRange::EVERYTHING,
    };
    let world = bp.view(
        "3D",
        "the flights (trajectory colour = flight)",
        &format!("/{FLIGHTS}"),
        &["$origin/**"],
    )?;
    let diff = bp.view(
        "TextDocument",
        "what differs",
        &format!("/{DIFF}"),
        &["$origin"],
    )?;
    let left = bp.container(
        bpc::ContainerKind::Vertical,
        "left",
        &[&world, &diff],
        &[0.55, 0.45],
        None,
    )?;
    use ix::*;
    let mut groups: Vec<(&str, Vec<usize>)> = vec![
        ("VTOL loops", vec![POS_NE, ALT, VZ, ATT_V, HEADING, RATE_P]),
        ("fixed-wing loops", vec![ROLL_PITCH, YAW, AIRSPEED, ALT]),
        ("aerodynamics", vec![ALPHA, AIRSPEED, FORCES, WIND]),
        ("actuators", vec![THROTTLE, TILT, THRUST]),
    ];
    if sensors {
        groups.push(("estimate vs truth", sensed::ESTIMATE_PLOTS.to_vec()));
        groups.push(("sensors", sensed::SENSOR_PLOTS.to_vec()));
    }
    let mut tabs = Vec::new();
    for (name, items) in groups {
        let mut views = Vec::new();
        for i in items {
            let d = &PLOTS[i];
            let contents: Vec<String> = labels
                .iter()
                .map(|l| format!("/{FLIGHTS}/{}/{}", label_part(l), d.path))
                .collect();
            let refs: Vec<&str> = contents.iter().map(String::as_str).collect();
            let v = bp.view("TimeSeries", d.title, &format!("/{FLIGHTS}"), &refs)?;
            bp.prop(
                &v,
                "PlotLegend",
                &bpa::PlotLegend::new().with_corner(bpc::Corner2D::RightTop),
            )?;
            views.push(v);
        }
        let refs: Vec<&Node> = views.iter().collect();
        tabs.push(bp.container(bpc::ContainerKind::Grid, name, &refs, &[], None)?);
    }
    let refs: Vec<&Node> = tabs.iter().collect();
    let right = bp.container(
        bpc::ContainerKind::Tabs,
        "plots",
        &refs,
        &[],
        refs.first().copied(),
    )?;
    bp.root(
        &left,
        &right,
        [0.45, 0.55],
        "building the comparison layout",
    )?;
    Ok(storage.take())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_single_path_parts() {
        assert_eq!(
            label_part("controller.gains=\"tuned\""),
            "controller.gains=_tuned_"
        );
        assert_eq!(label_part("a/b c"), "a_b_c");
        assert_ne!(flight_color(0), flight_color(1));
    }
}
