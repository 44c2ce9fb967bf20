//! Flying on sensors in the recording: the estimated pose as a second,
//! translucent aircraft with its axes (`world/estimate`), GNSS fixes as
//! points where and when they were measured (`world/sensors/gnss`), and the
//! true-vs-estimated and raw-sensor plots (`plots/estimate/*`,
//! `plots/sensors/*`, defined in `plots::PLOTS`), with the autopilot's
//! wind estimate and the rangefinder's reading while it has them. Nothing
//! is logged with sensors off.

use super::*;

/// Estimated-pose entity paths.
pub(super) const ESTIMATE: &str = "world/estimate";
pub(super) const ESTIMATE_MODEL: &str = "world/estimate/model";
pub(super) const ESTIMATE_AXES: &str = "world/estimate/axes";
pub(super) const GNSS: &str = "world/sensors/gnss";

/// The true-vs-estimated plots (`plots/estimate/*`, tab "estimate vs truth").
pub(super) const ESTIMATE_PLOTS: [usize; 8] = [
    ix::EST_ATT_V,
    ix::EST_ATT_E,
    ix::EST_ATT_ERR,
    ix::EST_ALT,
    ix::EST_POS,
    ix::EST_AIRSPEED,
    ix::EST_ALPHA,
    ix::EST_WIND,
];
/// The raw sensors and the bias estimate (tab "sensors").
pub(super) const SENSOR_PLOTS: [usize; 4] =
    [ix::SENS_GYRO, ix::SENS_ACCEL, ix::EST_BIAS, ix::RANGE];
/// Plots of readings the autopilot may not have (an estimate not yet
/// formed, a rangefinder out of range or not fitted): no row at all while
/// there is none, so a flight without them logs nothing, and a break in
/// the line where they stop.
const WHEN_GIVEN: [usize; 2] = [ix::EST_WIND, ix::RANGE];

/// Below this cosine of the angle between x_B and straight down, the
/// rangefinder's axis sees no ground: its true distance is not plotted.
const RANGE_MIN_COS_DOWN: f64 = 0.05;

/// GNSS fixes per point batch: each batch entity holds its fixes so far,
/// logged again at every fix (at its time of validity), so the 3D view
/// shows every fix up to the time cursor without re-sending the flight.
const GNSS_BATCH: usize = 50;

/// The estimated aircraft: the V-Skye model, translucent, and its axes.
pub(super) fn log_static_estimate(rec: &RecordingStream) -> Result<()> {
    rec.log_static(
        ESTIMATE_MODEL,
        &Asset3D::from_file_contents(model::VSKYE_GLB.to_vec(), Some(rerun::MediaType::glb()))
            .with_albedo_factor(Color::from_unmultiplied_rgba(120, 230, 255, 70).0),
    )?;
    rec.log_static(
        ESTIMATE_AXES,
        &Arrows3D::from_vectors([[0.5_f32, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]])
            .with_colors([rgb(230, 70, 70), rgb(70, 210, 90), rgb(80, 130, 255)])
            .with_labels(["x̂_B", "ŷ_B", "ẑ_B"])
            .with_radii([0.006_f32]),
    )?;
    Ok(())
}

/// The estimate's pose rows and the GNSS fixes of one flush.
#[derive(Default)]
pub(super) struct SensedRows {
    t: Vec<f64>,
    pos: Vec<[f32; 3]>,
    quat: Vec<Quaternion>,
    /// Fixes not yet sent: (time of validity, position).
    gnss_new: Vec<(f64, [f32; 3])>,
    /// The batch being filled, and its index.
    gnss: Vec<[f32; 3]>,
    gnss_batch: usize,
}

impl SensedRows {
    pub(super) fn push(&mut self, s: &Sample) {
        let Some(e) = s.sensed.as_deref().filter(|e| e.valid) else {
            return;
        };
        self.t.push(s.t);
        self.pos.push(f3(&e.p_ned));
        let q = e.q.quaternion();
        self.quat.push(Quaternion::from_xyzw([
            q.i as f32, q.j as f32, q.k as f32, q.w as f32,
        ]));
        if let (Some(p), Some(t)) = (e.gnss_p_ned, e.gnss_t_meas_s) {
            self.gnss_new.push((t.max(0.0), f3(&p)));
        }
    }

    pub(super) fn send(&mut self, rec: &RecordingStream, prefix: &str) -> Result<()> {
        if !self.t.is_empty() {
            rec.send_columns(
                format!("{prefix}{ESTIMATE}"),
                [TimeColumn::new_duration_secs(TIMELINE, self.t.drain(..))],
                Transform3D::update_fields()
                    .with_many_translation(self.pos.drain(..))
                    .with_many_quaternion(self.quat.drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        for (t, p) in self.gnss_new.drain(..) {
            if self.gnss.len() >= GNSS_BATCH {
                self.gnss.clear();
                self.gnss_batch += 1;
            }
            self.gnss.push(p);
            rec.set_duration_secs(TIMELINE, t);
            rec.log(
                format!("{prefix}{GNSS}/{}", self.gnss_batch),
                &Points3D::new(self.gnss.iter().copied())
                    .with_radii([0.15_f32])
                    .with_colors([rgb(255, 220, 60)]),
            )?;
        }
        Ok(())
    }
}

/// The estimate and raw-sensor plot rows of a sample (nothing with
/// sensors off: zero-length rows). Missing values (a sensor with no
/// reading this period) are NaN so every series keeps its index.
pub(super) fn push_sensed_plots(bufs: &mut [ScalarBuf], angles: &mut Angles, s: &Sample) {
    use ix::*;
    let Some(e) = s.sensed.as_deref().filter(|e| e.valid) else {
        for i in ESTIMATE_PLOTS.into_iter().chain(SENSOR_PLOTS) {
            if WHEN_GIVEN.contains(&i) {
                bufs[i].push_absent();
            } else {
                bufs[i].push(&[]);
            }
        }
        return;
    };
    let deg = f64::to_degrees;
    let nan = f64::NAN;
    // True then estimated angles, in degrees.
    let pair = |t: [f64; 3], e: [f64; 3]| [t[0], t[1], t[2], e[0], e[1], e[2]].map(deg);
    let vertical = |v: vskye_core::frames::VerticalEuler| [v.theta_v, v.psi_v, v.phi_v];
    let euler = |a: vskye_core::frames::Euler| [a.roll, a.pitch, a.yaw];
    // The heading and the yaw unwrapped, their estimates on the same branch.
    let on_branch = |mut v: [f64; 6], unwrap: &mut Unwrap| {
        v[2] = unwrap.next(v[2]);
        v[5] = angles::same_branch(v[2], v[5]);
        v
    };
    let att_v = pair(
        vertical(s.vertical),
        vertical(vskye_core::frames::vertical_from_quat(&e.q)),
    );
    // The φ_v plot beside it is the VTOL heading's (same gate, same branch).
    let mut heading = angles.heading;
    bufs[EST_ATT_V].push(&on_branch(att_v, &mut heading));
    let att_e = pair(
        euler(s.euler),
        euler(vskye_core::frames::euler_from_quat(&e.q)),
    );
    bufs[EST_ATT_E].push(&on_branch(att_e, &mut angles.est_yaw));
    bufs[EST_ATT_ERR].push(&[deg(e.q.angle_to(&s.state.attitude()))]);
    bufs[EST_ALT].push(&[
        -s.state.p_ned.z,
        -e.p_ned.z,
        e.baro_altitude_m.unwrap_or(nan),
    ]);
    let g = e.gnss_p_ned;
    bufs[EST_POS].push(&[
        s.state.p_ned.x,
        s.state.p_ned.y,
        e.p_ned.x,
        e.p_ned.y,
        g.map_or(nan, |p| p.x),
        g.map_or(nan, |p| p.y),
    ]);
    bufs[EST_AIRSPEED].push(&[
        s.airspeed,
        e.airspeed_m_s,
        e.pitot_airspeed_m_s.unwrap_or(nan),
        if e.airspeed_valid { 1.0 } else { 0.0 },
    ]);
    bufs[EST_ALPHA].push(&[deg(s.alpha), deg(e.alpha_rad)]);
    let gy = e
        .gyro_rad_s
        .map_or([nan; 3], |w| [deg(w.x), deg(w.y), deg(w.z)]);
    bufs[SENS_GYRO].push(&gy);
    let ac = e.accel_m_s2.map_or([nan; 3], |f| [f.x, f.y, f.z]);
    bufs[SENS_ACCEL].push(&ac);
    let b = e.gyro_bias_body;
    bufs[EST_BIAS].push(&[deg(b.x), deg(b.y), deg(b.z)]);
    match e.wind_ned_est {
        Some(w) => {
            let t = s.wind.total_ned();
            bufs[EST_WIND].push(&[t.x, t.y, t.z, w.x, w.y, w.z]);
        }
        None => bufs[EST_WIND].push_absent(),
    }
    match e.range_m {
        Some(r) => bufs[RANGE].push(&[true_range_m(s), r]),
        None => bufs[RANGE].push_absent(),
    }
}

/// The true distance from the CG to the ground (z = 0) along +x_B, the
/// axis a downward rangefinder looks along in the nose-down hover (the
/// rotors' thrust axis at zero tilt); NaN when that axis does not point
/// at the ground.
pub(super) fn true_range_m(s: &Sample) -> f64 {
    let x_down = (s.state.attitude() * nalgebra::Vector3::x()).z;
    if x_down > RANGE_MIN_COS_DOWN {
        -s.state.p_ned.z / x_down
    } else {
        f64::NAN
    }
}
