//! Campaign progress drawn as an indicatif bar on a terminal's stderr: the
//! library only reports steps (`vskye_core::campaign::Progress`).

use std::io::IsTerminal;
use vskye_core::campaign::Progress;

/// A bar on stderr when it is a terminal and progress is wanted; hidden
/// otherwise (files, CI logs).
pub struct Bar(indicatif::ProgressBar);

impl Bar {
    /// A bar shown only when `wanted` and stderr is a terminal.
    pub fn new(wanted: bool) -> Self {
        Self(if wanted && std::io::stderr().is_terminal() {
            indicatif::ProgressBar::new(0)
        } else {
            indicatif::ProgressBar::hidden()
        })
    }
}

impl Progress for Bar {
    fn start(&self, total: u64, unit: &'static str) {
        self.0.set_length(total);
        let template =
            format!("{{bar:30}} {{pos}}/{{len}} {unit}  {{msg}}  {{elapsed}} elapsed, ETA {{eta}}");
        if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
            self.0.set_style(style);
        }
    }

    fn step(&self, status: &str) {
        if !status.is_empty() {
            self.0.set_message(status.to_string());
        }
        self.0.inc(1);
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
