//! The `spectra` tab: per mission phase, the power spectral density
//! ([`vskye_core::spectra::welch`]) of the body rates and of the actuator
//! commands, so that a limit cycle or noise reaching the servos shows as a
//! peak. Every control step is used (not the decimated log rate): the
//! spectrum reaches the control rate's Nyquist frequency. A phase's spectra
//! are logged when it ends, at its last sample's time, as bar charts
//! `spectra/<phase>/<group>/<signal>` (density against frequency in Hz).

use super::*;
use vskye_core::spectra::welch;

/// Root of the spectra.
pub const SPECTRA: &str = "spectra";
/// Samples per Welch segment: 5.12 s at 50 Hz, bins of 0.2 Hz.
pub const SEGMENT: usize = 256;

/// A group of signals sharing a unit: one bar-chart view.
pub(super) struct Group {
    pub(super) name: &'static str,
    pub(super) title: &'static str,
    /// Signal names (entity path parts) and colours.
    pub(super) signals: &'static [(&'static str, (u8, u8, u8))],
}

/// The groups, in the order of [`Collector::push`]'s values.
pub(super) const GROUPS: [Group; 3] = [
    Group {
        name: "rates",
        title: "body rates p, q, r: PSD ((deg/s)²/Hz) vs Hz",
        signals: &[("p", X_C), ("q", Y_C), ("r", (190, 130, 255))],
    },
    Group {
        name: "throttle",
        title: "throttle δ commanded: PSD (1/Hz) vs Hz",
        signals: &[("delta_r", RIGHT), ("delta_l", LEFT)],
    },
    Group {
        name: "tilt",
        title: "tilt λ commanded: PSD (deg²/Hz) vs Hz",
        signals: &[("lambda_r", RIGHT), ("lambda_l", LEFT)],
    },
];
const SIGNALS: usize = 7;

/// The entity of a group of a phase.
pub(super) fn group_path(phase: usize, group: &str) -> String {
    format!("{SPECTRA}/{phase}/{group}")
}

/// The current phase's signals, every control step.
#[derive(Default)]
pub(super) struct Collector {
    phase: Option<usize>,
    last_t: f64,
    x: [Vec<f64>; SIGNALS],
}

/// A finished phase's spectra: its index, the time of its last sample and
/// the bar charts to log (path, chart).
pub(super) struct Finished {
    pub(super) t: f64,
    pub(super) charts: Vec<(String, BarChart)>,
}

impl Collector {
    /// Adds a sample; when it starts a new phase, returns the spectra of
    /// the one that ended.
    pub(super) fn push(&mut self, s: &Sample, fs_hz: f64) -> Option<Finished> {
        let done = (self.phase.is_some_and(|p| p != s.phase))
            .then(|| self.finish(fs_hz))
            .flatten();
        self.phase = Some(s.phase);
        self.last_t = s.t;
        let deg = f64::to_degrees;
        let w = s.state.w_body;
        let c = &s.cmd;
        let values = [
            deg(w.x),
            deg(w.y),
            deg(w.z),
            c.delta_r,
            c.delta_l,
            deg(c.lambda_r),
            deg(c.lambda_l),
        ];
        for (x, v) in self.x.iter_mut().zip(values) {
            x.push(v);
        }
        done
    }

    /// The spectra of the phase collected so far (emptied).
    pub(super) fn finish(&mut self, fs_hz: f64) -> Option<Finished> {
        let phase = self.phase.take()?;
        let mut charts = Vec::new();
        let mut i = 0;
        for g in &GROUPS {
            for (name, c) in g.signals {
                let x = std::mem::take(&mut self.x[i]);
                i += 1;
                let Some(psd) = welch(&x, fs_hz, SEGMENT) else {
                    continue;
                };
                let (width, bins) = (psd.resolution_hz() as f32, psd.density.len());
                charts.push((
                    format!("{}/{name}", group_path(phase, g.name)),
                    BarChart::new(psd.density)
                        .with_abscissa(psd.freq_hz)
                        .with_widths(std::iter::repeat_n(width, bins))
                        .with_color(rgb(c.0, c.1, c.2)),
                ));
            }
        }
        (!charts.is_empty()).then_some(Finished {
            t: self.last_t,
            charts,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_groups_hold_every_signal_once() {
        assert_eq!(
            GROUPS.iter().map(|g| g.signals.len()).sum::<usize>(),
            SIGNALS
        );
        assert_eq!(group_path(3, "rates"), "spectra/3/rates");
    }
}
