//! The report's per-phase flight envelope (peak α, peak load factor,
//! stall margin) on the paper mission.

mod common;

use vskye_core::mission::PhaseKind;

#[test]
fn the_paper_mission_reports_its_envelope_per_phase() {
    let mission = common::mission_file("paper.toml");
    let af = mission.airframe.clone();
    let common::flight::Flight { samples, report } = common::flight::fly(mission);
    let fw = report
        .phases
        .iter()
        .find(|p| p.kind == PhaseKind::FixedWing)
        .expect("a fixed-wing phase");
    // Recompute the fixed-wing phase's figures from the samples it covers.
    let inside: Vec<_> = samples
        .iter()
        .filter(|s| s.t >= fw.start_s - 1e-9 && s.t < fw.end_s - 1e-9)
        .collect();
    let peak_n = inside.iter().map(|s| s.load_factor).fold(0.0, f64::max);
    assert!((fw.envelope.peak_load_factor - peak_n).abs() < 1e-12);
    let margin = fw
        .envelope
        .min_stall_margin_m_s
        .expect("wing-borne samples");
    let v_s = af.stall_speed_m_s();
    // Cruise at 15 m/s with 90° turns: well clear of the stall, but the
    // turns' load factor eats into the 5.5 m/s margin of level flight.
    assert!(margin > 2.0 && margin < 15.0 - v_s, "{margin}");
    assert!(fw.envelope.peak_alpha_deg > 0.0 && fw.envelope.peak_alpha_deg < af.alpha_stall_deg);
    assert!(peak_n > 1.0 && peak_n < 2.0, "{peak_n}");
    // Hover phases fly no sample on the wing.
    for p in report
        .phases
        .iter()
        .filter(|p| matches!(p.kind, PhaseKind::Takeoff | PhaseKind::Vtol))
    {
        assert_eq!(p.envelope.min_stall_margin_m_s, None, "{}", p.name);
        assert!(p.envelope.peak_load_factor >= 1.0 - 1e-3);
    }
    assert!(report.summary().contains("stall margin ≥"));
}
