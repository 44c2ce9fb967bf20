//! The default layout (blueprint), written with the blueprint archetypes.

use super::*;

pub(super) struct Node {
    pub(super) path: String,
    pub(super) id: [u8; 16],
}

pub(super) fn uuid_str(b: &[u8; 16]) -> String {
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{}-{}-{}-{}-{}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

pub(super) struct Bp {
    pub(super) rec: RecordingStream,
    pub(super) seed: u64,
    /// Time axis of the plots.
    pub(super) time_range: rerun::datatypes::TimeRange,
}

impl Bp {
    pub(super) fn id(&mut self, name: &str) -> [u8; 16] {
        // Deterministic per layout, distinct per node (FNV-1a).
        let mut out = [0u8; 16];
        for half in 0..2u64 {
            let mut h: u64 = 0xcbf29ce484222325 ^ self.seed.wrapping_mul(31).wrapping_add(half);
            for b in name.bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x100000001b3);
            }
            out[half as usize * 8..half as usize * 8 + 8].copy_from_slice(&h.to_be_bytes());
        }
        self.seed += 1;
        out[6] = (out[6] & 0x0f) | 0x40;
        out[8] = (out[8] & 0x3f) | 0x80;
        out
    }

    pub(super) fn view(
        &mut self,
        class: &str,
        name: &str,
        origin: &str,
        contents: &[&str],
    ) -> Result<Node> {
        let id = self.id(name);
        let path = format!("view/{}", uuid_str(&id));
        self.rec.log(
            format!("{path}/ViewContents"),
            &bpa::ViewContents::new(
                contents
                    .iter()
                    .map(|q| bpc::QueryExpression(q.to_string().into())),
            ),
        )?;
        self.rec.log(
            path.as_str(),
            &bpa::ViewBlueprint::new(bpc::ViewClass(class.to_string().into()))
                .with_display_name(rerun::components::Name(name.to_string().into()))
                .with_space_origin(origin),
        )?;
        Ok(Node { path, id })
    }

    /// The layout's root: `left` and `right` side by side at `shares`,
    /// the viewport on it with no automatic views, and the blueprint
    /// written (`what` names the layout in an error).
    pub(super) fn root(
        &mut self,
        left: &Node,
        right: &Node,
        shares: [f32; 2],
        what: &str,
    ) -> Result<()> {
        let root = self.container(
            bpc::ContainerKind::Horizontal,
            "root",
            &[left, right],
            &shares,
            None,
        )?;
        self.rec.log(
            "viewport",
            &bpa::ViewportBlueprint::new()
                .with_root_container(bpc::RootContainer(root.id.into()))
                .with_auto_layout(false)
                .with_auto_views(false),
        )?;
        self.rec.flush_blocking().map_err(|source| Error::Finish {
            what: what.into(),
            source,
        })?;
        Ok(())
    }

    pub(super) fn prop(&self, node: &Node, name: &str, arch: &dyn AsComponents) -> Result<()> {
        self.rec.log(format!("{}/{name}", node.path), arch)?;
        Ok(())
    }

    pub(super) fn behave(
        &self,
        view: &Node,
        entity: &str,
        behavior: bpa::EntityBehavior,
    ) -> Result<()> {
        self.rec.log(
            format!(
                "{}/ViewContents/overrides/{}/visualizers",
                view.path,
                entity.trim_start_matches('/')
            ),
            &behavior,
        )?;
        Ok(())
    }

    pub(super) fn hide(&self, view: &Node, entity: &str) -> Result<()> {
        self.behave(
            view,
            entity,
            bpa::EntityBehavior::new().with_visible(rerun::components::Visible(false.into())),
        )
    }

    pub(super) fn container(
        &mut self,
        kind: bpc::ContainerKind,
        name: &str,
        children: &[&Node],
        shares: &[f32],
        active: Option<&Node>,
    ) -> Result<Node> {
        let id = self.id(name);
        let path = format!("container/{}", uuid_str(&id));
        let mut arch = bpa::ContainerBlueprint::new(kind)
            .with_display_name(rerun::components::Name(name.to_string().into()))
            .with_contents(
                children
                    .iter()
                    .map(|c| bpc::IncludedContent(c.path.clone().into())),
            );
        match kind {
            bpc::ContainerKind::Horizontal => {
                arch = arch.with_col_shares(shares.iter().map(|s| bpc::ColumnShare((*s).into())))
            }
            bpc::ContainerKind::Vertical => {
                arch = arch.with_row_shares(shares.iter().map(|s| bpc::RowShare((*s).into())))
            }
            bpc::ContainerKind::Grid => {
                arch = arch.with_grid_columns(bpc::GridColumns(2u32.into()));
            }
            _ => {}
        }
        if let Some(a) = active {
            arch = arch.with_active_tab(bpc::ActiveTab(a.path.as_str().into()));
        }
        self.rec.log(path.as_str(), &arch)?;
        Ok(Node { path, id })
    }

    pub(super) fn plot(&mut self, i: usize) -> Result<Node> {
        let d = &PLOTS[i];
        let v = self.view("TimeSeries", d.title, d.path, &["$origin"])?;
        self.prop(
            &v,
            "PlotLegend",
            &bpa::PlotLegend::new().with_corner(bpc::Corner2D::RightTop),
        )?;
        self.prop(
            &v,
            "TimeAxis",
            &bpa::TimeAxis::new().with_view_range(bpc::TimeRange(self.time_range)),
        )?;
        Ok(v)
    }

    pub(super) fn plots(&mut self, group: &str, items: &[usize]) -> Result<Node> {
        let nodes = items
            .iter()
            .map(|&i| self.plot(i))
            .collect::<Result<Vec<_>>>()?;
        let refs: Vec<&Node> = nodes.iter().collect();
        self.container(bpc::ContainerKind::Grid, group, &refs, &[], None)
    }
}

/// Builds the default layout as blueprint messages; `window`: plots show
/// that many seconds before the cursor instead of the whole flight.
pub(super) fn blueprint(m: &Mission, window: Option<f64>) -> Result<Layout> {
    let store = format!("{}-blueprint", new_recording_id());
    let (rec, storage) = RecordingStreamBuilder::new(APP_ID)
        .recording_id(store.clone())
        .blueprint()
        .memory()?;
    rec.set_time_sequence("blueprint", 0);
    use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary};
    let time_range = match window {
        Some(w) => TimeRange {
            start: TimeRangeBoundary::CursorRelative(TimeInt((-w * 1e9) as i64)),
            end: TimeRangeBoundary::CursorRelative(TimeInt(0)),
        },
        None => TimeRange::EVERYTHING,
    };
    let mut bp = Bp {
        rec,
        seed: 0,
        time_range,
    };

    let left = left_column(&mut bp, m)?;
    let (right, follow) = right_column(&mut bp, m, store)?;
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.rec.log(
            panel,
            &bpa::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed),
        )?;
    }
    bp.rec.log(
        "time_panel",
        // Follow the latest data: live, the view keeps up with the flight; a
        // file opens at its end, with the whole flight in view (press Home then
        // play to replay it).
        &bpa::TimePanelBlueprint::new()
            .with_state(bpc::PanelState::Collapsed)
            .with_timeline(TIMELINE)
            .with_play_state(bpc::PlayState::Following),
    )?;
    bp.root(&left, &right, [0.52, 0.48], "building the layout")?;
    Ok(Layout {
        msgs: storage.take(),
        follow,
    })
}

/// The layout's messages, and how live viewers' tabs follow the flight.
pub(super) struct Layout {
    pub(super) msgs: Vec<LogMsg>,
    pub(super) follow: Follow,
}

/// The two 3D views (the mission from above, the chase view following the
/// aircraft), the mode and phase lanes, and the tabs of the event log, the
/// mission and the report.
fn left_column(bp: &mut Bp, m: &Mission) -> Result<Node> {
    let overview = overview_view(bp, m)?;
    let chase = chase_view(bp, m)?;
    let views = bp.container(
        bpc::ContainerKind::Horizontal,
        "3D",
        &[&overview, &chase],
        &[1.0, 1.0],
        None,
    )?;
    let events = bp.view("TextLog", "events", "/events", &["$origin"])?;
    let modes = bp.view(
        "StateTimeline",
        "flight mode and phase",
        "/modes",
        &["$origin/**"],
    )?;
    // (The state timeline fits its time axis to the data when first shown;
    // live, double-click it to fit again.)
    let mission_doc = bp.view("TextDocument", "mission", "/mission", &["$origin"])?;
    let report_doc = bp.view("TextDocument", "report", "/report", &["$origin"])?;
    let logs = bp.container(
        bpc::ContainerKind::Tabs,
        "log",
        &[&events, &mission_doc, &report_doc],
        &[],
        Some(&events),
    )?;
    bp.container(
        bpc::ContainerKind::Vertical,
        "left",
        &[&views, &modes, &logs],
        &[0.62, 0.14, 0.24],
        None,
    )
}

/// The loop tabs (VTOL, fixed wing, aerodynamics, corridor, and with
/// sensors the estimate and the raw sensors) over the actuators.
fn right_column(bp: &mut Bp, m: &Mission, store: String) -> Result<(Node, Follow)> {
    use ix::*;
    let vtol = bp.plots("VTOL loops", &[POS_NE, ALT, VZ, ATT_V, HEADING, RATE_P])?;
    let fw = bp.plots("fixed-wing loops", &[ROLL_PITCH, YAW, AIRSPEED, ALT])?;
    let aero = bp.plots("aerodynamics", &[ALPHA, AIRSPEED, FORCES, WIND])?;
    let sensing = if m.sensors.enabled {
        Some((
            bp.plots("estimate vs truth", &sensed::ESTIMATE_PLOTS)?,
            bp.plots("sensors", &sensed::SENSOR_PLOTS)?,
        ))
    } else {
        None
    };
    let corridor = corridor_view(bp)?;
    let spectra = spectra_tab(bp, m)?;
    let open_tab = if flies_fixed_wing(m) { &fw } else { &vtol };
    let mut tabs = vec![&vtol, &fw, &aero, &corridor, &spectra];
    if let Some((est, raw)) = &sensing {
        tabs.extend([est, raw]);
    }
    let loops = bp.container(
        bpc::ContainerKind::Tabs,
        "loops",
        &tabs,
        &[],
        Some(open_tab),
    )?;
    let act_nodes = [THROTTLE, TILT, THRUST]
        .iter()
        .map(|&i| bp.plot(i))
        .collect::<Result<Vec<_>>>()?;
    let act_refs: Vec<&Node> = act_nodes.iter().collect();
    let actuators = bp.container(
        bpc::ContainerKind::Horizontal,
        "actuators",
        &act_refs,
        &[1.0, 1.0, 1.0],
        None,
    )?;
    let follow = Follow::new(store, &loops, &vtol, &fw, &corridor);
    let right = bp.container(
        bpc::ContainerKind::Vertical,
        "right",
        &[&loops, &actuators],
        &[0.72, 0.28],
        None,
    )?;
    Ok((right, follow))
}

/// The 3D world with the whole mission in view: the eye frames the
/// planned path from the south-west, above (a 4 km circuit fits).
fn overview_view(bp: &mut Bp, m: &Mission) -> Result<Node> {
    let v = bp.view(
        "3D",
        "3D — NED world (trajectory colour = flight mode)",
        "/world",
        &["/world/**"],
    )?;
    let path = plan(m).path;
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &path {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c: [f32; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let r = (0..3).map(|k| hi[k] - lo[k]).fold(0.0_f32, f32::max) * 0.6 + 8.0;
    bp.prop(
        &v,
        "EyeControls3D",
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_position([c[0] - r, c[1] - 0.8 * r, c[2] - 0.7 * r])
            .with_look_target(c)
            .with_eye_up([0.0_f32, 0.0, -1.0]),
    )?;
    bp.prop(
        &v,
        "LineGrid3D",
        &bpa::LineGrid3D::new()
            .with_spacing(10.0_f32)
            .with_color(Color::from_unmultiplied_rgba(200, 210, 200, 60)),
    )?;
    bp.hide(&v, paths::BODY_AXES)?;
    Ok(v)
}

/// The chase view: the eye follows the aircraft, tracking the centre of
/// [`paths::CAMERA_TARGET`] (invisible points around the CG) from behind
/// the start, south-west and above; drag to orbit around it.
pub(super) fn chase_view(bp: &mut Bp, m: &Mission) -> Result<Node> {
    let v = bp.view(
        "3D",
        "chase — the eye follows the aircraft",
        "/world",
        &["/world/**"],
    )?;
    let p0 = m.initial.state.p_ned;
    let target = [p0.x as f32, p0.y as f32, p0.z as f32];
    bp.prop(
        &v,
        "EyeControls3D",
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_position([target[0] - 3.5, target[1] - 3.0, target[2] - 1.8])
            .with_look_target(target)
            .with_eye_up([0.0_f32, 0.0, -1.0])
            .with_tracking_entity(rerun::components::EntityPath(paths::CAMERA_TARGET.into())),
    )?;
    bp.prop(
        &v,
        "LineGrid3D",
        &bpa::LineGrid3D::new()
            .with_spacing(10.0_f32)
            .with_color(Color::from_unmultiplied_rgba(200, 210, 200, 60)),
    )?;
    bp.hide(&v, paths::BODY_AXES)?;
    bp.behave(
        &v,
        paths::CAMERA_TARGET,
        bpa::EntityBehavior::new().with_interactive(rerun::components::Interactive(false.into())),
    )?;
    Ok(v)
}

/// Whether the mission flies a fixed-wing phase: its circuit is then most
/// of the flight (a transition lasts seconds), so the layout opens on the
/// fixed-wing loops; otherwise on the VTOL loops.
pub(super) fn flies_fixed_wing(m: &Mission) -> bool {
    m.phases
        .iter()
        .any(|p| matches!(p.phase, Phase::FixedWing { .. }))
}

/// The spectra: a tab per phase, a bar-chart view per signal group.
fn spectra_tab(bp: &mut Bp, m: &Mission) -> Result<Node> {
    let mut phases = Vec::new();
    for (i, ph) in m.phases.iter().enumerate() {
        let views = spectra::GROUPS
            .iter()
            .map(|g| {
                let origin = format!("/{}", spectra::group_path(i, g.name));
                bp.view("BarChart", g.title, &origin, &["$origin/**"])
            })
            .collect::<Result<Vec<_>>>()?;
        let refs: Vec<&Node> = views.iter().collect();
        phases.push(bp.container(
            bpc::ContainerKind::Vertical,
            &format!("{i}: {}", ph.name),
            &refs,
            &[1.0, 1.0, 1.0],
            None,
        )?);
    }
    let refs: Vec<&Node> = phases.iter().collect();
    bp.container(
        bpc::ContainerKind::Tabs,
        "spectra",
        &refs,
        &[],
        refs.first().copied(),
    )
}

/// The transition corridor: a 2D view framed on the chart.
fn corridor_view(bp: &mut Bp) -> Result<Node> {
    let v = bp.view(
        "2D",
        "transition corridor — pitch (°) vs airspeed (m/s)",
        &format!("/{CORRIDOR_ROOT}"),
        &["$origin/**"],
    )?;
    let [x1, _] = chart_xy(24.0, 0.0);
    bp.prop(
        &v,
        "VisualBounds2D",
        &bpa::VisualBounds2D::new(rerun::datatypes::Range2D {
            x_range: [-14.0, x1 as f64 + 6.0].into(),
            y_range: [-95.0, 100.0].into(),
        }),
    )?;
    Ok(v)
}

pub(super) fn send_blueprint(rec: &RecordingStream, msgs: &[LogMsg]) {
    let Some(first) = msgs.first() else { return };
    let cmd = BlueprintActivationCommand {
        blueprint_id: first.store_id().clone(),
        make_active: true,
        make_default: true,
    };
    rec.send_blueprint(msgs.to_vec(), cmd);
}
