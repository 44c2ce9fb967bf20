//! The air of one flight as the simulation steps it: the mission's constant
//! wind (steady air: set once on the plant, today's path bit for bit) or the
//! atmosphere, sampled once per control step and held over its substeps.

use crate::atmosphere::{Atmosphere, WindSample};
use crate::dynamics::Plant;
use crate::mission::Mission;

pub(super) struct Air {
    atmosphere: Option<Atmosphere>,
    /// The constant wind, for samples in steady air.
    steady: WindSample,
}

impl Air {
    pub(super) fn new(mission: &Mission) -> Self {
        Air {
            atmosphere: Atmosphere::from_spec(&mission.wind, mission.seed),
            steady: WindSample {
                mean_ned: mission.wind_ned,
                ..WindSample::default()
            },
        }
    }

    /// The air for the control step from `t_s` to `t_s + ts_s`, at the
    /// plant's state now; in varying air it becomes the plant's wind for
    /// that step (the plant refolds its model when the wind changes).
    pub(super) fn update(&mut self, t_s: f64, ts_s: f64, plant: &mut Plant) -> WindSample {
        match &mut self.atmosphere {
            None => self.steady,
            Some(atm) => {
                let st = &plant.state;
                let v_ned = st.attitude() * st.v_body;
                let s = atm.wind_ned(t_s, ts_s, &st.p_ned, &v_ned);
                plant.wind_ned = s.total_ned();
                s
            }
        }
    }
}
