//! Each loop's gain, phase and delay margins (`vskye-viz tune --margins`):
//! the gains designed on the design airframe, flown on the same airframe
//! (the design point) and on the corners of a box of dispersions around it
//! (the worst of each margin over them).
//!
//! Each loop is broken at its controller's output with the inner loops
//! closed: `L = C(s) · actuator lag · plant`, the inner loop of a cascade
//! taken delay-free as its closed loop. The designs' sign conventions make
//! every `L` a negative-feedback loop as it stands (`u = C·(r − y)`). The plants are the linear models
//! the designs use, of the *flown* airframe: the hover effectiveness
//! (VTOL; the position loops see −g/s² behind the attitude loop) and the
//! level-flight linearisation at the design airspeed seen through the
//! autopilot's allocation (fixed wing). Actuator lags are first-order
//! (the tilt servos in θ_v, the heading rate, fixed-wing pitch and roll;
//! the motors in ψ_v, vertical speed, yaw and airspeed); the 50 Hz sample
//! and hold is a delay of half a period. The rate limits are not in these
//! linear figures: a campaign flies them.

use super::fixed_wing::{attitude_plants, speed_model, FixedWingGains, FwDesignError};
use super::vtol::{HoverEffectiveness, VtolGains};
use crate::control::margins::{Loop, Margins};
use crate::control::{Allocator, PidGains};
use crate::params::Airframe;

/// One loop's margins at the design point and their worst over the box.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopMargins {
    /// The loop (`vtol.theta_v`, `fixed_wing.pitch`, …).
    pub name: &'static str,
    /// On the design airframe.
    pub nominal: Margins,
    /// The worst of each margin over the box's corners.
    pub worst: Margins,
}

/// The dispersions of the box, each a factor or offset on the design
/// airframe; the corners fly every combination (2⁵ = 32).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DispersionBox {
    /// Mass factor ± (0.1: ±10 %).
    pub mass: f64,
    /// Aerodynamic-centre offset ± (m) from the design airframe's.
    pub x_ac_m: f64,
    /// Inertia factor ± on every axis together.
    pub inertia: f64,
    /// Lift-slope factor ±.
    pub cl_alpha: f64,
    /// Actuator lags (s): servo (low, high), motor (low, high), together.
    pub lags_s: ((f64, f64), (f64, f64)),
}

impl Default for DispersionBox {
    /// The robust campaign's box (campaigns/robust-cycle.toml: on the
    /// built-in airframe, x_AC 0–16 mm).
    fn default() -> Self {
        Self {
            mass: 0.1,
            x_ac_m: 0.008,
            inertia: 0.2,
            cl_alpha: 0.15,
            lags_s: ((0.01, 0.05), (0.02, 0.06)),
        }
    }
}

impl DispersionBox {
    /// The 32 corners around `af`.
    pub fn corners(&self, af: &Airframe) -> Vec<Airframe> {
        (0..32u32)
            .map(|bits| {
                let side = |k: u32| if bits >> k & 1 == 1 { 1.0 } else { -1.0 };
                let hi = |k: u32| bits >> k & 1 == 1;
                let i = 1.0 + side(2) * self.inertia;
                let ((s_lo, s_hi), (m_lo, m_hi)) = self.lags_s;
                Airframe {
                    mass_kg: af.mass_kg * (1.0 + side(0) * self.mass),
                    x_ac_m: af.x_ac_m + side(1) * self.x_ac_m,
                    ixx: af.ixx * i,
                    iyy: af.iyy * i,
                    izz: af.izz * i,
                    cl_alpha_per_rad: af.cl_alpha_per_rad * (1.0 + side(3) * self.cl_alpha),
                    servo_tau_s: if hi(4) { s_hi } else { s_lo },
                    motor_tau_s: if hi(4) { m_hi } else { m_lo },
                    ..af.clone()
                }
            })
            .collect()
    }
}

/// `C(s)` of an ISA PID: Kc(1 + 1/(Ti s) + Td s).
fn pid(g: &PidGains) -> Loop {
    if g.ti > 0.0 {
        Loop::new(vec![g.kc * g.td * g.ti, g.kc * g.ti, g.kc], vec![g.ti, 0.0])
    } else {
        Loop::new(vec![g.kc * g.td, g.kc], vec![1.0])
    }
}

fn lag(tau: f64) -> Loop {
    if tau > 0.0 {
        Loop::new(vec![1.0], vec![tau, 1.0])
    } else {
        Loop::new(vec![1.0], vec![1.0])
    }
}

fn gain_over_s(b: f64, order: usize) -> Loop {
    let mut den = vec![1.0];
    den.resize(order + 1, 0.0);
    Loop::new(vec![b], den)
}

/// The VTOL and fixed-wing loops of gains `vtol`, `fw` (designed on
/// `model`) around airframe `af`, control period `ts` (s).
pub fn loops(
    vtol: &VtolGains,
    fw: &FixedWingGains,
    model: &Airframe,
    af: &Airframe,
    ts: f64,
) -> Result<Vec<(&'static str, Loop)>, FwDesignError> {
    let hold = Loop {
        delay_s: 0.5 * ts,
        ..Loop::new(vec![1.0], vec![1.0])
    };
    let (servo, motor) = (lag(af.servo_tau_s), lag(af.motor_tau_s));
    let e = HoverEffectiveness::of(af);
    let g = af.gravity_m_s2;
    let open = |c: &PidGains, act: &Loop, plant: Loop| pid(c).then(act).then(&plant);
    let theta = open(&vtol.theta_v, &servo, gain_over_s(e.q_dot_u2, 2));
    let psi = open(&vtol.psi_v, &motor, gain_over_s(e.r_dot_u1, 2));
    let rate_p = open(&vtol.rate_p, &servo, gain_over_s(e.p_dot_u3, 1));
    let vz = open(&vtol.vz, &motor, gain_over_s(e.z_ddot_u4, 1));
    let x = pid(&vtol.x).then(&theta.closed()).then(&gain_over_s(-g, 2));
    let y = pid(&vtol.y).then(&psi.closed()).then(&gain_over_s(-g, 2));

    let alloc = Allocator::new(model);
    let v = fw.trim_airspeed_m_s;
    let (trim, lin, [p, r, yw]) = attitude_plants(af, &alloc, v)?;
    let tf = |t: crate::trim::TransferFunction| Loop::new(t.num, t.den);
    let pitch = open(&fw.pitch, &servo, tf(p));
    let roll = open(&fw.roll, &servo, tf(r));
    let yaw = open(&fw.yaw, &motor, tf(yw));
    let (b, a) = speed_model(&trim, &lin);
    let airspeed = open(&fw.airspeed, &motor, Loop::new(vec![b], vec![1.0, a]));
    let altitude = pid(&fw.altitude)
        .then(&pitch.closed())
        .then(&gain_over_s(v, 1));
    let bearing = pid(&fw.bearing)
        .then(&roll.closed())
        .then(&gain_over_s(g / v, 1));
    let named = [
        ("vtol.theta_v", theta),
        ("vtol.psi_v", psi),
        ("vtol.rate_p", rate_p),
        ("vtol.vz", vz),
        ("vtol.x", x),
        ("vtol.y", y),
        ("fixed_wing.pitch", pitch),
        ("fixed_wing.roll", roll),
        ("fixed_wing.yaw", yaw),
        ("fixed_wing.airspeed", airspeed),
        ("fixed_wing.altitude", altitude),
        ("fixed_wing.bearing", bearing),
    ];
    Ok(named.into_iter().map(|(n, l)| (n, l.then(&hold))).collect())
}

/// Every loop's margins on `model` (its gains `vtol`, `fw`) and their worst
/// over `dispersions` around it; a corner without a level trim is skipped
/// (the fixed-wing loops are not defined there).
pub fn margins(
    vtol: &VtolGains,
    fw: &FixedWingGains,
    model: &Airframe,
    dispersions: &DispersionBox,
    ts: f64,
) -> Result<Vec<LoopMargins>, FwDesignError> {
    let nominal = loops(vtol, fw, model, model, ts)?;
    let mut out: Vec<LoopMargins> = nominal
        .iter()
        .map(|(name, l)| {
            let m = l.margins();
            LoopMargins {
                name,
                nominal: m,
                worst: m,
            }
        })
        .collect();
    for af in dispersions.corners(model) {
        let Ok(ls) = loops(vtol, fw, model, &af, ts) else {
            continue;
        };
        for (o, (_, l)) in out.iter_mut().zip(ls) {
            o.worst = o.worst.worst(l.margins());
        }
    }
    Ok(out)
}

/// The table `tune --margins` prints.
pub fn margins_table(rows: &[LoopMargins]) -> String {
    use std::fmt::Write;
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:7.1}")
        } else {
            "      -".to_string()
        }
    };
    let mut s = String::from(
        "loop                  |  design point: GM+ dB  GM- dB  PM deg  wc rad/s  DM ms |  worst over the box: GM+ dB  GM- dB  PM deg  DM ms\n",
    );
    for r in rows {
        let (n, w) = (r.nominal, r.worst);
        let _ = writeln!(
            s,
            "{:21} |               {} {} {}   {}  {} |                     {} {} {}  {}",
            r.name,
            f(n.gain_up_db),
            f(n.gain_down_db),
            f(n.phase_deg),
            f(n.crossover_rad_s.unwrap_or(f64::NAN)),
            f(1e3 * n.delay_s),
            f(w.gain_up_db),
            f(w.gain_down_db),
            f(w.phase_deg),
            f(1e3 * w.delay_s),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nominal_design_has_margins_and_the_box_only_lowers_them() {
        let af = Airframe::default();
        let vtol = VtolGains::tuned(&af);
        let fw = FixedWingGains::tuned(&af).unwrap();
        let rows = margins(&vtol, &fw, &af, &DispersionBox::default(), 0.02).unwrap();
        assert_eq!(rows.len(), 12);
        for r in &rows {
            let (n, w) = (r.nominal, r.worst);
            assert!(n.phase_deg > 20.0 && n.delay_s > 0.0, "{}: {n:?}", r.name);
            assert!(n.gain_up_db > 3.0, "{}: {n:?}", r.name);
            assert!(
                w.phase_deg <= n.phase_deg && w.delay_s <= n.delay_s,
                "{}",
                r.name
            );
        }
        let text = margins_table(&rows);
        assert_eq!(text.lines().count(), 13);
        assert!(text.contains("fixed_wing.pitch"));
    }

    #[test]
    fn the_box_has_32_distinct_corners_around_the_airframe() {
        let af = Airframe::default();
        let c = DispersionBox::default().corners(&af);
        assert_eq!(c.len(), 32);
        assert!(c
            .iter()
            .all(|a| (a.mass_kg / af.mass_kg - 1.0).abs() > 0.099));
        assert!(c.iter().any(|a| a.x_ac_m == 0.016) && c.iter().any(|a| a.x_ac_m == 0.0));
        assert!(c
            .iter()
            .any(|a| a.servo_tau_s == 0.05 && a.motor_tau_s == 0.06));
        for (i, a) in c.iter().enumerate() {
            assert!(c[..i].iter().all(|b| b != a));
        }
    }
}
