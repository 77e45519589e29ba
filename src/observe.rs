//! Where the runner and the stepping loop report progress: a display hook
//! installed once per process (by `crate::progress` on a terminal), so the
//! simulating code never imports the display — which is not hashed into
//! the code fingerprint — and nothing it shows can feed back into a state.

use std::sync::OnceLock;

/// Receives progress; must not touch any simulation state.
pub trait Observer: Sync {
    /// A stage starts, with at most `budget` steps.
    fn begin(&self, label: &str, budget: f64);
    /// One step done.
    fn step(&self);
    /// The stage ended (or failed).
    fn end(&self);
}

static OBSERVER: OnceLock<&'static dyn Observer> = OnceLock::new();

/// Install the process's observer; a second call is ignored.
pub fn install(o: &'static dyn Observer) {
    let _ = OBSERVER.set(o);
}

pub fn begin(label: &str, budget: f64) {
    if let Some(o) = OBSERVER.get() {
        o.begin(label, budget);
    }
}

#[inline]
pub fn step() {
    if let Some(o) = OBSERVER.get() {
        o.step();
    }
}

pub fn end() {
    if let Some(o) = OBSERVER.get() {
        o.end();
    }
}
