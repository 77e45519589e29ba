//! Speed measurements (never timed tests): particle-steps per second of the
//! granular step on a dense polydisperse packing and of the Mie pass on an
//! agitated liquid, plus the cutoff and time-step error tables.
//!
//! The packing is a triangular lattice of spacing d with radii uniform in
//! [0.45 d, 0.55 d], so neighbours whose radii sum past d touch: about four
//! contacts per disk, friction 0.3, local damping 0.7, walls all round.

pub mod growth;
pub mod harness;
pub mod memory;
pub mod resolution;
pub mod scene_skins;

use crate::engine::{step, time_step, Workspace};
use crate::model::{Kind, KindId, Material, Particles, RngState, Role, Scene, Settings, WallSet};
use nalgebra::Vector2;
use rand::RngExt;
use std::time::Instant;

/// `n` disks on a triangular lattice of spacing `d` (rows of √n disks, the
/// first centre `margin`·d from the origin), radii uniform in [lo, hi]·d;
/// returns the particles and the (columns, rows) of the lattice.
fn lattice_block(
    n: usize,
    d: f64,
    margin: f64,
    (lo, hi): (f64, f64),
    density: f64,
    kind: KindId,
    seed: u64,
) -> (Particles, usize, usize) {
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
            let x = d * (margin + c as f64 + 0.5 * (r % 2) as f64);
            let y = d * margin + dy * r as f64;
            let rad = d * (lo + (hi - lo) * rng.random::<f64>());
            let id = p.len() as u32;
            p.push(
                id,
                Vector2::new(x, y),
                Vector2::zeros(),
                0.0,
                rad,
                density,
                kind,
            );
        }
    }
    (p, cols, rows)
}

/// A dense packing of about `n` disks (rounded to full lattice rows).
pub fn dense_packing(n: usize, seed: u64) -> Scene {
    let d = 1e-3;
    let dy = d * 3f64.sqrt() / 2.0;
    let (p, cols, rows) = lattice_block(n, d, 0.6, (0.45, 0.55), 2650.0, KindId(0), seed);
    let width = d * (cols as f64 + 1.2);
    let height = d * 1.2 + dy * (rows - 1) as f64;
    let mat = Material {
        kn: 1e8,
        ks: 5e7,
        friction: 0.3,
        density: 2650.0,
    };
    let walls = WallSet::rectangle(width, height, 1e8, 0.0, 0.0);
    Scene::new(
        p,
        vec![Kind::of_role(Role::Sediment, mat)],
        walls,
        Settings::default(),
        seed,
    )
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

/// A close-packed block of about `n` agitated surface-tensed disks at
/// liquid density (spacing σ), γ = 0.039 J/m², r = 0.5 nm, in a box.
pub fn mie_liquid(n: usize, cutoff: Option<f64>, seed: u64) -> Scene {
    use crate::model::{Agitation, SurfaceTension};
    let r = 0.5e-9;
    let dy = 3f64.sqrt() * r;
    let (p, cols, rows) = lattice_block(n, 2.0 * r, 1.5, (0.475, 0.525), 910.0, KindId(0), seed);
    let gamma = 0.039;
    let k = 4.0 * 42.0 * gamma / (2.0 * r);
    let mat = Material {
        kn: k,
        ks: k,
        friction: 0.0,
        density: 910.0,
    };
    let width = r * (2.0 * cols as f64 + 6.0);
    let height = r * 6.0 + dy * rows as f64;
    let settings = Settings {
        damping: 0.02,
        max_overlap_ratio: 1.0,
        ..Settings::default()
    };
    let mut s = Scene::new(
        p,
        vec![Kind::of_role(Role::Hydrate, mat)],
        WallSet::rectangle(width, height, k, 0.0, 0.0),
        settings,
        seed,
    );
    s.set_surface_tension(SurfaceTension {
        kind: KindId(0),
        gamma,
        correction: 0.8,
        cutoff,
    })
    .expect("a valid Mie law");
    s.set_agitation(Agitation {
        kind: KindId(0),
        target_energy: 0.3 * gamma * 0.8 * 2.0 * r,
        kick_probability: 0.02,
        damping: 0.02,
        seed,
    });
    s
}

/// Time `steps` steps (after 20 warm-up steps) of the Mie liquid.
pub fn mie(n: usize, steps: u64, threads: usize, cutoff: Option<f64>) -> BenchRow {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut scene = mie_liquid(n, cutoff, 7);
        let dt = time_step(&scene).expect("free particles");
        let mut ws = Workspace::default();
        for _ in 0..20 {
            step(&mut scene, &mut ws, dt).expect("stable warm-up");
        }
        let t0 = Instant::now();
        for _ in 0..steps {
            step(&mut scene, &mut ws, dt).expect("stable benchmark");
        }
        let secs = t0.elapsed().as_secs_f64();
        let pairs = ws.mie.list_len() as f64;
        BenchRow {
            scene: format!(
                "mie rc={}",
                cutoff.map_or("none".to_string(), |c| format!("{c}σ"))
            ),
            particles: scene.particles.len(),
            threads,
            steps,
            contacts_per_particle: 2.0 * pairs / scene.particles.len() as f64,
            particle_steps_per_s: scene.particles.len() as f64 * steps as f64 / secs,
            ns_per_contact: secs * 1e9 / (pairs * steps as f64).max(1.0),
        }
    })
}

/// Relative error of the close-packed separation energy (40 shells) at a
/// Mie cutoff, against no cutoff — the accuracy side of the cutoff choice.
pub fn cutoff_error(cutoff: f64) -> f64 {
    use crate::experiments::shells::{analytic_energy, ShellsParams};
    let mut p: ShellsParams = toml::from_str("").expect("defaults");
    let full = analytic_energy(&p, 40);
    p.cutoff = Some(cutoff);
    (analytic_energy(&p, 40) - full) / full
}

/// Equal hydrate disks of radius `r` (density 900 kg/m³) at `points`, in a
/// square box of side `box_side`, attracting with the Mie law (γ = 0.039
/// J/m², no correction, cutoff 6σ): the small scenes of the Mie tests and
/// of the time-step error table.
pub fn hydrate_disks(
    points: &[(f64, f64)],
    r: f64,
    box_side: f64,
    damping: f64,
    dt_safety: f64,
) -> Scene {
    use crate::model::SurfaceTension;
    let mut p = Particles::default();
    for (k, &(x, y)) in points.iter().enumerate() {
        p.push(
            k as u32,
            Vector2::new(x, y),
            Vector2::zeros(),
            0.0,
            r,
            900.0,
            KindId(0),
        );
    }
    let mat = Material {
        kn: 1.0,
        ks: 1.0,
        friction: 0.0,
        density: 900.0,
    };
    let settings = Settings {
        damping,
        dt_safety,
        ..Settings::default()
    };
    let mut s = Scene::new(
        p,
        vec![Kind::of_role(Role::Hydrate, mat)],
        WallSet::rectangle(box_side, box_side, 1.0, 0.0, 0.0),
        settings,
        1,
    );
    s.set_surface_tension(SurfaceTension {
        kind: KindId(0),
        gamma: 0.039,
        correction: 1.0,
        cutoff: Some(6.0),
    })
    .expect("a valid Mie law");
    s
}

/// Largest energy deviation (relative to the well depth γσ) of an undamped
/// attracting pair over 20 000 steps at a time-step safety factor.
pub fn dt_error(safety: f64) -> f64 {
    let r = 0.5e-6;
    let mut s = hydrate_disks(
        &[(50.0 * r, 50.0 * r), (53.0 * r, 50.0 * r)],
        r,
        100.0 * r,
        0.0,
        safety,
    );
    let dt = time_step(&s).expect("free");
    let mut ws = Workspace::default();
    ws.mie.record = true;
    let m = s.particles.mass(0);
    let mut prev = s.particles.vel.clone();
    let mut e0 = None;
    let mut worst = 0.0_f64;
    for _ in 0..20_000 {
        if step(&mut s, &mut ws, dt).is_err() {
            return f64::INFINITY;
        }
        let ke: f64 = (0..2)
            .map(|i| 0.5 * m * ((prev[i] + s.particles.vel[i]) * 0.5).norm_squared())
            .sum();
        let e = ke + ws.mie.potential_energy;
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs());
        prev.clone_from(&s.particles.vel);
    }
    worst / (0.039 * 2.0 * r)
}
