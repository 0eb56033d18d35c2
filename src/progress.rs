//! Progress on stderr for long runs: a bar (done, rate, ETA) on a terminal, a plain line
//! every few seconds otherwise (logs, batch jobs), nothing with --quiet.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Seconds between plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(5);

pub struct Progress {
    bar: ProgressBar,
    plain: bool,
    last_line: Instant,
    total: u64,
    unit: &'static str,
    /// The first count seen and when: a resumed run's rate counts only its own work.
    start: Option<(u64, Instant)>,
    /// Poses a unit stands for (a reduced row's orientations), shown as poses/s.
    poses_per_unit: u64,
    /// What the run says of itself besides the count (a design run's best so far).
    message: String,
}

impl Progress {
    /// Progress over `total` `unit`s (e.g. "rows", "nodes").
    pub fn new(total: u64, unit: &'static str, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = if !quiet && terminal {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            let template =
                format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{per_sec}}, ETA {{eta}} {{msg}}");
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
            start: None,
            poses_per_unit: 1,
            message: String::new(),
        }
    }

    /// Each unit stands for `poses` poses (a reduced row's orientations): plain lines then
    /// give poses/s too.
    pub fn with_poses_per_unit(mut self, poses: u64) -> Progress {
        self.poses_per_unit = poses.max(1);
        self
    }

    /// A plain progress line: done, percentage, rate and time left.
    fn line(&self, done: u64) -> String {
        let mut text = format!("{done}/{} {}", self.total, self.unit);
        if self.total > 0 {
            text += &format!(" ({:.1} %)", 100.0 * done as f64 / self.total as f64);
        }
        if let Some((first, at)) = self.start {
            let seconds = at.elapsed().as_secs_f64();
            let rate = (done - first.min(done)) as f64 / seconds;
            if seconds > 0.0 && rate > 0.0 {
                text += &format!(", {rate:.0} {}/s", self.unit);
                if self.poses_per_unit > 1 {
                    text += &format!(" ({:.0} poses/s)", rate * self.poses_per_unit as f64);
                }
                if done < self.total {
                    let left = (self.total - done) as f64 / rate;
                    text += &format!(", ETA {}", hexamap::run::map::duration(left));
                }
            }
        }
        if !self.message.is_empty() {
            text += &format!(", {}", self.message);
        }
        text
    }

    /// What the bar and the plain lines say besides the count, from now on.
    pub fn set_message(&mut self, message: String) {
        self.bar.set_message(message.clone());
        self.message = message;
    }

    /// `done` units are finished.
    pub fn set(&mut self, done: u64) {
        self.bar.set_position(done);
        if self.start.is_none() {
            self.start = Some((done, Instant::now()));
        }
        if self.plain && (self.last_line.elapsed() >= LINE_EVERY || done == self.total) {
            // A closed stderr (a log pipe gone) must not stop the run.
            let _ = writeln!(std::io::stderr(), "{}", self.line(done));
            self.last_line = Instant::now();
        }
    }

    /// Clears the bar (plain lines stay).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
