//! The static scene: the mission's planned path and markers, the 3D models
//! and the mission text, logged once at the start.

use super::*;

/// The geometry of the 3D model (assets/make_model.py), body axes (FRD), m.
pub(super) mod model {
    pub const VSKYE_GLB: &[u8] = include_bytes!("../../../assets/vskye.glb");
    pub const ROTOR_GLB: &[u8] = include_bytes!("../../../assets/rotor.glb");
    /// Propeller plane in rotor axes (behind the hub).
    pub const PROP_X: f32 = -0.045;
    /// Propeller radius: 8 in diameter.
    pub const PROP_R: f32 = 0.1016;
}

/// Waypoints (position, label, acceptance radius) and the planned path.
pub(super) struct Plan {
    pub(super) points: Vec<([f32; 3], String, f32)>,
    pub(super) path: Vec<[f32; 3]>,
}

pub(super) fn plan(m: &Mission) -> Plan {
    let mut cur = m.initial.state.p_ned;
    let mut plan = Plan {
        points: Vec::new(),
        path: vec![f3(&cur)],
    };
    let add = |plan: &mut Plan, p: nalgebra::Vector3<f64>, label: String, radius: f64| {
        plan.points.push((f3(&p), label, radius as f32));
        plan.path.push(f3(&p));
    };
    for (pi, ph) in m.phases.iter().enumerate() {
        match &ph.phase {
            Phase::Takeoff { altitude_m, .. } => {
                cur = nalgebra::Vector3::new(cur.x, cur.y, -altitude_m);
                add(
                    &mut plan,
                    cur,
                    format!("{pi}: take-off to {altitude_m} m"),
                    0.0,
                );
            }
            Phase::Setpoints { steps, .. } => {
                for st in steps {
                    let mut changed = false;
                    if let Some(p) = st.position_ned {
                        cur = nalgebra::Vector3::from(p);
                        changed = true;
                    }
                    if let Some(a) = st.altitude_m {
                        cur.z = -a;
                        changed = true;
                    }
                    if changed {
                        add(&mut plan, cur, format!("{pi}: t+{} s", st.t_s), 0.0);
                    }
                }
            }
            Phase::Vtol { waypoints, .. } | Phase::FixedWing { waypoints, .. } => {
                for (i, w) in waypoints.iter().enumerate() {
                    cur = w.p_ned;
                    add(
                        &mut plan,
                        cur,
                        format!("wp {pi}.{i}"),
                        w.acceptance_radius_m,
                    );
                }
            }
            Phase::Transition {
                toward_ned: Some(t),
                ..
            } => {
                cur = *t;
                add(&mut plan, cur, format!("{pi}: transition toward"), 0.0);
            }
            Phase::Transition { .. } | Phase::BackTransition => {}
            Phase::Land { .. } => {
                cur = nalgebra::Vector3::new(cur.x, cur.y, 0.0);
                add(&mut plan, cur, format!("{pi}: land"), 0.0);
            }
        }
    }
    plan
}

pub(super) fn circle(center: [f32; 3], r: f32, n: usize) -> Vec<[f32; 3]> {
    (0..=n)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / n as f32;
            [center[0] + r * a.cos(), center[1] + r * a.sin(), center[2]]
        })
        .collect()
}

pub(super) fn mission_markdown(m: &Mission) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Mission `{}`\n\n{}\n", m.name, m.description.trim());
    let _ = writeln!(s, "- source: `{}`", m.source);
    let _ = writeln!(s, "- gains: {}", m.gains.set.name());
    let p = m.initial.state.p_ned;
    let _ = writeln!(
        s,
        "- start: ({:.1}, {:.1}, {:.1}) m NED{}",
        p.x,
        p.y,
        p.z,
        if m.initial.on_ground {
            ", on the ground"
        } else {
            ""
        }
    );
    if let Some(d) = m.duration_s {
        let _ = writeln!(s, "- duration cap: {d} s");
    }
    let _ = writeln!(s, "- air: {}", m.wind.describe());
    let _ = writeln!(s, "\n## Phases\n");
    for (i, ph) in m.phases.iter().enumerate() {
        let _ = writeln!(s, "{i}. **{}** ({})", ph.name, ph.kind.name());
    }
    let _ = writeln!(
        s,
        "\n## Reading the 3D view\n\n- world: NED (x north, y east, z down), ground at z = 0\n\
         - trajectory colour = flight mode (see the mode lane)\n\
         - thrust arrows: {} m per N; orange = thrust toward the tail (δ < 0, VTOL), cyan = toward the nose (δ > 0)\n\
         - wind arrow (sky blue, from the CG): the air's velocity, {} m per m/s, pointing where the air moves\n\
         - magenta point: the position setpoint; white points: waypoints\n\
         - body axes: `world/aircraft/body_axes` (hidden; show it in the blueprint panel)",
        THRUST_M_PER_N,
        WIND_M_PER_M_S
    );
    s
}

/// Everything that does not change during the flight, once per stream.
pub(super) fn log_static_scene(rec: &RecordingStream, m: &Mission) -> Result<()> {
    log_ground(rec, m)?;
    log_plan(rec, m)?;
    log_aircraft(rec, m)?;
    log_lanes(rec, m)?;
    log_plot_styles(rec)?;
    rec.log_static(
        paths::MISSION,
        &TextDocument::from_markdown(mission_markdown(m)),
    )?;
    Ok(())
}

/// The NED world, the ground and the take-off pad with its north/east arrows.
fn log_ground(rec: &RecordingStream, m: &Mission) -> Result<()> {
    rec.log_static(paths::WORLD, &ViewCoordinates::FRD())?;

    // The ground: a large plane just below z = 0 (the grid of the 3D view is at z = 0).
    let g = 2000.0_f32;
    rec.log_static(
        paths::GROUND,
        &Mesh3D::new([[-g, -g, 0.02], [g, -g, 0.02], [g, g, 0.02], [-g, g, 0.02]])
            .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
            .with_vertex_normals([[0.0, 0.0, -1.0]; 4])
            .with_albedo_factor(rgb(58, 74, 52).0),
    )?;
    let p0 = m.initial.state.p_ned;
    let pad = [p0.x as f32, p0.y as f32, -0.01];
    rec.log_static(
        format!("{}/pad", paths::TAKEOFF),
        &LineStrips3D::new([circle(pad, 1.0, 48), circle(pad, 0.6, 48)])
            .with_colors([rgb(255, 255, 255)])
            .with_radii([0.012_f32]),
    )?;
    rec.log_static(
        paths::TAKEOFF,
        &Points3D::new([pad])
            .with_radii([0.08_f32])
            .with_colors([rgb(255, 255, 255)])
            .with_labels(["take-off"]),
    )?;
    rec.log_static(
        format!("{}/north_east", paths::TAKEOFF),
        &Arrows3D::from_vectors([[3.0_f32, 0.0, 0.0], [0.0, 3.0, 0.0]])
            .with_origins([pad, pad])
            .with_colors([rgb(230, 80, 80), rgb(80, 200, 90)])
            .with_labels(["N", "E"])
            .with_radii([0.04_f32]),
    )?;
    Ok(())
}

/// The mission plan (waypoints, acceptance rings, planned path) and the
/// styles of the setpoint and the altitude line.
fn log_plan(rec: &RecordingStream, m: &Mission) -> Result<()> {
    let plan = plan(m);
    if !plan.points.is_empty() {
        rec.log_static(
            paths::WAYPOINTS,
            &Points3D::new(plan.points.iter().map(|p| p.0))
                .with_radii([0.12_f32])
                .with_colors([rgb(245, 245, 245)])
                .with_labels(plan.points.iter().map(|p| p.1.clone())),
        )?;
        // Acceptance radii as horizontal rings at the waypoints' altitude
        // (spheres of 30 m in fixed wing would hide the aircraft).
        let rings: Vec<_> = plan
            .points
            .iter()
            .filter(|p| p.2 > 0.0)
            .map(|p| circle(p.0, p.2, 64))
            .collect();
        if !rings.is_empty() {
            rec.log_static(
                paths::ACCEPTANCE,
                &LineStrips3D::new(rings)
                    .with_colors([Color::from_unmultiplied_rgba(245, 245, 245, 120)])
                    .with_radii([0.012_f32]),
            )?;
        }
        // World-size radii: in screen points, Rerun sizes long lines by their
        // distance to the camera as a whole, and a path of kilometres near the
        // aircraft would be drawn metres wide.
        rec.log_static(
            paths::PLANNED_PATH,
            &LineStrips3D::new([plan.path.clone()])
                .with_colors([Color::from_unmultiplied_rgba(255, 255, 255, 110)])
                .with_radii([0.012_f32]),
        )?;
    }
    rec.log_static(
        paths::ALTITUDE_LINE,
        &LineStrips3D::update_fields()
            .with_colors([Color::from_unmultiplied_rgba(255, 255, 255, 70)])
            .with_radii([0.01_f32]),
    )?;
    rec.log_static(
        paths::SETPOINT,
        &Points3D::update_fields()
            .with_radii([0.1_f32])
            .with_colors([rgb(255, 60, 220)])
            .with_labels(["setpoint"])
            .with_show_labels(false),
    )?;
    Ok(())
}

/// The aircraft: the camera target, its model, body axes, the rotor
/// frames with their discs and thrust arrows, and the wind arrow.
fn log_aircraft(rec: &RecordingStream, m: &Mission) -> Result<()> {
    let c = 1.9_f32;
    rec.log_static(
        paths::CAMERA_TARGET,
        &Points3D::new([[-c, -c, -c], [c, c, c]])
            .with_radii([0.0_f32])
            .with_colors([Color::from_unmultiplied_rgba(0, 0, 0, 0)]),
    )?;
    rec.log_static(
        paths::MODEL,
        &Asset3D::from_file_contents(model::VSKYE_GLB.to_vec(), Some(rerun::MediaType::glb())),
    )?;
    rec.log_static(
        paths::BODY_AXES,
        &Arrows3D::from_vectors([[0.6_f32, 0.0, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.6]])
            .with_colors([rgb(230, 70, 70), rgb(70, 210, 90), rgb(80, 130, 255)])
            .with_labels(["x_B nose", "y_B right", "z_B belly"])
            .with_radii([0.008_f32]),
    )?;
    let (hub_r, hub_l) = vskye_core::rotors::rotor_positions_body(&m.airframe);
    // The propeller disc: a fan of triangles around its centre, and its rim.
    let disc_n = 40;
    let rim: Vec<[f32; 3]> = (0..=disc_n)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / disc_n as f32;
            [
                model::PROP_X,
                model::PROP_R * a.cos(),
                model::PROP_R * a.sin(),
            ]
        })
        .collect();
    let disc_v: Vec<[f32; 3]> = std::iter::once([model::PROP_X, 0.0, 0.0])
        .chain(rim[..disc_n].iter().copied())
        .collect();
    let disc_i: Vec<[u32; 3]> = (0..disc_n as u32)
        .map(|k| [0, 1 + k, 1 + (k + 1) % disc_n as u32])
        .collect();
    for (hub_path, path, hub, label) in [
        (paths::HUB_R, paths::ROTOR_R, hub_r, "R"),
        (paths::HUB_L, paths::ROTOR_L, hub_l, "L"),
    ] {
        // The hub is a static translation; its child, the rotor frame, turns with the tilt.
        rec.log_static(hub_path, &Transform3D::from_translation(f3(&hub)))?;
        rec.log_static(
            format!("{path}/model"),
            &Asset3D::from_file_contents(model::ROTOR_GLB.to_vec(), Some(rerun::MediaType::glb())),
        )?;
        rec.log_static(
            format!("{path}/disc"),
            &Mesh3D::new(disc_v.clone())
                .with_triangle_indices(disc_i.clone())
                .with_albedo_factor(Color::from_unmultiplied_rgba(200, 200, 210, 60).0),
        )?;
        rec.log_static(
            format!("{path}/disc_rim"),
            &LineStrips3D::new([rim.clone()])
                .with_colors([rgb(220, 220, 230)])
                .with_radii([-1.0_f32]),
        )?;
        rec.log_static(
            format!("{path}/thrust"),
            &Arrows3D::update_fields()
                .with_origins([[model::PROP_X, 0.0, 0.0]])
                .with_radii([0.012_f32])
                .with_labels([format!("T_{label}")])
                .with_show_labels(false),
        )?;
    }

    rec.log_static(
        paths::WIND,
        &Arrows3D::update_fields()
            .with_colors([rgb(135, 206, 250)])
            .with_radii([0.015_f32])
            .with_labels(["wind"])
            .with_show_labels(false),
    )?;
    Ok(())
}

/// The mode lane (every mode, in the trajectory colours) and the phase
/// lane (the mission's phases, in a palette).
fn log_lanes(rec: &RecordingStream, m: &Mission) -> Result<()> {
    // Mode lane: every mode, with the trajectory colours (generic over Mode::ALL).
    rec.log_static(
        paths::MODE,
        &StateConfiguration::new()
            .with_values(Mode::ALL.iter().map(|m| m.name()))
            .with_labels(Mode::ALL.iter().map(|m| m.name()))
            .with_colors(Mode::ALL.iter().map(|m| mode_color(*m))),
    )?;
    // Phase lane: the mission's phases, in a palette.
    const PHASE_COLORS: [(u8, u8, u8); 6] = [
        (150, 110, 210),
        (90, 160, 170),
        (200, 140, 90),
        (110, 170, 110),
        (190, 100, 140),
        (130, 140, 200),
    ];
    rec.log_static(
        paths::PHASE,
        &StateConfiguration::new()
            .with_values(m.phases.iter().map(|p| p.name.clone()))
            .with_labels(
                m.phases
                    .iter()
                    .enumerate()
                    .map(|(i, p)| format!("{i}: {}", p.name)),
            )
            .with_colors((0..m.phases.len()).map(|i| {
                let c = PHASE_COLORS[i % PHASE_COLORS.len()];
                rgb(c.0, c.1, c.2)
            })),
    )?;
    Ok(())
}

/// The names, colours and default visibility of every plot's series.
fn log_plot_styles(rec: &RecordingStream) -> Result<()> {
    for def in PLOTS {
        rec.log_static(
            def.path,
            &SeriesLines::new()
                .with_names(def.series.iter().map(|s| s.0))
                .with_colors(def.series.iter().map(|s| rgb(s.1 .0, s.1 .1, s.1 .2)))
                .with_widths(def.series.iter().map(|_| 1.5_f32))
                .with_visible_series(
                    def.series
                        .iter()
                        .enumerate()
                        .map(|(i, _)| i < def.hidden_from),
                ),
        )?;
    }
    Ok(())
}
