//! The per-destination column buffers: each sample becomes a row of every
//! plot and pose column, sent with `send_columns` in chunks.

use super::*;

/// Below this ground speed (m/s) the course is not plotted.
const COURSE_MIN_SPEED: f64 = 1.0;

/// Whether a controller is flying (references exist).
pub(super) fn controlled(s: &Sample) -> bool {
    let r = &s.refs;
    r.vz.is_some()
        || r.heading.is_some()
        || r.theta_v.is_some()
        || r.roll.is_some()
        || r.pitch.is_some()
        || r.airspeed.is_some()
}

#[derive(Default)]
pub(super) struct ScalarBuf {
    /// Times of the rows: a plot gated by flight mode skips rows.
    pub(super) t: Vec<f64>,
    pub(super) values: Vec<f64>,
    pub(super) lengths: Vec<usize>,
    /// Whether the last row was logged (its gate open).
    pub(super) open: Option<bool>,
    /// The row just pushed has no value to show ([`Self::push_absent`]).
    pub(super) absent: bool,
}

impl ScalarBuf {
    pub(super) fn push(&mut self, v: &[f64]) {
        // Plots need no more than single precision; the zeroed low bits
        // make the file compress better (the CSV keeps full precision).
        self.values.extend(v.iter().map(|x| *x as f32 as f64));
        self.lengths.push(v.len());
    }
    /// Measured value and, when it exists, its reference.
    pub(super) fn push2(&mut self, meas: f64, reference: Option<f64>) {
        match reference {
            Some(r) => self.push(&[meas, r]),
            None => self.push(&[meas]),
        }
    }
    /// Two measured values and their references (NaN for a missing one).
    pub(super) fn push4(&mut self, a: f64, b: f64, ra: Option<f64>, rb: Option<f64>) {
        match (ra, rb) {
            (None, None) => self.push(&[a, b]),
            (Some(ra), None) => self.push(&[a, b, ra]),
            (ra, Some(rb)) => self.push(&[a, b, ra.unwrap_or(f64::NAN), rb]),
        }
    }
    /// No reading this sample: no row (see `modes::gate_row`).
    pub(super) fn push_absent(&mut self) {
        self.lengths.push(0);
        self.absent = true;
    }
    pub(super) fn clear(&mut self) {
        self.t.clear();
        self.values.clear();
        self.lengths.clear();
    }
}

pub(super) fn push_plots(bufs: &mut [ScalarBuf], angles: &mut Angles, s: &Sample) {
    let deg = f64::to_degrees;
    let r = &s.refs;
    let pos = r.p_ned;
    let ctl = controlled(s).then_some(());
    // The x/y loops are the VTOL cascade's.
    let vtol = (s.flying == vskye_core::telemetry::Flying::Vtol).then_some(());
    let st = &s.state;
    bufs[ix::POS_NE].push4(
        st.p_ned.x,
        st.p_ned.y,
        vtol.map(|_| pos.x),
        vtol.map(|_| pos.y),
    );
    bufs[ix::ALT].push2(-st.p_ned.z, ctl.map(|_| -pos.z));
    bufs[ix::VZ].push2(s.v_ned.z, r.vz);
    bufs[ix::ATT_V].push4(
        deg(s.vertical.theta_v),
        deg(s.vertical.psi_v),
        r.theta_v.map(deg),
        r.psi_v.map(deg),
    );
    if !Gate::RotorBorne.open(s.flying) {
        angles.heading.reset();
    }
    let heading = angles.heading.next(deg(s.vertical.phi_v));
    bufs[ix::HEADING].push2(
        heading,
        r.heading.map(|h| angles::same_branch(heading, deg(h))),
    );
    bufs[ix::RATE_P].push2(deg(st.w_body.x), r.rate_p.map(deg));
    bufs[ix::ROLL_PITCH].push4(
        deg(s.euler.roll),
        deg(s.euler.pitch),
        r.roll.map(deg),
        r.pitch.map(deg),
    );
    if !Gate::WingBorne.open(s.flying) {
        angles.yaw.reset();
    }
    let yaw = angles.yaw.next(deg(s.euler.yaw));
    let on_yaw = |a: f64| angles::same_branch(yaw, deg(a));
    // The course over the ground, where there is one to speak of.
    let course = if s.v_ned.xy().norm() > COURSE_MIN_SPEED {
        on_yaw(s.v_ned.y.atan2(s.v_ned.x))
    } else {
        f64::NAN
    };
    bufs[ix::YAW].push4(yaw, course, r.yaw.map(on_yaw), r.bearing.map(on_yaw));
    bufs[ix::AIRSPEED].push2(s.airspeed, r.airspeed);
    bufs[ix::THROTTLE].push(&[s.cmd.delta_r, s.cmd.delta_l]);
    bufs[ix::TILT].push(&[
        deg(s.cmd.lambda_r),
        deg(s.cmd.lambda_l),
        deg(s.actual.lambda_r),
        deg(s.actual.lambda_l),
    ]);
    bufs[ix::THRUST].push(&s.thrust_axial_n);
    bufs[ix::ALPHA].push(&[deg(s.alpha), deg(s.beta)]);
    bufs[ix::FORCES].push(&[s.lift_n, s.drag_n]);
    super::sensed::push_sensed_plots(bufs, angles, s);
    let w = &s.wind;
    let total = w.total_ned();
    let mut air = [0.0; 12];
    for (i, v) in [total, w.mean_ned, w.turbulence_ned, w.gust_ned]
        .iter()
        .enumerate()
    {
        air[3 * i..3 * i + 3].copy_from_slice(v.as_slice());
    }
    bufs[ix::WIND].push(&air);
}

pub(super) fn quat_about_y(angle: f64) -> Quaternion {
    let h = 0.5 * angle;
    Quaternion::from_xyzw([0.0, h.sin() as f32, 0.0, h.cos() as f32])
}

pub(super) fn f3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

#[derive(Default)]
pub(super) struct Rows {
    pub(super) t: Vec<f64>,
    pub(super) pos: Vec<[f32; 3]>,
    pub(super) quat: Vec<Quaternion>,
    pub(super) rotor_q: [Vec<Quaternion>; 2],
    pub(super) thrust_vec: [Vec<[f32; 3]>; 2],
    /// The wind arrow: from the CG, NED.
    pub(super) wind_vec: Vec<[f32; 3]>,
    /// The setpoint only when it moves (the viewer holds the last value).
    pub(super) setpoint_t: Vec<f64>,
    pub(super) setpoint: Vec<[f32; 3]>,
    pub(super) setpoint_len: Vec<usize>,
    pub(super) plots: Vec<ScalarBuf>,
    pub(super) sensed: super::sensed::SensedRows,
    pub(super) faults: FaultMark,
    pub(super) gates: Vec<Gate>,
    pub(super) angles: Angles,
    /// Prefix of every entity path ("" for a single flight).
    pub(super) prefix: String,
}

/// What changes rarely is logged only when it changes.
#[derive(Default)]
pub(super) struct Held {
    pub(super) setpoint: Option<Option<[f32; 3]>>,
    pub(super) pull: [Option<bool>; 2],
}

impl Rows {
    pub(super) fn new() -> Self {
        Self {
            plots: PLOTS.iter().map(|_| ScalarBuf::default()).collect(),
            gates: PLOTS.iter().map(|d| Gate::of(d.path)).collect(),
            ..Default::default()
        }
    }

    pub(super) fn len(&self) -> usize {
        self.t.len()
    }

    pub(super) fn push(&mut self, s: &Sample, setpoint: Option<Option<[f32; 3]>>) {
        self.t.push(s.t);
        self.pos.push(f3(&s.state.p_ned));
        let q = &s.state.q;
        self.quat.push(Quaternion::from_xyzw([
            q.i as f32, q.j as f32, q.k as f32, q.w as f32,
        ]));
        let [tr, tl] = s.thrust_axial_n;
        for (i, (lambda, thrust)) in [(s.actual.lambda_r, tr), (s.actual.lambda_l, tl)]
            .into_iter()
            .enumerate()
        {
            self.rotor_q[i].push(quat_about_y(lambda));
            // The arrow starts at the propeller and shows the thrust on the aircraft.
            self.thrust_vec[i].push([thrust as f32 * THRUST_M_PER_N, 0.0, 0.0]);
        }
        if let Some(sp) = setpoint {
            self.setpoint_t.push(s.t);
            match sp {
                Some(p) => {
                    self.setpoint.push(p);
                    self.setpoint_len.push(1);
                }
                None => self.setpoint_len.push(0),
            }
        }
        self.wind_vec
            .push(f3(&(s.wind.total_ned() * f64::from(WIND_M_PER_M_S))));
        push_plots(&mut self.plots, &mut self.angles, s);
        self.sensed.push(s);
        self.faults.push(s);
        for (buf, gate) in self.plots.iter_mut().zip(&self.gates) {
            gate_row(buf, s.t, *gate, s.flying);
        }
    }

    /// Sends the buffered rows as columns and empties the buffers.
    pub(super) fn send(&mut self, rec: &RecordingStream) -> Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        // Entity paths under `prefix` (a compared flight's `flights/<label>/`).
        let pre = self.prefix.clone();
        let at = |path: &str| format!("{pre}{path}");
        let time = || TimeColumn::new_duration_secs(TIMELINE, self.t.iter().copied());
        rec.send_columns(
            at(paths::WIND),
            [time()],
            Arrows3D::update_fields()
                .with_origins(self.pos.iter().copied())
                .with_vectors(self.wind_vec.drain(..))
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            at(paths::AIRCRAFT),
            [time()],
            Transform3D::update_fields()
                .with_many_translation(self.pos.drain(..))
                .with_many_quaternion(self.quat.drain(..))
                .columns_of_unit_batches()?,
        )?;
        for (i, path) in [paths::ROTOR_R, paths::ROTOR_L].into_iter().enumerate() {
            rec.send_columns(
                at(path),
                [time()],
                Transform3D::update_fields()
                    .with_many_quaternion(self.rotor_q[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
            rec.send_columns(
                at(&format!("{path}/thrust")),
                [time()],
                Arrows3D::update_fields()
                    .with_vectors(self.thrust_vec[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        if !self.setpoint_t.is_empty() {
            rec.send_columns(
                at(paths::SETPOINT),
                [TimeColumn::new_duration_secs(
                    TIMELINE,
                    self.setpoint_t.drain(..),
                )],
                Points3D::update_fields()
                    .with_positions(self.setpoint.drain(..))
                    .columns(std::mem::take(&mut self.setpoint_len))?,
            )?;
        }
        for (def, buf) in PLOTS.iter().zip(self.plots.iter_mut()) {
            if buf.t.is_empty() {
                continue;
            }
            rec.send_columns(
                at(def.path),
                [TimeColumn::new_duration_secs(TIMELINE, buf.t.drain(..))],
                Scalars::new(buf.values.drain(..)).columns(std::mem::take(&mut buf.lengths))?,
            )?;
            buf.clear();
        }
        self.sensed.send(rec, &pre)?;
        self.faults.send(rec, &at(paths::FAULT))?;
        self.t.clear();
        Ok(())
    }
}

/// The injected faults active (`Sample::faults`), marked on the aircraft
/// in 3D while there are any: a red box around the airframe labelled with
/// their kinds. Logged only when the set changes; nothing without faults.
#[derive(Default)]
pub(super) struct FaultMark {
    last: Option<vskye_core::faults::FaultSet>,
    /// Changes not yet sent: (time, the set from then on).
    changes: Vec<(f64, vskye_core::faults::FaultSet)>,
}

impl FaultMark {
    /// Body axes: the 1.2 m wing and the rotors behind it.
    const CENTER: [f32; 3] = [-0.05, 0.0, 0.0];
    const HALF_SIZE: [f32; 3] = [0.4, 0.75, 0.3];

    fn push(&mut self, s: &Sample) {
        let was = self.last.replace(s.faults);
        if was.unwrap_or_default() != s.faults {
            self.changes.push((s.t, s.faults));
        }
    }

    fn send(&mut self, rec: &RecordingStream, path: &str) -> Result<()> {
        for (t, set) in self.changes.drain(..) {
            rec.set_duration_secs(TIMELINE, t);
            if set.is_empty() {
                rec.log(path, &Boxes3D::clear_fields())?;
                continue;
            }
            let names: Vec<&str> = set.kinds().map(|k| k.name()).collect();
            rec.log(
                path,
                &Boxes3D::from_centers_and_half_sizes([Self::CENTER], [Self::HALF_SIZE])
                    .with_colors([rgb(255, 40, 40)])
                    .with_radii([0.015_f32])
                    .with_labels([format!("FAULT: {}", names.join(", "))])
                    .with_show_labels(true),
            )?;
        }
        Ok(())
    }
}

pub(super) struct Dest {
    pub(super) rec: RecordingStream,
    pub(super) rows: Rows,
    pub(super) max_rows: usize,
    pub(super) max_wall: Duration,
    pub(super) last_flush: Instant,
}

impl Dest {
    pub(super) fn new(rec: RecordingStream, max_rows: usize, max_wall: Duration) -> Self {
        Self {
            rec,
            rows: Rows::new(),
            max_rows,
            max_wall,
            last_flush: Instant::now(),
        }
    }
    pub(super) fn flush(&mut self) -> Result<()> {
        self.last_flush = Instant::now();
        self.rows.send(&self.rec)
    }
    pub(super) fn maybe_flush(&mut self) -> Result<()> {
        if self.rows.len() >= self.max_rows
            || (self.rows.len() > 0 && self.last_flush.elapsed() >= self.max_wall)
        {
            self.flush()?;
        }
        Ok(())
    }
}
