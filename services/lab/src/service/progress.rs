//! A one-line progress bar per experiment on stderr.

use std::io::Write as _;

pub struct Progress {
    experiment: &'static str,
    total: u32,
    enabled: bool,
}

impl Progress {
    /// `total`: successes wanted over every cell of the run.
    pub fn new(experiment: &'static str, total: u32, enabled: bool) -> Progress {
        Progress {
            experiment,
            total,
            enabled,
        }
    }

    /// Redraws the bar: `done` successes so far, `what` the running trial.
    pub fn draw(&self, done: u32, what: &str) {
        if !self.enabled {
            return;
        }
        let width = 30usize;
        let filled = (done as usize * width)
            .checked_div(self.total as usize)
            .unwrap_or(0)
            .min(width);
        eprint!(
            "\r\x1b[2K{} [{}{}] {done}/{} {what}",
            self.experiment,
            "#".repeat(filled),
            ".".repeat(width - filled),
            self.total
        );
        let _ = std::io::stderr().flush();
    }

    /// Ends the current line (a trial's verdict stays visible).
    pub fn line(&self, text: &str) {
        if self.enabled {
            eprintln!("\r\x1b[2K{text}");
        } else {
            println!("{text}");
        }
    }
}
