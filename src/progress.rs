//! What a long computation tells whoever watches it. The library never
//! prints: it reports to a [`Progress`] the caller passes in (the CLI draws
//! spinners on standard error; tests and library users pass [`Silent`]).

use std::sync::Arc;

/// An observer of progress. Every method has a no-op default.
pub trait Progress: Send + Sync {
    /// `n` more units of work done (finite runs of a sweep).
    fn advance(&self, _n: u64) {}
    /// The current state of a long run, as one line (explicit dynamics:
    /// steps, phase and unbalanced-force ratio).
    fn status(&self, _line: &str) {}
    /// A named part of a job finished after `seconds`.
    fn part_done(&self, _part: &str, _seconds: f64) {}
}

/// Hears nothing.
pub struct Silent;

impl Progress for Silent {}

/// An observer carried inside options structs (which are cloned, compared
/// and serialised: the handle is skipped, equal to any other, and silent by
/// default).
#[derive(Clone, Default)]
pub struct ProgressHandle(Option<Arc<dyn Progress>>);

impl ProgressHandle {
    pub fn new(p: Arc<dyn Progress>) -> Self {
        ProgressHandle(Some(p))
    }

    /// The observer (silent if none was given).
    pub fn get(&self) -> &dyn Progress {
        match &self.0 {
            Some(p) => p.as_ref(),
            None => &Silent,
        }
    }
}

impl std::fmt::Debug for ProgressHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "ProgressHandle(observer)"
        } else {
            "ProgressHandle(silent)"
        })
    }
}

impl PartialEq for ProgressHandle {
    /// Progress is not part of what a run computes.
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}
