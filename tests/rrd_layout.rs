//! The recording's layout and the plots made to be read (issue 22), read back
//! by the real Rerun reader (Python `rerun-sdk==0.36.3`, through
//! tests/helpers/rrd_blueprint.py and rrd_scalars.py): the chase view tracks
//! the aircraft, the spectra tab holds each phase's PSDs, and a yaw that
//! crosses ±180° plots without a jump. Skipped without the reader unless
//! `VSKYE_REQUIRE_RERUN=1`; needs the `viz` feature.
#![cfg(feature = "viz")]

mod common;

use common::cli::{bin, stderr};
use common::mission_path as mission;
use common::rrd::{reader_available, rows, Recording};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The JSON a helper script prints about `rrd`.
fn helper(script: &str, rrd: &Path, extra: &[&str]) -> Value {
    let out = Command::new("python3")
        .arg(common::repo().join("tests/helpers").join(script))
        .arg(rrd)
        .args(extra)
        .output()
        .expect("running python3");
    assert!(out.status.success(), "{script}: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("bad JSON from {script}: {e}"))
}

/// The first value of a blueprint component: `[[x, …]]` → `x`.
fn first<'a>(entity: &'a Value, component: &str) -> Option<&'a Value> {
    entity[component].as_array()?.last()?.as_array()?.first()
}

/// The views (entity path, entity) whose display name starts with `name`.
fn views<'a>(bp: &'a Value, name: &str) -> Vec<(&'a String, &'a Value)> {
    bp["entities"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(p, e)| {
            p.starts_with("/view/")
                && first(e, "ViewBlueprint:display_name")
                    .and_then(Value::as_str)
                    .is_some_and(|n| n.starts_with(name))
        })
        .collect()
}

#[test]
fn the_chase_view_tracks_the_aircraft_and_each_phase_has_its_spectra() {
    if !reader_available("the_chase_view_tracks_the_aircraft_and_each_phase_has_its_spectra") {
        return;
    }
    let mut cmd = bin();
    cmd.arg(mission("vtol-steps.toml"))
        .args(["--duration", "30", "-q"]);
    let rec = Recording::run(cmd, false).ok();
    let s = rec.complete();
    let bps = helper("rrd_blueprint.py", &rec.rrd(), &[]);
    assert_eq!(bps.as_array().unwrap().len(), 1, "one layout");
    let bp = &bps[0];
    let eye = |view: &str| bp["entities"][format!("{view}/EyeControls3D")].clone();

    let chase = views(bp, "chase");
    assert_eq!(chase.len(), 1, "one chase view");
    let (path, v) = chase[0];
    assert_eq!(first(v, "ViewBlueprint:class_identifier").unwrap(), "3D");
    let tracked = first(&eye(path), "EyeControls3D:tracking_entity")
        .and_then(Value::as_str)
        .expect("the chase view tracks an entity")
        .trim_start_matches('/')
        .to_string();
    assert!(
        tracked.starts_with("world/aircraft/"),
        "the chase view tracks {tracked}"
    );
    // The overview beside it frames the mission and tracks nothing.
    let overview = views(bp, "3D — NED world");
    assert_eq!(overview.len(), 1);
    assert!(first(&eye(overview[0].0), "EyeControls3D:tracking_entity").is_none());

    // The spectra: a tab per phase, a bar chart of each group.
    let spectra_views: Vec<String> = bp["entities"]
        .as_object()
        .unwrap()
        .values()
        .filter(|e| {
            first(e, "ViewBlueprint:class_identifier").and_then(Value::as_str) == Some("BarChart")
        })
        .filter_map(|e| {
            first(e, "ViewBlueprint:space_origin")?
                .as_str()
                .map(String::from)
        })
        .collect();
    for g in ["rates", "throttle", "tilt"] {
        assert!(
            spectra_views.contains(&format!("/spectra/0/{g}")),
            "{g}: {spectra_views:?}"
        );
    }
    // vtol-steps has one phase, flown to the 30 s cap: its spectra are
    // logged at the end of the flight.
    for e in [
        "/spectra/0/rates/p",
        "/spectra/0/rates/q",
        "/spectra/0/rates/r",
        "/spectra/0/throttle/delta_r",
        "/spectra/0/tilt/lambda_l",
    ] {
        assert_eq!(rows(&s, e), 1, "{e}");
    }
}

#[test]
fn a_yaw_through_180_degrees_plots_without_a_jump() {
    if !reader_available("a_yaw_through_180_degrees_plots_without_a_jump") {
        return;
    }
    // The circuit's third leg flies south: the yaw and the course cross ±180°.
    let mut cmd = bin();
    cmd.arg(mission("fixed-wing-circuit.toml")).args([
        "--duration",
        "230",
        "--log-rate",
        "10",
        "-q",
    ]);
    let rec = Recording::run(cmd, false).ok();
    let rows = helper("rrd_scalars.py", &rec.rrd(), &["/plots/fixed_wing/yaw"]);
    let rows = rows.as_array().unwrap();
    let value = |r: &Value, i: usize| r[1].get(i).and_then(Value::as_f64);
    let (mut steps, mut beyond) = (0, 0);
    for w in rows.windows(2) {
        for i in [0, 1] {
            if let (Some(a), Some(b)) = (value(&w[0], i), value(&w[1], i)) {
                steps += 1;
                assert!(
                    (b - a).abs() < 30.0,
                    "series {i} jumps from {a}° to {b}° at t = {} ns",
                    w[1][0]
                );
            }
        }
        if value(&w[1], 0).is_some_and(|y| y.abs() > 185.0) {
            beyond += 1;
        }
    }
    assert!(steps > 1500, "{steps} steps of yaw and course");
    assert!(beyond > 50, "the yaw went past ±180° on {beyond} rows");
    // The reference is on the yaw's branch: within ±180° of it.
    for r in rows {
        if let (Some(y), Some(yr)) = (value(r, 0), value(r, 2)) {
            assert!((yr - y).abs() <= 180.0 + 1e-3, "yaw {y}, ref {yr}");
        }
    }
}

#[test]
fn on_sensors_the_estimated_alpha_is_plotted_against_the_truth() {
    if !reader_available("on_sensors_the_estimated_alpha_is_plotted_against_the_truth") {
        return;
    }
    let mut cmd = bin();
    cmd.arg(mission("paper-sensors.toml"))
        .args(["--duration", "20", "--log-rate", "10", "-q"]);
    let rec = Recording::run(cmd, false).ok();
    let rows = helper("rrd_scalars.py", &rec.rrd(), &["/plots/estimate/alpha"]);
    let pairs: Vec<(f64, f64)> = rows
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| Some((r[1].get(0)?.as_f64()?, r[1].get(1)?.as_f64()?)))
        .collect();
    assert!(pairs.len() > 150, "{} rows with α and α^", pairs.len());
    assert!(
        pairs.iter().any(|(a, e)| a != e),
        "the estimate is not the truth"
    );
}

/// A hop with a touch-down (take off to 5 m, 3 m north, land).
const HOP: &str = r#"
name = "hop"
duration = 40.0
[initial]
kind = "ground"
[[phases]]
kind = "takeoff"
altitude_m = 5.0
[[phases]]
kind = "vtol"
speed_m_s = 2.0
waypoints = [ { position_ned = [3.0, 0.0, -5.0], acceptance_radius_m = 0.5, hold_s = 1.0 } ]
[[phases]]
kind = "land"
"#;

/// The container entities named `name`.
fn containers<'a>(bp: &'a Value, name: &str) -> Vec<&'a Value> {
    bp["entities"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(p, e)| {
            p.starts_with("/container/")
                && first(e, "ContainerBlueprint:display_name").and_then(Value::as_str) == Some(name)
        })
        .map(|(_, e)| e)
        .collect()
}

#[test]
fn a_campaign_recording_has_a_layout_made_for_it() {
    if !reader_available("a_campaign_recording_has_a_layout_made_for_it") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("hop.toml"), HOP).unwrap();
    let c = dir.path().join("c.toml");
    std::fs::write(
        &c,
        "mission = \"hop.toml\"\nruns = 4\nseed = 3\n[vary]\n\"airframe.mass_kg\" = { uniform = [0.72, 0.78] }\n",
    )
    .unwrap();
    let rrd = dir.path().join("c.rrd");
    let out = bin()
        .arg("sweep")
        .arg(&c)
        .arg("--out")
        .arg(dir.path().join("o"))
        .arg("--save")
        .arg(&rrd)
        .arg("-q")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let s = common::rrd::summary(&rrd);
    let entities = s["entities"].as_object().unwrap();
    assert!(entities.contains_key("/outcomes/completed"), "{entities:?}");
    assert!(entities.contains_key("/versus/touchdown.miss_m/airframe.mass_kg/axes/labels"));
    let bps = helper("rrd_blueprint.py", &rrd, &[]);
    let bp = &bps[0];
    let world = views(bp, "every run");
    assert_eq!(world.len(), 1, "the 3D overlay");
    assert_eq!(views(bp, "outcomes").len(), 1);
    // The headline histograms that exist (a hop has no transition), the
    // scatter charts, the ISE histograms: a tab each.
    for tab in ["headline", "versus", "ISE"] {
        assert_eq!(containers(bp, tab).len(), 1, "{tab}");
    }
    let n = |tab: &str| {
        containers(bp, tab)[0]["ContainerBlueprint:contents"][0]
            .as_array()
            .map_or(0, Vec::len)
    };
    assert_eq!(n("headline"), 2, "touch-down speed and miss");
    assert!(n("ISE") >= 3);
    let miss = views(bp, "touchdown.miss_m vs airframe.mass_kg");
    assert_eq!(miss.len(), 1);
    assert_eq!(
        first(miss[0].1, "ViewBlueprint:space_origin").unwrap(),
        "/versus/touchdown.miss_m/airframe.mass_kg"
    );
    // One chart per metric and key, and no other 2D view.
    let charts = bp["entities"]
        .as_object()
        .unwrap()
        .values()
        .filter(|e| {
            first(e, "ViewBlueprint:class_identifier").and_then(Value::as_str) == Some("2D")
        })
        .count();
    assert_eq!(n("versus"), charts);
    assert!(charts >= 2, "touch-down speed and miss against the mass");
}
