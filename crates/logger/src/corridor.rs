//! The transition corridor view (`plots/transition/…`): a 2D chart of
//! airspeed against 3-2-1 pitch with the corridor of
//! [`vskye_core::trim::default_corridor`] (where altitude and pitch can be held
//! within the actuator limits, along-track acceleration within ±0.5 g), its
//! level-flight trim line, the stall lines, and the flown transitions drawn
//! on it as paths coloured by time.
//!
//! A 2D view draws y downward and has no axes of its own, so the chart is
//! in its own units: x = [`X_PER_M_S`] per m/s of airspeed, y = −pitch in
//! degrees (nose up is up), with the grid and its labels logged here.

use super::*;
use vskye_core::params::Airframe;
use vskye_core::trim::{Branch, CorridorCell, CorridorColumn};

/// The view's origin.
pub const CORRIDOR_ROOT: &str = "plots/transition";
/// Corridor cells, by branch (rotors pulling as in the hover / pushing).
pub const CORRIDOR_PULLING: &str = "plots/transition/corridor/pulling";
pub const CORRIDOR_PUSHING: &str = "plots/transition/corridor/pushing";
/// Level flight: zero along-track acceleration.
pub const CORRIDOR_TRIM: &str = "plots/transition/trim";
/// Pitch = ±α_stall (α = θ on a level path) and the stall speed.
pub const CORRIDOR_STALL: &str = "plots/transition/stall";
/// Grid lines and their labels.
pub const CORRIDOR_GRID: &str = "plots/transition/grid";
/// The flown (back-)transitions: `plots/transition/flown/<n>`.
pub const CORRIDOR_FLOWN: &str = "plots/transition/flown";

/// Chart units per m/s of airspeed (the pitch axis is 1 per degree).
pub const X_PER_M_S: f64 = 7.5;
/// Highest airspeed drawn (m/s), the end of the default corridor.
const V_MAX: f64 = 24.0;
/// A point of the flown path when it has moved this far on the chart, or
/// after this many simulated seconds (the path is re-logged whole).
const FLOWN_STEP: f32 = 1.5;
const FLOWN_DT: f64 = 0.25;
/// The path's colour runs over this many seconds of the manoeuvre.
const FLOWN_COLOUR_S: f64 = 8.0;

/// Chart coordinates of (airspeed m/s, pitch rad).
pub fn chart_xy(airspeed_m_s: f64, pitch_rad: f64) -> [f32; 2] {
    [
        (airspeed_m_s * X_PER_M_S) as f32,
        (-pitch_rad.to_degrees()) as f32,
    ]
}

fn lerp(a: (u8, u8, u8), b: (u8, u8, u8), t: f64) -> Color {
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t.clamp(0.0, 1.0)).round() as u8;
    rgb(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// Braking blue, steady grey, accelerating orange (±the corridor's bound).
fn accel_color(a: f64, limit: f64) -> Color {
    let x = (a / limit).clamp(-1.0, 1.0);
    const STEADY: (u8, u8, u8) = (190, 190, 190);
    if x < 0.0 {
        lerp(STEADY, (50, 110, 255), -x)
    } else {
        lerp(STEADY, (255, 120, 30), x)
    }
}

/// Elapsed time in the manoeuvre: violet at the start to yellow.
fn time_color(elapsed_s: f64) -> Color {
    let t = elapsed_s / FLOWN_COLOUR_S;
    if t < 0.5 {
        lerp((150, 60, 255), (40, 220, 200), 2.0 * t)
    } else {
        lerp((40, 220, 200), (255, 240, 40), 2.0 * t - 1.0)
    }
}

/// The trim line: each trim joined to the nearest one of the same branch at
/// the previous airspeed (within 15°), as two-point strips.
fn trim_segments(cols: &[CorridorColumn]) -> Vec<[[f32; 2]; 2]> {
    let mut out = Vec::new();
    for w in cols.windows(2) {
        for b in &w[1].trims {
            let prev = w[0]
                .trims
                .iter()
                .filter(|a| a.branch == b.branch)
                .min_by(|x, y| {
                    (x.pitch_rad - b.pitch_rad)
                        .abs()
                        .total_cmp(&(y.pitch_rad - b.pitch_rad).abs())
                });
            if let Some(a) = prev.filter(|a| (a.pitch_rad - b.pitch_rad).abs() < 15f64.to_radians())
            {
                out.push([
                    chart_xy(a.airspeed_m_s, a.pitch_rad),
                    chart_xy(b.airspeed_m_s, b.pitch_rad),
                ]);
            }
        }
    }
    out
}

/// Logs the corridor, the trim and stall lines and the grid (static, once
/// per recording).
pub(super) fn log_corridor_columns(
    rec: &RecordingStream,
    af: &Airframe,
    cols: &[CorridorColumn],
) -> Result<()> {
    let limit = vskye_core::trim::DEFAULT_ACCEL_LIMIT_M_S2;
    for (path, branch) in [
        (CORRIDOR_PULLING, Branch::Pulling),
        (CORRIDOR_PUSHING, Branch::Pushing),
    ] {
        let cells: Vec<&CorridorCell> = cols
            .iter()
            .flat_map(|c| &c.cells)
            .filter(|c| c.branch == branch)
            .collect();
        rec.log_static(
            path,
            &Points2D::new(cells.iter().map(|c| chart_xy(c.airspeed_m_s, c.pitch_rad)))
                .with_colors(cells.iter().map(|c| accel_color(c.accel_along_m_s2, limit)))
                .with_radii([-2.5_f32])
                .with_draw_order(10.0),
        )?;
    }
    let trims: Vec<&CorridorCell> = cols.iter().flat_map(|c| &c.trims).collect();
    rec.log_static(
        format!("{CORRIDOR_TRIM}/points"),
        &Points2D::new(trims.iter().map(|c| chart_xy(c.airspeed_m_s, c.pitch_rad)))
            .with_colors([rgb(255, 255, 255)])
            .with_radii([-1.5_f32])
            .with_draw_order(20.0),
    )?;
    rec.log_static(
        CORRIDOR_TRIM,
        &LineStrips2D::new(trim_segments(cols))
            .with_colors([rgb(255, 255, 255)])
            .with_radii([-1.0_f32])
            .with_draw_order(20.0),
    )?;
    let stall = af.alpha_stall_deg.to_radians();
    let v_stall = af.stall_speed_m_s();
    let x_end = (V_MAX * X_PER_M_S) as f32;
    rec.log_static(
        CORRIDOR_STALL,
        &LineStrips2D::new([
            [chart_xy(0.0, stall), [x_end, chart_xy(0.0, stall)[1]]],
            [chart_xy(0.0, -stall), [x_end, chart_xy(0.0, -stall)[1]]],
            [
                chart_xy(v_stall, -FRAC_PI_2_F),
                chart_xy(v_stall, FRAC_PI_2_F),
            ],
        ])
        .with_colors([rgb(255, 60, 60)])
        .with_radii([-1.0_f32])
        .with_labels([
            format!("stall α = +{:.0}°", af.alpha_stall_deg),
            format!("stall α = −{:.0}°", af.alpha_stall_deg),
            format!("V_stall {v_stall:.1} m/s"),
        ])
        .with_show_labels(true)
        .with_draw_order(25.0),
    )?;
    log_grid(rec)
}

const FRAC_PI_2_F: f64 = std::f64::consts::FRAC_PI_2;

fn log_grid(rec: &RecordingStream) -> Result<()> {
    let grey = Color::from_unmultiplied_rgba(200, 200, 200, 70);
    let x_end = (V_MAX * X_PER_M_S) as f32;
    let speeds: Vec<f64> = (0..=(V_MAX as usize / 2)).map(|k| 2.0 * k as f64).collect();
    let pitches: Vec<f64> = (-6..=6).map(|k| 15.0 * k as f64).collect();
    let mut lines: Vec<[[f32; 2]; 2]> = speeds
        .iter()
        .map(|&v| [chart_xy(v, -FRAC_PI_2_F), chart_xy(v, FRAC_PI_2_F)])
        .collect();
    lines.extend(
        pitches
            .iter()
            .map(|&p| [[0.0, -p as f32], [x_end, -p as f32]]),
    );
    rec.log_static(
        format!("{CORRIDOR_GRID}/lines"),
        &LineStrips2D::new(lines)
            .with_colors([grey])
            .with_radii([-0.5_f32])
            .with_draw_order(0.0),
    )?;
    rec.log_static(
        format!("{CORRIDOR_GRID}/airspeed"),
        &Points2D::new(speeds.iter().map(|&v| {
            let [x, _] = chart_xy(v, 0.0);
            [x, 96.0]
        }))
        .with_labels(speeds.iter().map(|v| format!("{v:.0} m/s")))
        .with_show_labels(true)
        .with_radii([-0.5_f32])
        .with_colors([grey]),
    )?;
    rec.log_static(
        format!("{CORRIDOR_GRID}/pitch"),
        &Points2D::new(pitches.iter().map(|&p| [-6.0_f32, -p as f32]))
            .with_labels(pitches.iter().map(|p| format!("{p:+.0}°")))
            .with_show_labels(true)
            .with_radii([-0.5_f32])
            .with_colors([grey]),
    )?;
    Ok(())
}

/// The path of the (back-)transition being flown.
#[derive(Default)]
pub(super) struct Flown {
    /// Manoeuvres flown so far (the entity index of the next one).
    count: usize,
    /// The one being flown: its start time and points.
    current: Option<(f64, Vec<[f32; 2]>, Vec<Color>)>,
    /// Time of its last point.
    last_t: f64,
}

impl RerunSink {
    /// Adds the sample to the flown path while a (back-)transition flies.
    pub(super) fn log_flown(&mut self, s: &Sample) -> Result<()> {
        let flying = matches!(s.mode, Mode::Transition | Mode::BackTransition);
        if !flying {
            if self.flown.current.take().is_some() {
                self.flown.count += 1;
            }
            return Ok(());
        }
        let p = chart_xy(s.airspeed, s.euler.pitch);
        if self.flown.current.is_none() {
            self.flown.current = Some((s.t, Vec::new(), Vec::new()));
        }
        let (t0, pts, colors) = self.flown.current.as_mut().expect("set above");
        let t0 = *t0;
        let moved = pts.last().is_none_or(|q: &[f32; 2]| {
            (q[0] - p[0]).hypot(q[1] - p[1]) >= FLOWN_STEP || s.t - self.flown.last_t >= FLOWN_DT
        });
        if !moved {
            return Ok(());
        }
        self.flown.last_t = s.t;
        pts.push(p);
        colors.push(time_color(s.t - t0));
        let strips: Vec<[[f32; 2]; 2]> = pts.windows(2).map(|w| [w[0], w[1]]).collect();
        let strip_colors = colors[1..].to_vec();
        let head = [p];
        let name = if s.mode == Mode::Transition {
            "transition"
        } else {
            "back-transition"
        };
        let label = format!("{name} +{:.1} s", s.t - t0);
        let path = format!("{CORRIDOR_FLOWN}/{}", self.flown.count);
        self.each(s.t, |rec| {
            rec.log(
                path.as_str(),
                &LineStrips2D::new(strips.clone())
                    .with_colors(strip_colors.clone())
                    .with_radii([-2.0_f32])
                    .with_draw_order(30.0),
            )?;
            rec.log(
                format!("{path}/head"),
                &Points2D::new(head)
                    .with_labels([label.as_str()])
                    .with_show_labels(true)
                    .with_colors([rgb(255, 255, 255)])
                    .with_radii([-4.0_f32])
                    .with_draw_order(31.0),
            )?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chart_puts_nose_up_up_and_speed_right() {
        let [x, y] = chart_xy(10.0, 5f64.to_radians());
        assert!((x - 75.0).abs() < 1e-4 && (y + 5.0).abs() < 1e-4, "{x} {y}");
    }

    #[test]
    fn the_trim_line_joins_neighbouring_trims_of_a_branch() {
        let cols = vskye_core::trim::corridor(
            &Airframe::default(),
            &[12.0, 13.0, 14.0],
            1f64.to_radians(),
            f64::INFINITY,
        );
        let segs = trim_segments(&cols);
        assert!(segs.len() >= 2, "{segs:?}");
        for [a, b] in segs {
            assert!((b[0] - a[0] - X_PER_M_S as f32).abs() < 1e-3);
            assert!((b[1] - a[1]).abs() < 15.0);
        }
    }
}
