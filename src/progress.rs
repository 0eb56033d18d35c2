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
    /// The share of the work done at the end of each equal part of the units, when
    /// units differ in cost (a map's estimate); the ETA weighs what is left by it.
    work: Option<Vec<f64>>,
}

impl Progress {
    /// Progress over `total` `unit`s (e.g. "rows", "nodes").
    pub fn new(total: u64, unit: &'static str, quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = if !quiet && terminal {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            let template =
                format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{per_sec}}, ETA {{prefix}} {{msg}}");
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
            work: None,
        }
    }

    /// Units differ in cost: `work[p]` is the share of the work done at the end of part
    /// `p` of `work.len()` equal parts of the units (the last is 1).
    pub fn with_work(mut self, work: &[f64]) -> Progress {
        self.work = (!work.is_empty()).then(|| work.to_vec());
        self
    }

    /// The share of the work done once `done` units are.
    fn work_at(&self, done: u64) -> f64 {
        let share = if self.total == 0 {
            1.0
        } else {
            done.min(self.total) as f64 / self.total as f64
        };
        let Some(work) = &self.work else {
            return share;
        };
        let at = share * work.len() as f64;
        let part = (at.floor() as usize).min(work.len() - 1);
        let before = if part == 0 { 0.0 } else { work[part - 1] };
        before + (work[part] - before) * (at - part as f64)
    }

    /// Seconds left: the time so far, scaled by the work left over the work this run
    /// has done (a resumed run counts only its own).
    fn seconds_left(&self, done: u64) -> Option<f64> {
        let (first, at) = self.start?;
        let (then, now) = (self.work_at(first), self.work_at(done));
        let seconds = at.elapsed().as_secs_f64();
        (now > then && seconds > 0.0).then(|| seconds * (1.0 - now) / (now - then))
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
                if done < self.total
                    && let Some(left) = self.seconds_left(done)
                {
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
        if !self.bar.is_hidden() {
            let left = self.seconds_left(done);
            self.bar
                .set_prefix(left.map_or_else(|| "?".into(), hexamap::run::map::duration));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_work_done_follows_the_profile_between_its_parts() {
        // 100 units in 4 parts; the first half costs a tenth of the work.
        let progress = Progress::new(100, "rows", true).with_work(&[0.05, 0.1, 0.55, 1.0]);
        assert_eq!(progress.work_at(0), 0.0);
        assert!((progress.work_at(25) - 0.05).abs() < 1e-15);
        assert!((progress.work_at(50) - 0.1).abs() < 1e-15);
        assert!((progress.work_at(62) - (0.1 + 0.45 * 0.48)).abs() < 1e-12);
        assert_eq!(progress.work_at(100), 1.0);
        assert_eq!(progress.work_at(150), 1.0);
        // Without a profile, the units are the work.
        let even = Progress::new(100, "rows", true);
        assert!((even.work_at(62) - 0.62).abs() < 1e-15);
    }
}
