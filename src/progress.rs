//! Progress on stderr for long runs: a bar (done, rate, ETA) on a terminal, a plain line
//! every few seconds otherwise (logs, batch jobs), nothing with --quiet.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Seconds between plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(5);

pub struct Progress {
    bar: ProgressBar,
    plain: bool,
    last_line: Instant,
    total: u64,
    unit: &'static str,
}

impl Progress {
    /// Progress over `total` `unit`s (e.g. "rows", "nodes").
    pub fn new(total: u64, unit: &'static str, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = if !quiet && terminal {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            let template = format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{per_sec}}, ETA {{eta}}");
            bar.set_style(ProgressStyle::with_template(&template).expect("a valid template"));
            bar
        } else {
            ProgressBar::hidden()
        };
        Progress {
            bar,
            plain: !quiet && !terminal,
            last_line: Instant::now(),
            total,
            unit,
        }
    }

    /// `done` units are finished.
    pub fn set(&mut self, done: u64) {
        self.bar.set_position(done);
        if self.plain && (self.last_line.elapsed() >= LINE_EVERY || done == self.total) {
            eprintln!("{done}/{} {}", self.total, self.unit);
            self.last_line = Instant::now();
        }
    }

    /// Clears the bar (plain lines stay).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
