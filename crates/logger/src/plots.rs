//! Colours and the plot layout: every plot, its series and their colours.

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
    pub const EST_ALPHA: usize = 24;
    pub const EST_WIND: usize = 25;
    pub const RANGE: usize = 26;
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
        "heading φ_v (deg, unwrapped)",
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
        "3-2-1 Euler yaw ψ, course over the ground χ (deg, unwrapped)",
        &[
            ("yaw (deg)", MEAS),
            ("course (deg)", Y_C),
            ("yaw ref (deg)", REF),
            ("bearing to target (deg)", Y_REF),
        ],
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
    // Flying on sensors: the angle of attack the controllers read (the
    // synthetic α of `estimator::flow` where it is air-relative) against
    // the true one.
    p(
        "plots/estimate/alpha",
        "angle of attack: true vs the controllers' estimate (deg)",
        &[("α (deg)", TRUE_C), ("α^ (deg)", EST_C)],
    ),
    // Only while the autopilot has a wind estimate (`Sensed::wind_ned_est`):
    // the true air velocity per axis, then the estimate's.
    p(
        "plots/estimate/wind",
        "wind, NED: true vs the autopilot's estimate (m/s)",
        &[
            ("wind N (m/s)", AX_X),
            ("wind E (m/s)", AX_Y),
            ("wind D (m/s)", AX_Z),
            ("wind^ N (m/s)", (250, 170, 170)),
            ("wind^ E (m/s)", (170, 235, 180)),
            ("wind^ D (m/s)", (170, 195, 255)),
        ],
    ),
    // Only while the rangefinder reads (`Sensed::range_m`).
    p(
        "plots/sensors/range",
        "rangefinder along x_B: true distance to the ground vs the reading (m)",
        &[("true (m)", TRUE_C), ("range (m)", RAW_C)],
    ),
];
