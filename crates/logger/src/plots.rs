//! Colours, the plot layout, and the per-destination column buffers that
//! collect samples into `send_columns` chunks.

use super::*;

pub(super) fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color::from_rgb(r, g, b)
}

/// Colour of a flight mode (trajectory, mode lane).
pub fn mode_color(mode: Mode) -> Color {
    #[allow(unreachable_patterns)]
    match mode {
        Mode::Ground => rgb(150, 150, 150),
        Mode::Takeoff => rgb(255, 205, 50),
        Mode::Vtol => rgb(70, 165, 255),
        Mode::Transition => rgb(255, 130, 40),
        Mode::FixedWing => rgb(60, 215, 100),
        Mode::BackTransition => rgb(225, 90, 225),
        Mode::Landing => rgb(175, 140, 255),
        Mode::OpenLoop => rgb(235, 235, 235),
        Mode::Crashed => rgb(255, 40, 40),
        // Modes added later get a colour from a fixed palette.
        other => {
            const PALETTE: [(u8, u8, u8); 4] = [
                (0, 200, 200),
                (200, 200, 0),
                (200, 100, 100),
                (100, 200, 150),
            ];
            let i = Mode::ALL.iter().position(|m| *m == other).unwrap_or(0) % PALETTE.len();
            rgb(PALETTE[i].0, PALETTE[i].1, PALETTE[i].2)
        }
    }
}

pub(super) const MEAS: (u8, u8, u8) = (80, 170, 255);
pub(super) const REF: (u8, u8, u8) = (255, 165, 60);
pub(super) const RIGHT: (u8, u8, u8) = (60, 205, 95);
pub(super) const LEFT: (u8, u8, u8) = (245, 85, 85);
pub(super) const RIGHT_ACT: (u8, u8, u8) = (150, 235, 170);
pub(super) const LEFT_ACT: (u8, u8, u8) = (250, 170, 170);

/// Thrust toward the tail (δ < 0, VTOL sense: the rotors pull).
pub(super) const PULL: (u8, u8, u8) = (255, 150, 30);
/// Thrust toward the nose (δ > 0, fixed-wing sense: the rotors push).
pub(super) const PUSH: (u8, u8, u8) = (40, 200, 255);

/// One plot: an entity of `Scalars` whose instances are the series.
pub(super) struct PlotDef {
    pub(super) path: &'static str,
    pub(super) title: &'static str,
    pub(super) series: &'static [(&'static str, (u8, u8, u8))],
    /// Series shown by default (others hidden, toggle them in the legend).
    pub(super) hidden_from: usize,
}

pub(super) const fn p(
    path: &'static str,
    title: &'static str,
    series: &'static [(&'static str, (u8, u8, u8))],
) -> PlotDef {
    PlotDef {
        path,
        title,
        series,
        hidden_from: usize::MAX,
    }
}

pub(super) mod ix {
    pub const POS_NE: usize = 0;
    pub const ALT: usize = 1;
    pub const VZ: usize = 2;
    pub const ATT_V: usize = 3;
    pub const HEADING: usize = 4;
    pub const RATE_P: usize = 5;
    pub const ROLL_PITCH: usize = 6;
    pub const YAW: usize = 7;
    pub const AIRSPEED: usize = 8;
    pub const THROTTLE: usize = 9;
    pub const TILT: usize = 10;
    pub const THRUST: usize = 11;
    pub const ALPHA: usize = 12;
    pub const FORCES: usize = 13;
    pub const EST_ATT_V: usize = 14;
    pub const EST_ATT_E: usize = 15;
    pub const EST_ATT_ERR: usize = 16;
    pub const EST_ALT: usize = 17;
    pub const EST_POS: usize = 18;
    pub const EST_AIRSPEED: usize = 19;
    pub const SENS_GYRO: usize = 20;
    pub const SENS_ACCEL: usize = 21;
    pub const EST_BIAS: usize = 22;
    pub const WIND: usize = 23;
}

/// True / estimated / raw colours of the sensor plots.
const TRUE_C: (u8, u8, u8) = (235, 235, 235);
const EST_C: (u8, u8, u8) = (120, 230, 255);
const RAW_C: (u8, u8, u8) = (255, 220, 60);
const AX_X: (u8, u8, u8) = (230, 70, 70);
const AX_Y: (u8, u8, u8) = (70, 210, 90);
const AX_Z: (u8, u8, u8) = (80, 130, 255);

pub(super) const X_C: (u8, u8, u8) = (80, 170, 255);
pub(super) const Y_C: (u8, u8, u8) = (120, 225, 120);
pub(super) const X_REF: (u8, u8, u8) = (255, 165, 60);
pub(super) const Y_REF: (u8, u8, u8) = (240, 110, 200);

/// Measured series come first and references after, so that a row without
/// references (no controller) keeps every series at its instance index.
pub(super) const PLOTS: &[PlotDef] = &[
    p(
        "plots/vtol/position",
        "x north, y east (m)",
        &[
            ("x (m)", X_C),
            ("y (m)", Y_C),
            ("x ref (m)", X_REF),
            ("y ref (m)", Y_REF),
        ],
    ),
    p(
        "plots/vtol/altitude",
        "altitude h = −z (m)",
        &[("h (m)", MEAS), ("h ref (m)", REF)],
    ),
    p(
        "plots/vtol/vz",
        "vertical speed v_z, down + (m/s)",
        &[("v_z (m/s)", MEAS), ("v_z ref (m/s)", REF)],
    ),
    p(
        "plots/vtol/attitude",
        "vertical Euler θ_v, ψ_v (deg)",
        &[
            ("θ_v (deg)", X_C),
            ("ψ_v (deg)", Y_C),
            ("θ_v ref (deg)", X_REF),
            ("ψ_v ref (deg)", Y_REF),
        ],
    ),
    p(
        "plots/vtol/heading",
        "heading φ_v (deg)",
        &[("φ_v (deg)", MEAS), ("φ_v ref (deg)", REF)],
    ),
    p(
        "plots/vtol/rate_p",
        "heading rate p (deg/s)",
        &[("p (deg/s)", MEAS), ("p ref (deg/s)", REF)],
    ),
    p(
        "plots/fixed_wing/roll_pitch",
        "3-2-1 Euler: roll φ, pitch θ (deg)",
        &[
            ("roll (deg)", X_C),
            ("pitch (deg)", Y_C),
            ("roll ref (deg)", X_REF),
            ("pitch ref (deg)", Y_REF),
        ],
    ),
    p(
        "plots/fixed_wing/yaw",
        "3-2-1 Euler: yaw ψ (deg)",
        &[("yaw (deg)", MEAS), ("yaw ref (deg)", REF)],
    ),
    p(
        "plots/airspeed",
        "airspeed V (m/s)",
        &[("V (m/s)", MEAS), ("V ref (m/s)", REF)],
    ),
    // Commanded; the throttle reached shows in the thrust plot (T = k_T δ).
    p(
        "plots/actuators/throttle",
        "throttle δ commanded (−1…1; < 0: thrust to the tail)",
        &[("δ_R", RIGHT), ("δ_L", LEFT)],
    ),
    PlotDef {
        path: "plots/actuators/tilt",
        title: "tilt λ (deg)",
        series: &[
            ("λ_R (deg)", RIGHT),
            ("λ_L (deg)", LEFT),
            ("λ_R actual (deg)", RIGHT_ACT),
            ("λ_L actual (deg)", LEFT_ACT),
        ],
        hidden_from: 2,
    },
    p(
        "plots/actuators/thrust",
        "thrust along the rotor axis (N)",
        &[("T_R (N)", RIGHT), ("T_L (N)", LEFT)],
    ),
    p(
        "plots/aero/alpha_beta",
        "angle of attack α, sideslip β (deg)",
        &[("α (deg)", MEAS), ("β (deg)", (190, 130, 255))],
    ),
    p(
        "plots/aero/forces",
        "lift L, drag D (N)",
        &[("L (N)", MEAS), ("D (N)", (255, 110, 80))],
    ),
    // Flying on sensors (rows are empty with sensors off): true, then
    // estimated (`^`), then raw sensor values.
    p(
        "plots/estimate/attitude_vertical",
        "vertical Euler θ_v, ψ_v, φ_v: true vs estimated (deg)",
        &[
            ("θ_v (deg)", X_C),
            ("ψ_v (deg)", Y_C),
            ("φ_v (deg)", TRUE_C),
            ("θ_v^ (deg)", X_REF),
            ("ψ_v^ (deg)", Y_REF),
            ("φ_v^ (deg)", EST_C),
        ],
    ),
    p(
        "plots/estimate/attitude_euler",
        "3-2-1 Euler roll, pitch, yaw: true vs estimated (deg)",
        &[
            ("roll (deg)", X_C),
            ("pitch (deg)", Y_C),
            ("yaw (deg)", TRUE_C),
            ("roll^ (deg)", X_REF),
            ("pitch^ (deg)", Y_REF),
            ("yaw^ (deg)", EST_C),
        ],
    ),
    p(
        "plots/estimate/attitude_error",
        "attitude error: angle between estimated and true attitude (deg)",
        &[("error (deg)", EST_C)],
    ),
    p(
        "plots/estimate/altitude",
        "altitude: true, estimated, barometer (m)",
        &[("h (m)", TRUE_C), ("h^ (m)", EST_C), ("h baro (m)", RAW_C)],
    ),
    p(
        "plots/estimate/position",
        "x north, y east: true, estimated, GNSS fix (m)",
        &[
            ("x (m)", X_C),
            ("y (m)", Y_C),
            ("x^ (m)", X_REF),
            ("y^ (m)", Y_REF),
            ("x GNSS (m)", RAW_C),
            ("y GNSS (m)", (200, 160, 40)),
        ],
    ),
    PlotDef {
        path: "plots/estimate/airspeed",
        title: "airspeed: true, estimated, pitot (m/s); pitot valid (1)",
        series: &[
            ("V (m/s)", TRUE_C),
            ("V^ (m/s)", EST_C),
            ("V pitot (m/s)", RAW_C),
            ("valid", (150, 150, 150)),
        ],
        hidden_from: 3,
    },
    p(
        "plots/sensors/gyro",
        "gyro, mean of the period, body (deg/s)",
        &[
            ("x (deg/s)", AX_X),
            ("y (deg/s)", AX_Y),
            ("z (deg/s)", AX_Z),
        ],
    ),
    p(
        "plots/sensors/accel",
        "accelerometer, mean of the period, body (m/s²)",
        &[("x (m/s²)", AX_X), ("y (m/s²)", AX_Y), ("z (m/s²)", AX_Z)],
    ),
    p(
        "plots/estimate/gyro_bias",
        "gyro bias estimate, body (deg/s)",
        &[
            ("x (deg/s)", AX_X),
            ("y (deg/s)", AX_Y),
            ("z (deg/s)", AX_Z),
        ],
    ),
    // The total first; its mean / turbulence / gust parts hidden (legend).
    PlotDef {
        path: "plots/aero/wind",
        title: "air velocity at the aircraft, NED (m/s)",
        series: &[
            ("wind N (m/s)", X_C),
            ("wind E (m/s)", Y_C),
            ("wind D (m/s)", (190, 130, 255)),
            ("mean N (m/s)", (40, 90, 150)),
            ("mean E (m/s)", (60, 130, 60)),
            ("mean D (m/s)", (110, 80, 150)),
            ("turbulence N (m/s)", (150, 200, 255)),
            ("turbulence E (m/s)", (180, 240, 180)),
            ("turbulence D (m/s)", (220, 190, 255)),
            ("gust N (m/s)", (255, 165, 60)),
            ("gust E (m/s)", (240, 110, 200)),
            ("gust D (m/s)", (255, 220, 90)),
        ],
        hidden_from: 3,
    },
];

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
    pub(super) fn clear(&mut self) {
        self.t.clear();
        self.values.clear();
        self.lengths.clear();
    }
}

pub(super) fn push_plots(bufs: &mut [ScalarBuf], s: &Sample) {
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
    bufs[ix::HEADING].push2(deg(s.vertical.phi_v), r.heading.map(deg));
    bufs[ix::RATE_P].push2(deg(st.w_body.x), r.rate_p.map(deg));
    bufs[ix::ROLL_PITCH].push4(
        deg(s.euler.roll),
        deg(s.euler.pitch),
        r.roll.map(deg),
        r.pitch.map(deg),
    );
    bufs[ix::YAW].push2(deg(s.euler.yaw), r.yaw.map(deg));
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
    super::sensed::push_sensed_plots(bufs, s);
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
    pub(super) gates: Vec<Gate>,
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
        push_plots(&mut self.plots, s);
        self.sensed.push(s);
        for (buf, gate) in self.plots.iter_mut().zip(&self.gates) {
            gate_row(buf, s.t, *gate, s.flying);
        }
    }

    /// Sends the buffered rows as columns and empties the buffers.
    pub(super) fn send(&mut self, rec: &RecordingStream) -> Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let time = || TimeColumn::new_duration_secs(TIMELINE, self.t.iter().copied());
        rec.send_columns(
            paths::WIND,
            [time()],
            Arrows3D::update_fields()
                .with_origins(self.pos.iter().copied())
                .with_vectors(self.wind_vec.drain(..))
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            paths::AIRCRAFT,
            [time()],
            Transform3D::update_fields()
                .with_many_translation(self.pos.drain(..))
                .with_many_quaternion(self.quat.drain(..))
                .columns_of_unit_batches()?,
        )?;
        for (i, path) in [paths::ROTOR_R, paths::ROTOR_L].into_iter().enumerate() {
            rec.send_columns(
                path,
                [time()],
                Transform3D::update_fields()
                    .with_many_quaternion(self.rotor_q[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
            rec.send_columns(
                format!("{path}/thrust"),
                [time()],
                Arrows3D::update_fields()
                    .with_vectors(self.thrust_vec[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        if !self.setpoint_t.is_empty() {
            rec.send_columns(
                paths::SETPOINT,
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
                def.path,
                [TimeColumn::new_duration_secs(TIMELINE, buf.t.drain(..))],
                Scalars::new(buf.values.drain(..)).columns(std::mem::take(&mut buf.lengths))?,
            )?;
            buf.clear();
        }
        self.sensed.send(rec)?;
        self.t.clear();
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
