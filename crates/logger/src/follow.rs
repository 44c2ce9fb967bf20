//! Live, the layout follows the flight: the loops tab in front is the one
//! of the controller flying — the VTOL loops while rotor-borne, the
//! transition corridor through the transitions, the fixed-wing loops in
//! cruise — so a live viewer never opens on plots that stay empty for
//! minutes. A saved file keeps the tab chosen when it was opened (the
//! fixed-wing loops when the mission has a fixed-wing phase).
//!
//! A switch is a small blueprint update: the loops container's active tab,
//! logged to the layout's own blueprint store at the next blueprint time
//! and sent to the live viewers only.

use super::*;

/// The loops container and the tabs that follow the flight mode.
#[derive(Debug, Clone)]
pub(super) struct Follow {
    /// The layout's blueprint store (recording id).
    pub(super) store: String,
    pub(super) loops: String,
    pub(super) vtol: String,
    pub(super) fixed_wing: String,
    pub(super) corridor: String,
    /// The tab last put in front, and the blueprint time of the next update.
    shown: Option<String>,
    seq: i64,
}

impl Follow {
    pub(super) fn new(
        store: String,
        loops: &Node,
        vtol: &Node,
        fw: &Node,
        corridor: &Node,
    ) -> Self {
        Self {
            store,
            loops: loops.path.clone(),
            vtol: vtol.path.clone(),
            fixed_wing: fw.path.clone(),
            corridor: corridor.path.clone(),
            shown: None,
            seq: 1,
        }
    }

    /// The tab for a flight mode (`None`: leave the viewer as it is).
    pub(super) fn tab(&self, mode: Mode) -> Option<&str> {
        match mode {
            Mode::Ground | Mode::Takeoff | Mode::Vtol | Mode::Landing => Some(&self.vtol),
            Mode::Transition | Mode::BackTransition => Some(&self.corridor),
            Mode::FixedWing => Some(&self.fixed_wing),
            _ => None,
        }
    }

    /// The blueprint messages that put `mode`'s tab in front, if it is not.
    pub(super) fn update(&mut self, mode: Mode) -> Result<Option<Vec<LogMsg>>> {
        let Some(tab) = self.tab(mode).map(str::to_owned) else {
            return Ok(None);
        };
        if self.shown.as_deref() == Some(tab.as_str()) {
            return Ok(None);
        }
        let (rec, storage) = RecordingStreamBuilder::new(APP_ID)
            .recording_id(self.store.clone())
            .blueprint()
            .memory()?;
        rec.set_time_sequence("blueprint", self.seq);
        self.seq += 1;
        rec.log(
            self.loops.as_str(),
            &bpa::ContainerBlueprint::update_fields()
                .with_active_tab(bpc::ActiveTab(tab.as_str().into())),
        )?;
        rec.flush_blocking().map_err(|source| Error::Finish {
            what: "switching the live layout's tab".into(),
            source,
        })?;
        self.shown = Some(tab);
        Ok(Some(storage.take()))
    }
}

/// Sends a layout update to a viewer: its blueprint becomes (stays) the
/// active one; the default layout is left as it was.
pub(super) fn send_update(rec: &RecordingStream, msgs: Vec<LogMsg>) {
    let Some(first) = msgs.first() else { return };
    let cmd = BlueprintActivationCommand {
        blueprint_id: first.store_id().clone(),
        make_active: true,
        make_default: false,
    };
    rec.send_blueprint(msgs, cmd);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tab_follows_the_mode_and_updates_only_on_a_change() {
        let m = vskye_core::mission::Mission::from_toml(
            include_str!("../../../missions/paper.toml"),
            "paper.toml",
            None,
        )
        .unwrap();
        let mut f = blueprint(&m, None).unwrap().follow;
        assert_eq!(f.tab(Mode::Takeoff), Some(f.vtol.as_str()));
        assert_eq!(f.tab(Mode::Transition), Some(f.corridor.as_str()));
        assert_eq!(f.tab(Mode::FixedWing), Some(f.fixed_wing.as_str()));
        assert_ne!(f.vtol, f.fixed_wing);
        let first = f.update(Mode::Takeoff).unwrap().expect("the VTOL tab");
        assert!(
            matches!(first.first(), Some(LogMsg::SetStoreInfo(i)) if i.info.store_id.recording_id().as_str() == f.store),
            "the layout's own blueprint store"
        );
        assert!(f.update(Mode::Vtol).unwrap().is_none(), "already in front");
        assert!(f.update(Mode::Transition).unwrap().is_some());
        assert!(f.update(Mode::FixedWing).unwrap().is_some());
    }
}
