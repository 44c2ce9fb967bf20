//! The atmosphere in missions and flights: `[wind]` errors located in the
//! file, seeded turbulence that is the same bit for bit and differs with
//! the seed, steady air that flies today's path, and the CSV's wind columns
//! (mean + turbulence + gust, the gust's 1-cosine at its rows).

mod common;

use common::cli::{bin, with_csv};
use common::flight::{fly_text, trajectory_bits as bits};
use common::text::{assert_refused, hold, hover_at};
use nalgebra::Vector3;
use vskye_core::atmosphere::{Atmosphere, GustSpec, WindSpec};
use vskye_core::dynamics::State;
use vskye_core::mission::Mission;
use vskye_core::telemetry::Sample;

/// Hover at 100 m, holding the point, for `duration` s; `wind` is the
/// `[wind]` table's body (with its sub-tables).
fn hover(seed: u64, duration: f64, wind: &str) -> String {
    format!(
        "name = \"air\"\nseed = {seed}\nduration = {duration}\n{}{}[wind]\n{wind}",
        hover_at(-100.0),
        hold(duration, -100.0)
    )
}

fn fly(src: &str) -> Vec<Sample> {
    fly_text(src).samples
}

#[test]
fn bad_wind_values_are_located_errors() {
    // `hover(..)` puts the [wind] table's first key on line 12.
    let cases: [(&str, &str, &str, &[&str]); 7] = [
        (
            "negative intensity",
            "w20_m_s = -3.0\n",
            "12:1",
            &["`wind.w20_m_s`", "must be a finite speed ≥ 0 m/s, got -3"],
        ),
        (
            "unknown level",
            "turbulence = \"extreme\"\n",
            "12:14",
            &["`wind.turbulence`", "unknown value `extreme`", "`moderate`"],
        ),
        (
            "gust of zero duration",
            "[[wind.gusts]]\nt_s = 1.0\nduration_s = 0.0\nvelocity_ned = [0.0, 2.0, 0.0]\n",
            "14:1",
            &[
                "`wind.gusts[0].duration_s`",
                "must be a finite duration > 0 s, got 0",
            ],
        ),
        (
            "gust of negative duration, the second",
            "[[wind.gusts]]\nt_s = 1.0\nduration_s = 1.0\nvelocity_ned = [0.0, 2.0, 0.0]\n\
             [[wind.gusts]]\nt_s = 3.0\nduration_s = -2.0\nvelocity_ned = [0.0, 2.0, 0.0]\n",
            "18:1",
            &["`wind.gusts[1].duration_s`", "got -2"],
        ),
        (
            "non-finite gust vector",
            "[[wind.gusts]]\nt_s = 1.0\nduration_s = 1.0\nvelocity_ned = [0.0, nan, 0.0]\n",
            "15:1",
            &[
                "`wind.gusts[0].velocity_ned`",
                "must be three finite numbers",
            ],
        ),
        (
            "non-finite mean wind",
            "velocity_ned = [0.0, -inf, 0.0]\n",
            "12:1",
            &["`wind.velocity_ned`", "must be a finite number, got -inf"],
        ),
        (
            "shear exponent out of range",
            "velocity_ned = [2.0, 0.0, 0.0]\nshear = { law = \"power\", exponent = 1.5 }\n",
            "13:26",
            &["`wind.shear.exponent`", "must be between 0 and 1, got 1.5"],
        ),
    ];
    for (what, wind, loc, needles) in cases {
        assert_refused(what, &hover(1, 5.0, wind), loc, needles);
    }
    // Both a level and a W20 is ambiguous.
    assert_refused(
        "a level and a W20",
        &hover(1, 5.0, "turbulence = \"light\"\nw20_m_s = 5.0\n"),
        "13:1",
        &["not both"],
    );
}

#[test]
fn same_seed_same_flight_other_seed_other_flight() {
    let wind = "velocity_ned = [0.0, 1.0, 0.0]\nturbulence = \"moderate\"\n";
    let a = fly(&hover(11, 20.0, wind));
    let b = fly(&hover(11, 20.0, wind));
    let c = fly(&hover(12, 20.0, wind));
    let calm = fly(&hover(11, 20.0, "velocity_ned = [0.0, 1.0, 0.0]\n"));
    assert_eq!(a.len(), 1001);
    assert!(bits(&a) == bits(&b), "same seed, different flight");
    // Other seed: other air from the first step, and another flight.
    for k in 0..a.len() {
        assert_ne!(a[k].wind, c[k].wind, "step {k}");
    }
    let apart = |x: &[Sample], y: &[Sample]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p.state.p_ned - q.state.p_ned).norm())
            .fold(0.0, f64::max)
    };
    // σ ≈ 1.7 m/s of air at 100 m moves a hovering 0.75 kg wing by
    // decimetres at least within 20 s.
    eprintln!(
        "largest position difference: other seed {:.3} m, calm {:.3} m",
        apart(&a, &c),
        apart(&a, &calm)
    );
    assert!(apart(&a, &c) > 0.05, "{}", apart(&a, &c));
    assert!(apart(&a, &calm) > 0.05, "{}", apart(&a, &calm));
    // In steady air the samples carry the constant wind.
    assert!(calm
        .iter()
        .all(|s| s.wind.total_ned() == Vector3::new(0.0, 1.0, 0.0)));
}

#[test]
fn no_turbulence_flies_todays_constant_wind_bit_for_bit() {
    let steady = "velocity_ned = [0.5, 1.0, 0.0]\n";
    let reference = bits(&fly(&hover(3, 15.0, steady)));
    // `turbulence` absent, W20 = 0 (defined as no turbulence), a floor
    // without turbulence, another seed: all the same steady air.
    for wind in [
        "velocity_ned = [0.5, 1.0, 0.0]\nw20_m_s = 0.0\n",
        "velocity_ned = [0.5, 1.0, 0.0]\nturbulence_speed_floor_m_s = 3.0\n",
    ] {
        assert!(reference == bits(&fly(&hover(3, 15.0, wind))), "{wind}");
    }
    assert!(reference == bits(&fly(&hover(4, 15.0, steady))));
    // And the steady path is the one without any atmosphere object.
    let m = Mission::from_toml(&hover(3, 1.0, steady), "a.toml", None).unwrap();
    assert!(Atmosphere::from_spec(&m.wind, m.seed).is_none());
    // A tiny W20 is turbulence (and moves the flight).
    assert!(
        reference
            != bits(&fly(&hover(
                3,
                15.0,
                "velocity_ned = [0.5, 1.0, 0.0]\nw20_m_s = 0.5\n"
            )))
    );
}

/// The mission `src` flown by the binary: the CSV's header and rows as
/// numbers (the mode column NaN).
fn csv_of(src: &str, dir: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let (toml, csv) = (dir.join("m.toml"), dir.join("m.csv"));
    std::fs::write(&toml, src).unwrap();
    let mut cmd = bin();
    cmd.arg(&toml).args(["--fast", "--quiet"]);
    let csv = with_csv(cmd, &csv).1;
    let rows = csv.numeric();
    (csv.header, rows)
}

#[test]
fn csv_wind_is_mean_plus_turbulence_plus_gust_and_shows_the_one_minus_cosine() {
    let dir = tempfile::tempdir().unwrap();
    let gust = "[[wind.gusts]]\nt_s = 4.0\nduration_s = 2.0\nvelocity_ned = [0.0, 3.0, -1.0]\n";
    let mean = Vector3::new(0.5, 1.0, 0.0);

    // Gust alone: every row is the mean, plus ½ v (1 − cos) inside the
    // window, exactly.
    let (h, rows) = csv_of(
        // The paper's loops: the wind laws' lean would hold the point.
        &hover(
            5,
            10.0,
            &format!("velocity_ned = [0.5, 1.0, 0.0]\n{gust}[controller.wind]\nenabled = false\n"),
        ),
        dir.path(),
    );
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("no column {n}"))
    };
    let (t, wn, we, wd) = (col("t"), col("wind_n"), col("wind_e"), col("wind_d"));
    assert_eq!(rows.len(), 501);
    let peak = Vector3::new(0.0, 3.0, -1.0);
    for r in &rows {
        let w = Vector3::new(r[wn], r[we], r[wd]);
        let x = (r[t] - 4.0) / 2.0;
        let f = if (0.0..=1.0).contains(&x) {
            0.5 * (1.0 - (std::f64::consts::TAU * x).cos())
        } else {
            0.0
        };
        assert!((w - (mean + peak * f)).norm() < 1e-12, "t {}: {w}", r[t]);
        if !(4.0..=6.0).contains(&r[t]) {
            assert_eq!(w, mean, "t {}", r[t]);
        }
    }
    let at = |s: f64| rows.iter().find(|r| r[t] == s).unwrap();
    assert!((at(5.0)[we] - 4.0).abs() < 1e-12 && (at(5.0)[wd] + 1.0).abs() < 1e-12);
    assert!((at(4.5)[we] - 2.5).abs() < 1e-12 && (at(5.5)[we] - 2.5).abs() < 1e-12);
    // The gust moves the aircraft: it is in the air data, not only the log.
    let y = col("y");
    let drift = rows.iter().map(|r| r[y]).fold(0.0, f64::max);
    assert!(drift > 0.05, "gust drift {drift} m");

    // Calm missions write their constant wind in every row.
    let (h, rows) = csv_of(&hover(5, 2.0, ""), dir.path());
    let i = h.iter().position(|c| c == "wind_n").unwrap();
    assert!(rows.iter().all(|r| r[i..i + 3] == [0.0, 0.0, 0.0]));

    // Turbulence and gust: the columns equal an atmosphere replayed from
    // the CSV's own state (bit for bit: the same calls on the same
    // numbers), and are its mean + turbulence + gust.
    let wind = format!("velocity_ned = [0.5, 1.0, 0.0]\nturbulence = \"light\"\n{gust}");
    let (h, rows) = csv_of(&hover(9, 10.0, &wind), dir.path());
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    let spec = WindSpec {
        velocity_ned: [0.5, 1.0, 0.0],
        turbulence: Some(vskye_core::atmosphere::TurbulenceLevel::Light),
        gusts: vec![GustSpec {
            t_s: 4.0,
            duration_s: 2.0,
            velocity_ned: [0.0, 3.0, -1.0],
        }],
        ..WindSpec::default()
    };
    let mut atm = Atmosphere::from_spec(&spec, 9).unwrap();
    let mut turbulence_seen = 0.0f64;
    for r in &rows {
        let v3 = |a: &str, b: &str, d: &str| Vector3::new(r[c(a)], r[c(b)], r[c(d)]);
        let st = State {
            p_ned: v3("x", "y", "z"),
            v_body: v3("u", "v", "w"),
            q: nalgebra::Quaternion::new(r[c("q0")], r[c("q1")], r[c("q2")], r[c("q3")]),
            w_body: v3("p", "q", "r"),
        };
        let s = atm.wind_ned(r[c("t")], 0.02, &st.p_ned, &(st.attitude() * st.v_body));
        assert_eq!(
            v3("wind_n", "wind_e", "wind_d"),
            s.total_ned(),
            "t {}",
            r[c("t")]
        );
        assert_eq!(s.total_ned(), s.mean_ned + s.turbulence_ned + s.gust_ned);
        assert_eq!(s.mean_ned, mean);
        turbulence_seen = turbulence_seen.max(s.turbulence_ned.norm());
    }
    assert!(turbulence_seen > 0.1, "{turbulence_seen}");
}
