//! Progress of long runs on a terminal: stage, step / step budget, rate and
//! ETA (against the budget, so an early stop finishes sooner), drawn on
//! stderr by `indicatif`. Off unless the CLI turns it on — it does when both
//! stdout and stderr are terminals and `--quiet` is not given — so it never
//! reaches a pipe, a log file or any output file's bytes. Nothing here feeds
//! back into the simulation.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

static ENABLED: AtomicBool = AtomicBool::new(false);
static PENDING: AtomicU64 = AtomicU64::new(0);
static BAR: Mutex<Option<ProgressBar>> = Mutex::new(None);

/// Steps between bar updates (the per-step cost is one relaxed atomic add).
const BATCH: u64 = 256;

/// Turn progress display on or off for this process.
pub fn enable(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
    if on {
        crate::observe::install(&Bar);
    }
}

/// The bar as the simulation's observer (`crate::observe`).
struct Bar;

impl crate::observe::Observer for Bar {
    fn begin(&self, label: &str, budget: f64) {
        begin(label, budget);
    }
    fn step(&self) {
        step();
    }
    fn end(&self) {
        end();
    }
}

pub fn enabled() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

/// Whether the CLI should show progress: both streams are terminals.
pub fn terminal() -> bool {
    use std::io::IsTerminal;
    std::io::stdout().is_terminal() && std::io::stderr().is_terminal()
}

/// A stage starts, with at most `budget` steps.
pub fn begin(label: &str, budget: f64) {
    if !enabled() {
        return;
    }
    let len = if budget.is_finite() && budget >= 1.0 {
        budget as u64
    } else {
        0
    };
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix:>10} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} steps {rate} ETA ≤ {eta}",
        )
        .expect("progress template")
        .with_key(
            "rate",
            |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0}/s", s.per_sec());
            },
        )
        .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    PENDING.store(0, Ordering::Relaxed);
    *BAR.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar);
}

/// One step done (called by the stepping loop).
#[inline]
pub fn step() {
    if !enabled() {
        return;
    }
    if PENDING.fetch_add(1, Ordering::Relaxed) + 1 >= BATCH {
        flush();
    }
}

fn flush() {
    let n = PENDING.swap(0, Ordering::Relaxed);
    if let Some(bar) = BAR.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
        bar.inc(n);
    }
}

/// The stage ended (done, hit or failed): the bar is cleared.
pub fn end() {
    if !enabled() {
        return;
    }
    flush();
    if let Some(bar) = BAR.lock().unwrap_or_else(|e| e.into_inner()).take() {
        bar.finish_and_clear();
    }
}
