//! Progress reporting for long stages: indicatif bars on stderr, hidden when stderr is not a terminal
//! or when the user asked for `--quiet`. Library functions take a `&Progress`; tests pass
//! [`Progress::hidden`].

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

#[derive(Clone)]
pub struct Progress {
    multi: Option<MultiProgress>,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Progress(visible: {})", self.multi.is_some())
    }
}

impl Progress {
    /// Bars on stderr unless `quiet` or stderr is not a terminal.
    pub fn new(quiet: bool) -> Self {
        if quiet || !std::io::stderr().is_terminal() {
            return Self::hidden();
        }
        Progress {
            multi: Some(MultiProgress::with_draw_target(ProgressDrawTarget::stderr())),
        }
    }

    /// Never draws anything.
    pub fn hidden() -> Self {
        Progress { multi: None }
    }

    pub fn is_visible(&self) -> bool {
        self.multi.is_some()
    }

    /// A bar for a stage with `total` units of work (0 for a spinner).
    pub fn stage(&self, name: &str, total: u64) -> Stage {
        let Some(m) = &self.multi else {
            return Stage { bar: None };
        };
        let bar = if total == 0 {
            let b = ProgressBar::new_spinner();
            b.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").unwrap());
            b
        } else {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template("{msg:>14} [{bar:30}] {percent:>3}% {elapsed} eta {eta}")
                    .unwrap()
                    .progress_chars("=> "),
            );
            b
        };
        bar.set_message(name.to_string());
        Stage {
            bar: Some(m.add(bar)),
        }
    }
}

/// One stage's bar; cheap to update from many threads.
pub struct Stage {
    bar: Option<ProgressBar>,
}

impl Stage {
    pub fn inc(&self, n: u64) {
        if let Some(b) = &self.bar {
            b.inc(n);
        }
    }

    pub fn set_message(&self, msg: &str) {
        if let Some(b) = &self.bar {
            b.set_message(msg.to_string());
        }
    }
}

impl Drop for Stage {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
