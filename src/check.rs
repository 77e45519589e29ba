//! Range checks shared by every stage's and experiment's `validate` (a
//! leaf module: it depends on nothing in the crate, so stages and
//! experiments both use it without importing each other). Errors name the
//! key and the value.

use anyhow::{bail, Result};

pub fn finite(key: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        bail!("`{key}` = {v} is not a finite number");
    }
    Ok(())
}

pub fn positive(key: &str, v: f64) -> Result<()> {
    finite(key, v)?;
    if v <= 0.0 {
        bail!("`{key}` = {v} must be > 0");
    }
    Ok(())
}

pub fn non_negative(key: &str, v: f64) -> Result<()> {
    finite(key, v)?;
    if v < 0.0 {
        bail!("`{key}` = {v} must be ≥ 0");
    }
    Ok(())
}

/// lo ≤ v < hi.
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    finite(key, v)?;
    if !(lo..hi).contains(&v) {
        bail!("`{key}` = {v} is out of range [{lo}, {hi})");
    }
    Ok(())
}

/// Correction factor on γ of a surface-tensed kind, in (0, 2].
pub fn correction(c: f64) -> Result<()> {
    finite("correction", c)?;
    if !(c > 0.0 && c <= 2.0) {
        bail!("`correction` = {c} is out of range (0, 2]");
    }
    Ok(())
}

/// Mie cutoff in σ (`None` = no cutoff), at least 1 σ.
pub fn cutoff(c: Option<f64>) -> Result<()> {
    if let Some(c) = c {
        finite("cutoff", c)?;
        if c < 1.0 {
            bail!("`cutoff` = {c} σ must be ≥ 1 σ");
        }
    }
    Ok(())
}

/// The stage-scoped integration knobs (`damping` in [0, 1), `dt_safety` in
/// [1e-6, 10]), when a stage overrides them.
pub fn stage_knobs(damping: Option<f64>, dt_safety: Option<f64>) -> Result<()> {
    if let Some(d) = damping {
        in_range("damping", d, 0.0, 1.0)?;
    }
    if let Some(s) = dt_safety {
        in_range("dt_safety", s, 1e-6, 10.0 + f64::EPSILON)?;
    }
    Ok(())
}
