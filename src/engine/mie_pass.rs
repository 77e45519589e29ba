//! Pass: Mie 7-6 surface tension between the disks of one kind (hydrate).
//!
//! Runs only when the scene has `surface` set and at least two disks of that
//! kind; the granular contact search never sees these pairs (it skips pairs
//! of two surface-tensed disks), so a long Mie cutoff costs the sediment
//! nothing, and so are pairs within one rigid block (two fixed disks driven
//! at the same velocity). Pairs come from a Verlet list over the member disks only, with
//! reach cutoff·σ + skin (or every pair when there is no cutoff), rebuilt when
//! a member has moved more than skin/2 or radii changed (without a cutoff
//! the list holds every pair and never needs a rebuild for motion). Pairs of
//! two static disks (fixed and not driven) are left out: their force moves
//! nothing, and so are pairs within one rigid block (two fixed disks driven
//! at the same velocity). Forces are computed per
//! pair in parallel and summed in pair order.

use super::mie_7_6::{pair_force, pair_potential};
use super::neighbours::CellGrid;
use crate::model::{Scene, SurfaceTension};
use nalgebra::Vector2;
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// Scratch of the Mie pass (never checkpointed).
#[derive(Default, Debug, Clone)]
pub struct MieWorkspace {
    /// Candidate pairs, particle indices, sorted.
    list: Vec<(u32, u32)>,
    ref_pos: Vec<Vector2<f64>>,
    ref_radius: Vec<f64>,
    ref_members: Vec<u32>,
    /// Drive (velocity bits) of each fixed member at the last build.
    ref_fixed: Vec<Option<[u64; 3]>>,
    skin: f64,
    grid: CellGrid,
    /// Force on the first particle of each candidate pair and whether the
    /// pair was on the attractive (separated) branch.
    pair: Vec<(Vector2<f64>, bool)>,
    /// Record per-particle attractive force and potential energy (costs a
    /// little; off unless an experiment reads them).
    pub record: bool,
    /// Sum of forces from separated pairs on each particle, N/m (when `record`).
    pub attraction: Vec<Vector2<f64>>,
    /// Total Mie + overlap-spring potential energy, J/m (when `record`).
    pub potential_energy: f64,
    pub rebuilds: u64,
}

impl MieWorkspace {
    fn refresh(&mut self, scene: &Scene, st: &SurfaceTension) {
        let p = &scene.particles;
        let members: Vec<u32> = (0..p.len() as u32)
            .filter(|&i| p.kind[i as usize] == st.kind)
            .collect();
        let pos: Vec<Vector2<f64>> = members.iter().map(|&i| p.pos[i as usize]).collect();
        let rad: Vec<f64> = members.iter().map(|&i| p.radius[i as usize]).collect();
        // Fixed disks moving together (velocity bits equal) exert nothing on
        // each other that matters.
        let fixed: Vec<Option<[u64; 3]>> = members
            .iter()
            .map(|&i| {
                let i = i as usize;
                p.fixed[i].then(|| {
                    [
                        p.vel[i].x.to_bits(),
                        p.vel[i].y.to_bits(),
                        p.omega[i].to_bits(),
                    ]
                })
            })
            .collect();
        let fresh = members == self.ref_members
            && rad == self.ref_radius
            && fixed == self.ref_fixed
            && (st.cutoff.is_none() || {
                let limit = 0.25 * self.skin * self.skin;
                !pos.iter()
                    .zip(&self.ref_pos)
                    .any(|(a, b)| (a - b).norm_squared() > limit)
            });
        if fresh {
            return;
        }
        let r_min = rad.iter().cloned().fold(f64::INFINITY, f64::min);
        let r_max = rad.iter().cloned().fold(0.0_f64, f64::max);
        self.skin = 0.5 * r_min;
        let mut local = Vec::new();
        match st.cutoff {
            Some(c) => {
                self.grid.build(&pos, 2.0 * c * r_max + self.skin);
                self.grid.pairs_within(&pos, &rad, c, self.skin, &mut local);
            }
            None => {
                for a in 0..members.len() as u32 {
                    for b in a + 1..members.len() as u32 {
                        local.push((a, b));
                    }
                }
            }
        }
        // Member order is index order, so the mapped list stays sorted.
        self.list = local
            .iter()
            .filter(|&&(a, b)| {
                let (fa, fb) = (&fixed[a as usize], &fixed[b as usize]);
                fa.is_none() || fa != fb
            })
            .map(|&(a, b)| (members[a as usize], members[b as usize]))
            .collect();
        self.ref_pos = pos;
        self.ref_radius = rad;
        self.ref_members = members;
        self.ref_fixed = fixed;
        self.rebuilds += 1;
    }

    /// Candidate pairs currently in the list (for benchmarks).
    pub fn list_len(&self) -> usize {
        self.list.len()
    }
}

/// Add the Mie forces of `scene` to `force`.
pub fn accumulate(
    scene: &Scene,
    st: &SurfaceTension,
    ws: &mut MieWorkspace,
    force: &mut [Vector2<f64>],
) {
    ws.refresh(scene, st);
    let p = &scene.particles;
    let gamma = st.effective_gamma();
    let cutoff = st.cutoff.unwrap_or(f64::INFINITY);
    ws.pair.resize(ws.list.len(), (Vector2::zeros(), false));
    ws.list
        .par_chunks(CHUNK)
        .zip(ws.pair.par_chunks_mut(CHUNK))
        .for_each(|(pairs, out)| {
            for (&(i, j), o) in pairs.iter().zip(out.iter_mut()) {
                let (i, j) = (i as usize, j as usize);
                let d = p.pos[j] - p.pos[i];
                let r = d.norm();
                let sigma = p.radius[i] + p.radius[j];
                if r >= cutoff * sigma {
                    *o = (Vector2::zeros(), false);
                    continue;
                }
                let (f, separated) = pair_force(gamma, sigma, r);
                *o = (-f / r * d, separated);
            }
        });
    if ws.record {
        ws.attraction.clear();
        ws.attraction.resize(p.len(), Vector2::zeros());
        let mut e = 0.0;
        for (&(i, j), (f, separated)) in ws.list.iter().zip(&ws.pair) {
            let (i, j) = (i as usize, j as usize);
            force[i] += f;
            force[j] -= f;
            if *separated {
                ws.attraction[i] += f;
                ws.attraction[j] -= f;
            }
            let r = (p.pos[j] - p.pos[i]).norm();
            let sigma = p.radius[i] + p.radius[j];
            if r < cutoff * sigma {
                e += pair_potential(gamma, sigma, r);
            }
        }
        ws.potential_energy = e;
    } else {
        for (&(i, j), (f, _)) in ws.list.iter().zip(&ws.pair) {
            force[i as usize] += f;
            force[j as usize] -= f;
        }
    }
}
