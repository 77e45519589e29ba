//! Budgets before stepping: each stage estimates from its params (and its
//! input scene, when there is one) how many particles it will hold and how
//! many steps it may take; a run whose estimate exceeds the limits is
//! refused before anything steps, naming the stage, the keys that set the
//! size, what it would need and the limit. The limits can be raised
//! (`--max-particles`, `--max-memory`, `--max-steps`) by people who mean it.
//!
//! Estimates are in f64 so that absurd inputs (9.2e18 steps per expansion
//! times 4e9 expansions) cannot overflow into a small number.

use crate::model::Scene;
use anyhow::{bail, Result};

/// Heap per particle of a running stage, bytes: state, neighbour lists,
/// contact history and the Mie pass (1 779 B per disk measured by
/// `clathrate bench --only mie`), rounded up.
pub const BYTES_PER_PARTICLE: f64 = 2048.0;

/// What a stage run would need.
#[derive(Clone, Debug, PartialEq)]
pub struct Need {
    /// Most particles the stage holds at once.
    pub particles: f64,
    /// The keys that set it, as the user would change them.
    pub particles_from: &'static str,
    /// Most steps the stage may take (its step budget).
    pub steps: f64,
    pub steps_from: &'static str,
}

impl Need {
    pub fn new(
        particles: f64,
        particles_from: &'static str,
        steps: f64,
        steps_from: &'static str,
    ) -> Self {
        Need {
            particles,
            particles_from,
            steps,
            steps_from,
        }
    }

    /// A stage that keeps its input's particles.
    pub fn keeps(input_particles: f64, steps: f64, steps_from: &'static str) -> Self {
        Need::new(input_particles, "the input", steps, steps_from)
    }
}

/// Implemented by every stage's params (see `crate::registry`).
pub trait Budgeted {
    /// `input_particles`: the input's particle count (or the previous
    /// stage's estimate when the plan is checked before anything runs);
    /// `input`: the input scene when it exists.
    fn need(&self, input_particles: f64, input: Option<&Scene>) -> Need;
}

/// The limits a run is held to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub max_particles: f64,
    /// Bytes.
    pub max_memory: f64,
    pub max_steps: f64,
}

impl Default for Limits {
    /// 10 million particles, three quarters of the machine's memory, 10⁹
    /// steps per stage (≈ a day for a thousand disks on one core).
    fn default() -> Self {
        Limits {
            max_particles: 1e7,
            max_memory: 0.75 * physical_memory(),
            max_steps: 1e9,
        }
    }
}

/// Physical memory in bytes (`/proc/meminfo`; 16 GiB where unreadable).
pub fn physical_memory() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kib| kib * 1024.0)
        .unwrap_or(16.0 * 1024f64.powi(3))
}

/// Bytes as people read them (GiB / MiB).
pub fn human_bytes(b: f64) -> String {
    let k = 1024f64;
    if b >= k.powi(3) {
        format!("{:.1} GiB", b / k.powi(3))
    } else if b >= k * k {
        format!("{:.0} MiB", b / (k * k))
    } else if b >= k {
        // A small limit must not read as "0 MiB".
        format!("{:.0} KiB", b / k)
    } else {
        format!("{b:.0} B")
    }
}

/// A size such as `8G`, `512M`, `2.5GiB` or a plain byte count (`1e10`
/// included: a number in scientific notation is bytes, not a unit `e10`).
pub fn parse_bytes(s: &str) -> Result<f64> {
    let t = s.trim();
    if let Ok(v) = t.parse::<f64>() {
        if !(v.is_finite() && v > 0.0) {
            bail!("`{s}` must be a positive size");
        }
        return Ok(v);
    }
    // The unit is the trailing run of letters (so `1.5e3M` is 1500 MiB).
    let split = t.trim_end_matches(|c: char| c.is_ascii_alphabetic()).len();
    let (num, unit) = t.split_at(split);
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("`{s}` is not a size (e.g. 8G, 512M)"))?;
    let k = 1024f64;
    let m = match unit.to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => k,
        "m" | "mb" | "mib" => k * k,
        "g" | "gb" | "gib" => k * k * k,
        "t" | "tb" | "tib" => k * k * k * k,
        _ => bail!("`{s}`: unknown size unit `{unit}` (use K, M, G or T)"),
    };
    if !(v.is_finite() && v > 0.0) {
        bail!("`{s}` must be a positive size");
    }
    Ok(v * m)
}

fn over(msg: String) -> anyhow::Error {
    crate::error::Error::OverBudget(msg).into()
}

/// Refuse `need` beyond `limits`, naming the stage and the keys.
pub fn check(stage: &str, need: &Need, limits: &Limits) -> Result<()> {
    let memory = need.particles * BYTES_PER_PARTICLE;
    // NaN (an estimate from absurd params) fails every `within`.
    let within = |v: f64, limit: f64| v.partial_cmp(&limit).is_some_and(|o| o.is_le());
    if !within(need.particles, limits.max_particles) {
        return Err(over(format!(
            "stage `{stage}` would hold ≈ {:.3e} particles (set by {}), above the limit of {:.3e} (raise it with --max-particles if you mean it)",
            need.particles,
            need.particles_from,
            limits.max_particles
        )));
    }
    if !within(memory, limits.max_memory) {
        return Err(over(format!(
            "stage `{stage}` would need ≈ {} for ≈ {:.3e} particles (set by {}), above the limit of {} (raise it with --max-memory if you mean it)",
            human_bytes(memory),
            need.particles,
            need.particles_from,
            human_bytes(limits.max_memory)
        )));
    }
    if !within(need.steps, limits.max_steps) {
        return Err(over(format!(
            "stage `{stage}` may take ≈ {:.3e} steps (set by {}), above the limit of {:.3e} (raise it with --max-steps if you mean it)",
            need.steps,
            need.steps_from,
            limits.max_steps
        )));
    }
    Ok(())
}

/// The most worker threads a run accepts: four per core (more only
/// oversubscribes; 10⁵ threads never start).
pub fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_units() {
        assert_eq!(parse_bytes("512M").unwrap(), 512.0 * 1024.0 * 1024.0);
        assert_eq!(parse_bytes("2GiB").unwrap(), 2.0 * 1024f64.powi(3));
        assert_eq!(parse_bytes("1000").unwrap(), 1000.0);
        assert_eq!(parse_bytes("1e10").unwrap(), 1e10);
        assert_eq!(parse_bytes("1.5e3M").unwrap(), 1500.0 * 1024.0 * 1024.0);
        assert!(parse_bytes("0").is_err() && parse_bytes("1e400").is_err());
        assert_eq!(human_bytes(300.0), "300 B");
        assert_eq!(human_bytes(3.0 * 1024.0), "3 KiB");
        assert!(parse_bytes("8Q").is_err());
        assert!(parse_bytes("-1G").is_err());
    }

    #[test]
    fn nan_and_overflowing_estimates_are_refused() {
        let l = Limits::default();
        assert!(check("s", &Need::new(f64::NAN, "x", 1.0, "y"), &l).is_err());
        let e = check("s", &Need::new(10.0, "x", 9.2e18 * 4.3e9, "`steps`"), &l)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`steps`") && e.contains("--max-steps"), "{e}");
    }
}
