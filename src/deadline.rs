//! A time limit for a reconstruction.
//!
//! Every stage's work is bounded by the points it gets (iteration caps, grid caps, downsampling),
//! but the bound of the cable stage grows with how much interior there is and how it is tangled:
//! a chamber packed with hundreds of coiled cables takes seconds per hundred thousand interior
//! points. A [`Deadline`] lets a caller cap the whole reconstruction: the pipeline checks it between
//! stages, the cable stage between its steps and inside its per-seed and per-iteration loops, so a
//! run stops within a fraction of a second of the limit with a stage error saying where it was.
//! Nothing is written by the pipeline, so stopping leaves nothing half-done.

use crate::error::{Error, Result};
use std::time::{Duration, Instant};

/// A point in time after which work should stop; [`Deadline::NONE`] never expires.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Deadline {
    limit: Option<(Instant, Duration)>,
}

impl Deadline {
    /// No limit.
    pub const NONE: Deadline = Deadline { limit: None };

    /// Expires `limit` from now.
    pub fn after(limit: Duration) -> Self {
        Deadline {
            limit: Some((Instant::now(), limit)),
        }
    }

    /// `Some(limit)`: [`Deadline::after`]; `None`: [`Deadline::NONE`].
    pub fn from_limit(limit: Option<Duration>) -> Self {
        limit.map(Deadline::after).unwrap_or_default()
    }

    /// The limit this deadline was made with.
    pub fn limit(&self) -> Option<Duration> {
        self.limit.map(|(_, l)| l)
    }

    /// True once the limit has passed (a clock read: cheap enough for a loop over seeds).
    pub fn expired(&self) -> bool {
        self.limit.is_some_and(|(start, limit)| start.elapsed() >= limit)
    }

    /// A stage error for `stage` once the limit has passed.
    pub fn check(&self, stage: &'static str) -> Result<()> {
        match self.limit {
            Some((start, limit)) if start.elapsed() >= limit => Err(Error::stage(
                stage,
                format!(
                    "stopped at the time limit of {} ({:.1} s since the reconstruction started): \
                     the scan's geometry makes this stage slow, or the limit (--time-limit) is too tight",
                    show_duration(limit),
                    start.elapsed().as_secs_f64()
                ),
            )),
            _ => Ok(()),
        }
    }
}

fn show_duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s:.0} s")
    } else {
        format!("{:.0} ms", s * 1000.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_never_expires_and_zero_always_has() {
        assert!(!Deadline::NONE.expired());
        assert!(Deadline::NONE.check("x").is_ok());
        let d = Deadline::after(Duration::ZERO);
        assert!(d.expired());
        let e = d.check("cables").unwrap_err().to_string();
        assert!(
            e.contains("stage `cables`") && e.contains("time limit of 0 ms"),
            "{e}"
        );
        let far = Deadline::after(Duration::from_secs(3600));
        assert!(!far.expired() && far.check("x").is_ok());
        assert_eq!(far.limit(), Some(Duration::from_secs(3600)));
        assert_eq!(Deadline::from_limit(None), Deadline::NONE);
    }
}
