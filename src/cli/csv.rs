//! The per-control-step CSV (`--csv`): SI units, radians, NED, quaternion
//! scalar first rotating body vectors into NED.
//!
//! Every field is a number, a fixed mode word or fault kinds joined by `+`, so no quoting is needed and
//! a plain buffered writer is enough (no CSV crate).

use std::io::{self, Write};
use vskye_core::telemetry::Sample;

/// Column names, in order.
pub const COLUMNS: &[&str] = &[
    "t",
    "x",
    "y",
    "z",
    "u",
    "v",
    "w",
    "q0",
    "q1",
    "q2",
    "q3",
    "p",
    "q",
    "r",
    "roll",
    "pitch",
    "yaw",
    "phi_v",
    "theta_v",
    "psi_v",
    "airspeed",
    "alpha",
    "beta",
    "delta_r",
    "delta_l",
    "lambda_r",
    "lambda_l",
    "delta_r_actual",
    "delta_l_actual",
    "lambda_r_actual",
    "lambda_l_actual",
    "x_ref",
    "y_ref",
    "z_ref",
    "vz_ref",
    "heading_ref",
    "theta_v_ref",
    "psi_v_ref",
    "roll_ref",
    "pitch_ref",
    "yaw_ref",
    "airspeed_ref",
    "lift",
    "drag",
    "load_factor",
    "wind_n",
    "wind_e",
    "wind_d",
    "mode",
    "phase",
    "q0_est",
    "q1_est",
    "q2_est",
    "q3_est",
    "x_est",
    "y_est",
    "z_est",
    "airspeed_est",
    "alpha_est",
    "vz_est",
    "airspeed_valid",
    "gyro_bias_x",
    "gyro_bias_y",
    "gyro_bias_z",
    "accel_bias_n",
    "accel_bias_e",
    "accel_bias_d",
    "faults",
    "range_m",
    "wind_n_est",
    "wind_e_est",
    "wind_d_est",
];

/// Empty estimate columns (sensors off, or not yet aligned).
const NO_ESTIMATE: &str = ",,,,,,,,,,,,,,,,";

/// The estimate columns of a sample (with their leading commas).
fn estimate_columns(s: &Sample) -> String {
    match &s.sensed {
        Some(e) if e.valid => format!(
            ",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            e.q.w,
            e.q.i,
            e.q.j,
            e.q.k,
            e.p_ned.x,
            e.p_ned.y,
            e.p_ned.z,
            e.airspeed_m_s,
            e.alpha_rad,
            e.v_ned.z,
            u8::from(e.airspeed_valid),
            e.gyro_bias_body.x,
            e.gyro_bias_body.y,
            e.gyro_bias_body.z,
            e.accel_bias_ned.x,
            e.accel_bias_ned.y,
            e.accel_bias_ned.z,
        ),
        _ => format!(",{NO_ESTIMATE}"),
    }
}

/// The wind estimate's columns (empty without one: sensors off, the
/// wind laws off, or before the first estimate).
fn wind_estimate_columns(s: &Sample) -> String {
    match s.sensed.as_ref().and_then(|e| e.wind_ned_est) {
        Some(w) => format!("{},{},{}", w.x, w.y, w.z),
        None => ",,".to_string(),
    }
}

pub struct CsvWriter<W: Write> {
    out: W,
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

impl<W: Write> CsvWriter<W> {
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{}", COLUMNS.join(","))?;
        Ok(Self { out })
    }

    pub fn write(&mut self, s: &Sample) -> io::Result<()> {
        let st = &s.state;
        let r = &s.refs;
        let w = s.wind.total_ned();
        writeln!(
            self.out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}{},{},{},{}",
            s.t,
            st.p_ned.x, st.p_ned.y, st.p_ned.z,
            st.v_body.x, st.v_body.y, st.v_body.z,
            st.q.w, st.q.i, st.q.j, st.q.k,
            st.w_body.x, st.w_body.y, st.w_body.z,
            s.euler.roll, s.euler.pitch, s.euler.yaw,
            s.vertical.phi_v, s.vertical.theta_v, s.vertical.psi_v,
            s.airspeed, s.alpha, s.beta,
            s.cmd.delta_r, s.cmd.delta_l, s.cmd.lambda_r, s.cmd.lambda_l,
            s.actual.delta_r, s.actual.delta_l, s.actual.lambda_r, s.actual.lambda_l,
            r.p_ned.x, r.p_ned.y, r.p_ned.z,
            opt(r.vz), opt(r.heading), opt(r.theta_v), opt(r.psi_v),
            opt(r.roll), opt(r.pitch), opt(r.yaw), opt(r.airspeed),
            s.lift_n, s.drag_n, s.load_factor,
            w.x, w.y, w.z,
            s.mode.name(), s.phase,
            estimate_columns(s),
            s.faults,
            opt(s.sensed.as_ref().and_then(|e| e.range_m)),
            wind_estimate_columns(s),
        )
    }

    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}
