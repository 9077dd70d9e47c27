//! How commands talk to people and machines: a readable summary on stdout, or JSON with `--json`;
//! progress and errors on stderr.

use super::Global;
use serde::Serialize;
use std::io::Write;
use wellbim::Progress;

pub struct Output {
    pub quiet: bool,
    pub json: bool,
}

impl Output {
    pub fn new(g: &Global) -> Self {
        Output {
            quiet: g.quiet,
            json: g.json,
        }
    }

    /// Progress bars for library calls (hidden with `--quiet`, `--json` or off a terminal).
    pub fn progress(&self) -> Progress {
        Progress::new(self.quiet || self.json)
    }

    /// Prints the result: `value` as pretty JSON with `--json`, else the human text (unless quiet).
    /// A closed stdout (`wellbim ... | head`) ends the output quietly instead of panicking.
    pub fn emit<T: Serialize>(&self, value: &T, human: impl FnOnce() -> String) -> anyhow::Result<()> {
        let mut text = if self.json {
            serde_json::to_string_pretty(value)?
        } else if !self.quiet {
            human()
        } else {
            return Ok(());
        };
        if !text.ends_with('\n') {
            text.push('\n');
        }
        let mut stdout = std::io::stdout().lock();
        match stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush()) {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
            _ => Ok(()),
        }
    }

    /// A line of human information on stderr (suppressed by `--quiet` and `--json`).
    pub fn note(&self, msg: &str) {
        if !self.quiet && !self.json {
            eprintln!("{msg}");
        }
    }

    /// Reports an error on stderr and returns the exit code: 2 for the input's or the user's fault
    /// (every library error but internal ones), 1 otherwise.
    pub fn fail(&self, e: &anyhow::Error) -> i32 {
        let code = match e.downcast_ref::<wellbim::Error>() {
            Some(le) if le.is_input() => 2,
            Some(_) => 1,
            None => match e.downcast_ref::<UsageError>() {
                Some(_) => 2,
                None => 1,
            },
        };
        let mut msg = format!("error: {e}");
        for cause in e.chain().skip(1) {
            let c = cause.to_string();
            if !msg.contains(&c) {
                msg.push_str(&format!(": {c}"));
            }
        }
        if self.json {
            let v = serde_json::json!({"error": format!("{e}"), "exit_code": code});
            println!("{v}");
        }
        eprintln!("{msg}");
        code
    }
}

/// A usage problem found after parsing (conflicting options, ...): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The `--max-points` of a command that reads scans: the given value (0 = no limit), else the
/// points that fit in the available memory at `bytes_per_point` (no limit when that is unknown).
pub fn max_points(arg: Option<u64>, bytes_per_point: u64) -> Option<u64> {
    match arg {
        Some(0) => None,
        Some(n) => Some(n),
        None => wellbim::io::default_max_points(bytes_per_point),
    }
}

/// `--time-limit SECS`: none given: scaled with the scan's points; 0: no limit.
pub fn time_limit(arg: Option<f64>) -> anyhow::Result<wellbim::pipeline::TimeLimit> {
    use wellbim::pipeline::TimeLimit;
    Ok(match arg {
        None => TimeLimit::Scaled,
        Some(0.0) => TimeLimit::Unlimited,
        Some(s) if s.is_finite() && s > 0.0 => TimeLimit::After(std::time::Duration::from_secs_f64(s)),
        Some(s) => {
            return Err(UsageError(format!(
                "--time-limit must be a number of seconds (0: no limit), got {s}"
            ))
            .into())
        }
    })
}

/// The help text of `--time-limit`.
pub const TIME_LIMIT_HELP: &str = "Stop a reconstruction that runs longer than this many seconds (exit code 2, nothing written). Default: 60 s plus 20 s per million points; 0: no limit";

/// The help text of `--wall-thickness`.
pub const WALL_THICKNESS_HELP: &str = "The chamber's wall thickness in metres, from drawings or a survey (a scan from inside cannot measure it): stored with the well, and the exports model the concrete structure around the inner space";

/// The help text of `--max-points`.
pub const MAX_POINTS_HELP: &str =
    "Refuse scans with more points than this, before reading them (exit code 2). \
Default: what fits in the available memory; 0: no limit";
