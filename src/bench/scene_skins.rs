//! `bench --only skins --checkpoint ID`: the step of a cached scene as a
//! stage steps it (its own fixes, the time step from its state) with
//! several Verlet skins of the Mie and contact lists, in interleaved
//! rounds. The skins change speed only, never results (the fixed-point
//! Mie sums and the contact list's exact budget; `tests/mie_skin_list.rs`),
//! so the fastest setting for a scene can be read off directly — this is
//! how the skins of stages that step hydrate in sediment were chosen.

use crate::analysis::state_digest::state_digest;
use crate::engine::stepping::{self, Hooks, TimeStep};
use crate::engine::{time_step, Workspace};
use crate::model::Scene;
use anyhow::{bail, Context, Result};
use std::time::Instant;

/// One skin setting, in smallest radii of each list's members.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Skins {
    pub mie: f64,
    pub contact: f64,
}

/// Parse `mie:contact` (e.g. `2:2`).
pub fn parse_skins(s: &str) -> Result<Skins> {
    let (a, b) = s
        .split_once(':')
        .with_context(|| format!("skins `{s}`: expected `mie:contact`, e.g. `2:2`"))?;
    let num = |v: &str, what: &str| -> Result<f64> {
        let x: f64 = v
            .trim()
            .parse()
            .with_context(|| format!("skins `{s}`: {what} skin `{v}` is not a number"))?;
        if !(x.is_finite() && x > 0.0) {
            bail!("skins `{s}`: {what} skin {x} must be positive and finite");
        }
        Ok(x)
    };
    Ok(Skins {
        mie: num(a, "Mie")?,
        contact: num(b, "contact")?,
    })
}

/// The timing of one setting (the best of its rounds).
#[derive(Clone, Debug)]
pub struct SkinRow {
    pub skins: Skins,
    pub particles: usize,
    pub threads: usize,
    pub steps: u64,
    pub particle_steps_per_s: f64,
    pub mie_builds_per_step: f64,
    pub contact_builds_per_step: f64,
    /// Mie list entries per member disk at the end of the block.
    pub mie_pairs_per_disk: f64,
    /// The simulated state's digest at the end (`analysis::state_digest`):
    /// equal for every setting, since the skins do not change results.
    pub state_digest: String,
}

struct NoHooks;
impl Hooks for NoHooks {}

/// Time `steps` steps of `scene` at each setting, `rounds` interleaved
/// rounds (the order alternates), on `threads` threads.
pub fn measure(
    scene: &Scene,
    settings: &[Skins],
    steps: u64,
    rounds: usize,
    threads: usize,
) -> Result<Vec<SkinRow>> {
    let dt = time_step(scene).context("the scene has no free particle")?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("thread pool")?;
    // Members of the Mie list: the disks of the surface-tensed kinds.
    let tensed: Vec<_> = scene.surface_tensions().iter().map(|t| t.kind).collect();
    let members = scene
        .particles
        .kind
        .iter()
        .filter(|k| tensed.contains(k))
        .count()
        .max(1);
    let mut rows: Vec<Option<SkinRow>> = vec![None; settings.len()];
    for round in 0..rounds {
        let order: Vec<usize> = if round % 2 == 0 {
            (0..settings.len()).collect()
        } else {
            (0..settings.len()).rev().collect()
        };
        for k in order {
            let s = settings[k];
            let mut a = scene.clone();
            let mut ws = Workspace::with_skins(s.mie, s.contact);
            let t0 = Instant::now();
            pool.install(|| {
                stepping::run(
                    &mut a,
                    &mut ws,
                    &mut NoHooks,
                    TimeStep::Fixed(dt),
                    steps,
                    steps,
                )
            })
            .context("stepping the scene")?;
            let t = t0.elapsed().as_secs_f64();
            let row = SkinRow {
                skins: s,
                particles: a.particles.len(),
                threads,
                steps,
                particle_steps_per_s: a.particles.len() as f64 * steps as f64 / t,
                mie_builds_per_step: ws.mie.rebuilds as f64 / steps as f64,
                contact_builds_per_step: ws.list_rebuilds() as f64 / steps as f64,
                mie_pairs_per_disk: ws.mie.list_len() as f64 / members as f64,
                state_digest: state_digest(&a),
            };
            let better = rows[k]
                .as_ref()
                .is_none_or(|r| row.particle_steps_per_s > r.particle_steps_per_s);
            if better {
                rows[k] = Some(row);
            }
        }
    }
    Ok(rows.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skins_parse_and_bad_ones_are_named() {
        assert_eq!(
            parse_skins("0.5:1").unwrap(),
            Skins {
                mie: 0.5,
                contact: 1.0
            }
        );
        for (bad, says) in [
            ("2", "expected `mie:contact`"),
            ("x:1", "Mie skin `x`"),
            ("1:0", "contact skin 0"),
            ("nan:1", "Mie skin NaN"),
        ] {
            let e = format!("{:#}", parse_skins(bad).unwrap_err());
            assert!(e.contains(says), "`{bad}`: {e}");
        }
    }

    #[test]
    fn every_skin_steps_to_the_same_state() {
        let scene = crate::bench::mie_liquid(300, Some(3.0), 3);
        let settings = [
            Skins {
                mie: 2.0,
                contact: 2.0,
            },
            Skins {
                mie: 0.25,
                contact: 0.5,
            },
        ];
        let rows = measure(&scene, &settings, 30, 1, 1).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].state_digest, rows[1].state_digest);
        // A thinner skin lists fewer pairs and rebuilds at least as often.
        assert!(rows[1].mie_pairs_per_disk < rows[0].mie_pairs_per_disk);
        assert!(rows[1].mie_builds_per_step >= rows[0].mie_builds_per_step);
        // A different number of steps gives a different state: the
        // fingerprint can tell states apart.
        let other = measure(&scene, &settings[..1], 31, 1, 1).unwrap();
        assert_ne!(other[0].state_digest, rows[0].state_digest);
    }
}
