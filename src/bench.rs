//! Speed measurements (never timed tests): particle-steps per second of the
//! granular step on a dense polydisperse packing.
//!
//! The packing is a triangular lattice of spacing d with radii uniform in
//! [0.45 d, 0.55 d], so neighbours whose radii sum past d touch: about four
//! contacts per disk, friction 0.3, local damping 0.7, walls all round.

use crate::engine::{step, time_step, Workspace};
use crate::model::{
    ContactStore, Material, ParticleKind, Particles, RngState, Scene, Settings, WallSet,
};
use nalgebra::Vector2;
use rand::RngExt;
use std::time::Instant;

/// A dense packing of about `n` disks (rounded to full lattice rows).
pub fn dense_packing(n: usize, seed: u64) -> Scene {
    let d = 1e-3;
    let cols = (n as f64).sqrt().round().max(2.0) as usize;
    let rows = n.div_ceil(cols);
    let dy = d * 3f64.sqrt() / 2.0;
    let mut rng = RngState::from_seed_u64(seed).generator();
    let mut p = Particles::default();
    for r in 0..rows {
        for c in 0..cols {
            if p.len() == n {
                break;
            }
            let x = d * (0.6 + c as f64 + 0.5 * (r % 2) as f64);
            let y = d * 0.6 + dy * r as f64;
            let rad = d * (0.45 + 0.10 * rng.random::<f64>());
            let id = p.len() as u32;
            p.push(
                id,
                Vector2::new(x, y),
                Vector2::zeros(),
                0.0,
                rad,
                2650.0,
                0,
                ParticleKind::Sediment,
            );
        }
    }
    let width = d * (cols as f64 + 1.2);
    let height = d * 1.2 + dy * (rows - 1) as f64;
    Scene {
        particles: p,
        materials: vec![Material {
            kn: 1e8,
            ks: 5e7,
            friction: 0.3,
            density: 2650.0,
        }],
        walls: WallSet::rectangle(width, height, 1e8, 0.0, 0.0),
        contacts: ContactStore::default(),
        settings: Settings::default(),
        time: 0.0,
        step: 0,
        rng: RngState::from_seed_u64(seed),
        surface: None,
        agitation: None,
    }
}

#[derive(Clone, Debug)]
pub struct BenchRow {
    pub scene: String,
    pub particles: usize,
    pub threads: usize,
    pub steps: u64,
    pub contacts_per_particle: f64,
    pub particle_steps_per_s: f64,
    pub ns_per_contact: f64,
}

/// Time `steps` steps (after 20 warm-up steps) of a dense packing.
pub fn granular(n: usize, steps: u64, threads: usize) -> BenchRow {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut scene = dense_packing(n, 7);
        let dt = time_step(&scene).expect("free particles");
        let mut ws = Workspace::default();
        for _ in 0..20 {
            step(&mut scene, &mut ws, dt).expect("stable warm-up");
        }
        let t0 = Instant::now();
        let mut contacts = 0u64;
        for _ in 0..steps {
            let s = step(&mut scene, &mut ws, dt).expect("stable benchmark");
            contacts += (s.pair_contacts + s.wall_contacts) as u64;
        }
        let secs = t0.elapsed().as_secs_f64();
        BenchRow {
            scene: "dense packing".into(),
            particles: scene.particles.len(),
            threads,
            steps,
            contacts_per_particle: 2.0 * contacts as f64
                / (steps as f64 * scene.particles.len() as f64),
            particle_steps_per_s: scene.particles.len() as f64 * steps as f64 / secs,
            ns_per_contact: secs * 1e9 / contacts.max(1) as f64,
        }
    })
}
