//! Growth benchmark: the grow stage's step (`stages::grow::growth_step`:
//! expansion, engine step with the Mie pass and agitation, splits) on a
//! hydrate cluster of n disks inside a ring of sediment grains 30 times
//! larger, timed with splitting on and — from the same state — off, in
//! interleaved rounds, so the difference per split is the cost of a split
//! (the topology change plus the neighbour-list rebuilds it forces).

use super::lattice_block;
use crate::engine::Workspace;
use crate::model::{
    Agitation, Kind, KindId, Material, Role, Scene, Settings, SurfaceTension, WallSet,
};
use crate::registry::StageParams;
use crate::stages::grow::{growth_step, workspace, MEAN_RADIUS_RATIO};
use crate::stages::GrowParams;
use nalgebra::Vector2;
use std::time::Instant;

/// One size's measurement.
#[derive(Clone, Debug)]
pub struct GrowthRow {
    pub hydrate: usize,
    pub grains: usize,
    pub threads: usize,
    pub steps: u64,
    /// Best-block particle-steps/s with splitting.
    pub particle_steps_per_s: f64,
    /// The same without splitting (split ratio huge).
    pub particle_steps_per_s_no_split: f64,
    /// Splits per step in the timed block.
    pub splits_per_step: f64,
    /// Extra time per split, µs ((t_split − t_none) / splits).
    pub us_per_split: f64,
    /// Mie list pairs per hydrate disk.
    pub mie_pairs_per_disk: f64,
    /// Full Mie list builds per step (with splitting).
    pub mie_builds_per_step: f64,
    /// Contact list builds per step (with splitting).
    pub contact_builds_per_step: f64,
}

const R_MAX: f64 = 1e-6;

/// A cluster of `n` hydrate disks (triangular lattice of spacing 2 r_max,
/// radii uniform in [0.464, 0.99998] r_max: a fresh child up to a split) inside a ring of grains of radius
/// 30 r_max, γ = 0.078 J/m² × 0.6308, cutoff 3σ, agitation 0.2 well depths.
pub fn growing_cluster(n: usize) -> Scene {
    let (mut p, cols, rows) =
        lattice_block(n, 2.0 * R_MAX, 1.0, (0.232, 0.49999), 920.0, KindId(1), 11);
    let grain = 30.0 * R_MAX;
    let (w, h) = (
        2.0 * R_MAX * (cols as f64 + 2.0),
        2.0 * R_MAX * 0.866 * rows as f64 + 4.0 * R_MAX,
    );
    // Grains tangent to the block on every side.
    let mut centres = Vec::new();
    let mut x = -grain;
    while x < w + grain {
        centres.push(Vector2::new(x, -grain));
        centres.push(Vector2::new(x, h + grain));
        x += 2.0 * grain;
    }
    let mut y = grain;
    while y < h {
        centres.push(Vector2::new(-grain, y));
        centres.push(Vector2::new(w + grain, y));
        y += 2.0 * grain;
    }
    let grains = centres.len();
    for (k, c) in centres.into_iter().enumerate() {
        p.push(
            (n + k) as u32,
            c,
            Vector2::zeros(),
            0.0,
            grain,
            2650.0,
            KindId(0),
        );
    }
    let g_eff = 0.078 * 0.6308;
    let k_h = 4.0 * 42.0 * g_eff / (2.0 * R_MAX);
    let kinds = vec![
        Kind::of_role(
            Role::Sediment,
            Material {
                kn: 1e10,
                ks: 1e10,
                friction: 0.3,
                density: 2650.0,
            },
        ),
        Kind::of_role(
            Role::Hydrate,
            Material {
                kn: k_h,
                ks: k_h,
                friction: 0.0,
                density: 920.0,
            },
        ),
    ];
    let walls = WallSet::rectangle(w + 4.0 * grain, h + 4.0 * grain, 1e10, 1e10, 0.0);
    // Every pair meets by linear contact, but the hydrate's own (Mie 7-6).
    let mut s = Scene::new(
        p,
        kinds,
        walls,
        Settings {
            max_overlap_ratio: 1.0,
            ..Settings::default()
        },
        3,
    );
    // The grains sit on the box: shift everything inside it.
    for q in s.particles.pos.iter_mut() {
        *q += Vector2::new(2.0 * grain, 2.0 * grain);
    }
    s.set_surface_tension(SurfaceTension {
        kind: KindId(1),
        gamma: 0.078,
        correction: 0.6308,
        cutoff: Some(3.0),
    })
    .expect("a valid Mie law");
    s.set_agitation(Agitation {
        kind: KindId(1),
        target_energy: 0.2 * g_eff * 2.0 * MEAN_RADIUS_RATIO * R_MAX,
        kick_probability: 0.02,
        damping: 0.02,
        seed: 3,
    });
    let _ = grains;
    s
}

fn params(split_ratio: f64) -> GrowParams {
    let mut t = toml::Table::new();
    t.insert("area_rate".into(), toml::Value::Float(1e9));
    t.insert("target_area_fraction".into(), toml::Value::Float(0.9));
    match StageParams::parse("grow", t).expect("bench grow params") {
        StageParams::Grow(mut p) => {
            p.split_ratio = split_ratio;
            p
        }
        _ => unreachable!(),
    }
}

fn block(scene: &mut Scene, ws: &mut Workspace, p: &GrowParams, steps: u64) -> (f64, usize) {
    let t0 = Instant::now();
    let mut splits = 0;
    for _ in 0..steps {
        splits += growth_step(scene, ws, p)
            .expect("stable growth")
            .splits
            .len();
    }
    (t0.elapsed().as_secs_f64(), splits)
}

/// Time `steps`-step blocks of growth with and without splitting, `rounds`
/// interleaved rounds from the same warmed-up state; best block counts.
pub fn measure(n: usize, threads: usize, steps: u64, rounds: usize) -> GrowthRow {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut start = growing_cluster(n);
        let grains = start
            .particles
            .kind
            .iter()
            .filter(|k| **k == KindId(0))
            .count();
        let (with, without) = (params(30.0), params(1e-9));
        let mut ws = Workspace::default();
        block(&mut start, &mut ws, &without, 5);
        let total = start.particles.len() as f64;
        let (mut best_s, mut best_n, mut splits) = (f64::INFINITY, f64::INFINITY, 0);
        let mut pairs = 0.0;
        let mut builds = (0.0, 0.0);
        for _ in 0..rounds {
            let mut a = start.clone();
            let mut ws = workspace();
            let (t, k) = block(&mut a, &mut ws, &with, steps);
            if t < best_s {
                best_s = t;
                splits = k;
            }
            builds = (
                ws.mie.rebuilds as f64 / steps as f64,
                ws.list_rebuilds() as f64 / steps as f64,
            );
            let mut b = start.clone();
            let mut ws = workspace();
            let (t, _) = block(&mut b, &mut ws, &without, steps);
            best_n = best_n.min(t);
            pairs = ws.mie.list_len() as f64 / n as f64;
        }
        GrowthRow {
            hydrate: n,
            grains,
            threads,
            steps,
            particle_steps_per_s: total * steps as f64 / best_s,
            particle_steps_per_s_no_split: total * steps as f64 / best_n,
            splits_per_step: splits as f64 / steps as f64,
            us_per_split: if splits > 0 {
                (best_s - best_n) / splits as f64 * 1e6
            } else {
                0.0
            },
            mie_pairs_per_disk: pairs,
            mie_builds_per_step: builds.0,
            contact_builds_per_step: builds.1,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bench_cluster_grows_and_splits() {
        let mut s = growing_cluster(400);
        let mut ws = Workspace::default();
        let p = params(30.0);
        let mut splits = 0;
        for _ in 0..40 {
            let g = growth_step(&mut s, &mut ws, &p).unwrap();
            splits += g.splits.len();
        }
        let rmax = s
            .particles
            .radius
            .iter()
            .zip(&s.particles.kind)
            .filter(|(_, k)| **k == KindId(1))
            .map(|(r, _)| *r)
            .fold(0.0, f64::max);
        assert!(
            splits > 0,
            "no split in 40 steps; largest hydrate radius {rmax:e}"
        );
    }
}
