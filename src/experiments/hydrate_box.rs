//! A box of free hydrate disks as the grow stage makes them — its Mie 7-6
//! law, agitation, kick probability and damping — for the experiments that
//! measure that material's state (`melting`, `tension`).

use crate::model::{
    Agitation, Kind, KindId, Material, Particles, Role, Scene, Settings, StochasticRescale,
    SurfaceTension, WallSet,
};

pub use crate::model::{d_rescale_steps, Thermostat};

use crate::stages::grow::MEAN_RADIUS_RATIO;
use anyhow::Result;

/// Stiffness of a hydrate box's walls over the disks' overlap spring.
const RIGID_WALL: f64 = 100.0;

/// The hydrate's law and agitation.
#[derive(Clone, Debug)]
pub struct HydrateLaw {
    pub gamma: f64,
    pub correction: f64,
    pub cutoff: Option<f64>,
    /// Largest disk radius, m (the mean is `MEAN_RADIUS_RATIO` of it).
    pub r_max: f64,
    pub kick_probability: f64,
    pub damping: f64,
    pub density: f64,
    pub thermostat: Thermostat,
    /// Relaxation time of the rescaling thermostat, steps.
    pub rescale_steps: f64,
}

impl HydrateLaw {
    /// γ · correction, J/m².
    pub fn gamma_eff(&self) -> f64 {
        self.gamma * self.correction
    }

    /// One well depth ε = γ_eff · 2 r̄ (r̄ the mean disk), J/m: the unit
    /// of the agitation.
    pub fn well_depth(&self) -> f64 {
        self.gamma_eff() * 2.0 * MEAN_RADIUS_RATIO * self.r_max
    }

    /// `parts` (kind 0) in a `width` × `height` box whose walls meet the
    /// disks with the Mie overlap spring of two mean disks, no gravity,
    /// agitated at `a` well depths.
    pub fn scene(
        &self,
        parts: Particles,
        width: f64,
        height: f64,
        a: f64,
        seed: u64,
    ) -> Result<Scene> {
        let g = self.gamma_eff();
        let r_mean = MEAN_RADIUS_RATIO * self.r_max;
        let k = crate::engine::growth::overlap_stiffness(2.0 * r_mean, g);
        let spring = Material {
            kn: k,
            ks: k,
            friction: 0.0,
            density: self.density,
        };
        let settings = Settings {
            damping: self.damping,
            max_overlap_ratio: 1.0,
            ..Settings::default()
        };
        let mut s = Scene::new(
            parts,
            vec![Kind::of_role(Role::Hydrate, spring)],
            // Containment only: walls 100× the disks' spring, so that a wall
            // contact is as stiff as the disk itself (in series, 0.99 k). At
            // the disks' own stiffness (series k/2) a small vapour disk of
            // ≈ 8 kT at 0.5 well depths ran a radius into a wall under the
            // rescaling thermostat; no wall sets the time step.
            WallSet::rectangle(width, height, RIGID_WALL * k, 0.0, 0.0),
            settings,
            seed,
        );
        s.set_surface_tension(SurfaceTension {
            kind: KindId(0),
            gamma: self.gamma,
            correction: self.correction,
            cutoff: self.cutoff,
        })?;
        match self.thermostat {
            Thermostat::Kicks => s.set_agitation(Agitation {
                kind: KindId(0),
                target_energy: a * self.well_depth(),
                kick_probability: self.kick_probability,
                damping: self.damping,
                seed,
            }),
            Thermostat::Rescale => s.set_rescale(StochasticRescale {
                kind: KindId(0),
                target_energy: a * self.well_depth(),
                relaxation_steps: self.rescale_steps,
                seed,
            }),
        }
        Ok(s)
    }
}

/// `law()` for a parameter struct with the hydrate's nine fields (the
/// experiments' params keep them flat, as the grow stage's do).
macro_rules! hydrate_law_of {
    ($params:ty) => {
        impl $params {
            /// The hydrate these parameters describe.
            pub fn law(&self) -> $crate::experiments::hydrate_box::HydrateLaw {
                $crate::experiments::hydrate_box::HydrateLaw {
                    gamma: self.gamma,
                    correction: self.correction,
                    cutoff: self.cutoff,
                    r_max: self.r_max,
                    kick_probability: self.kick_probability,
                    damping: self.damping,
                    density: self.density,
                    thermostat: self.thermostat,
                    rescale_steps: self.rescale_steps,
                }
            }
        }
    };
}
pub(crate) use hydrate_law_of;
