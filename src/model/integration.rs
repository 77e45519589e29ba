//! Integration parameters scoped to one stage (rapier's
//! `IntegrationParameters`): local damping, the time-step safety factor,
//! the overlap bound, density (mass) scaling, wall control, and the fixes
//! that act only while the stage runs (grow's growth and splitting). A stage
//! declares which it sets ([`StageKnobs`]); the runner **pushes** them onto
//! the stage's input before it runs and **pops** them off its output
//! after, so no stage restores anything by hand and nothing a stage sets
//! for itself reaches a later stage (`tests/stage_knobs.rs` checks this for
//! every knob of every stage kind through the `oedometer_hydrate` tree).
//! What a stage makes on purpose — compress's servo, grow's hydrate — is
//! its output and stays.

use super::{Fix, Scene, Settings};
use anyhow::{bail, Result};

/// The knobs one stage sets for itself; `None` = the scene's own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Integration {
    /// PFC local damping α.
    pub damping: Option<f64>,
    /// Time step = safety × critical estimate.
    pub dt_safety: Option<f64>,
    /// Largest overlap / smaller radius counted as stable.
    pub max_overlap_ratio: Option<f64>,
    /// Every density × this while the stage runs (time step × √ of it);
    /// the true densities come back exactly.
    pub mass_scale: Option<f64>,
    /// The stage may change the walls' servos and speeds; the input's come
    /// back after it (a servo-less wall at rest).
    pub scoped_walls: bool,
    /// Fixes appended to the scene's list for the stage and removed after
    /// it (what the stage's process is, not what it leaves behind).
    pub fixes: Vec<Fix>,
}

/// Implemented by every stage's params: the knobs it scopes to itself.
pub trait StageKnobs {
    fn integration(&self, _input: Option<&Scene>) -> Integration {
        Integration::default()
    }
}

/// What [`Integration::push`] changed, to undo it exactly.
#[derive(Debug)]
pub struct Pushed {
    settings: Settings,
    /// The stage-scoped fixes, to take off again.
    fixes: Vec<Fix>,
    /// Particle ids and their true densities, when mass was scaled.
    densities: Option<(Vec<u32>, Vec<f64>)>,
    /// The input's servo fixes, with scoped walls.
    servos: Option<Vec<Fix>>,
}

impl Integration {
    /// Whether every knob is the scene's own (the push is a no-op).
    pub fn is_empty(&self) -> bool {
        *self == Integration::default()
    }

    /// Set the stage's own damping, time-step safety and overlap bound on
    /// `s` (the rest of the push — fixes, masses, walls — left out).
    pub fn apply_settings(&self, s: &mut Settings) {
        s.damping = self.damping.unwrap_or(s.damping);
        s.dt_safety = self.dt_safety.unwrap_or(s.dt_safety);
        s.max_overlap_ratio = self.max_overlap_ratio.unwrap_or(s.max_overlap_ratio);
    }

    /// Apply the knobs to `scene` (the stage's input).
    pub fn push(&self, scene: &mut Scene) -> Result<Pushed> {
        let saved = Pushed {
            settings: scene.settings.clone(),
            fixes: self.fixes.clone(),
            densities: self
                .mass_scale
                .map(|_| (scene.particles.id.clone(), scene.particles.density.clone())),
            servos: self.scoped_walls.then(|| {
                scene
                    .fixes
                    .iter()
                    .filter(|f| matches!(f, Fix::Servo(_)))
                    .cloned()
                    .collect()
            }),
        };
        self.apply_settings(&mut scene.settings);
        scene.fixes.extend(self.fixes.iter().cloned());
        if let Some(m) = self.mass_scale {
            if !scene.clumps.is_empty() {
                return Err(crate::error::bad_input(
                    "`mass_scale` is not supported for samples with rigid clumps",
                ));
            }
            for d in scene.particles.density.iter_mut() {
                *d *= m;
            }
        }
        Ok(saved)
    }
}

impl Pushed {
    /// Undo the push on `scene` (the stage's output): the input's settings,
    /// the true densities, and with scoped walls the input's servos.
    pub fn pop(self, scene: &mut Scene) -> Result<()> {
        scene.settings = self.settings;
        for f in &self.fixes {
            match scene.fixes.iter().position(|g| g == f) {
                Some(k) => {
                    scene.fixes.remove(k);
                }
                None => bail!("the stage-scoped fix `{}` is gone from the output", f.tag()),
            }
        }
        if let Some((ids, densities)) = self.densities {
            if scene.particles.id != ids {
                bail!("`mass_scale` is not supported by a stage that inserts or removes particles");
            }
            scene.particles.density = densities;
        }
        if let Some(servos) = self.servos {
            scene.fixes.retain(|f| !matches!(f, Fix::Servo(_)));
            scene.fixes.extend(servos);
            for w in 0..scene.walls.walls.len() {
                if scene.servo_of(w).is_none() {
                    scene.walls.walls[w].velocity = 0.0;
                }
            }
        }
        Ok(())
    }
}
