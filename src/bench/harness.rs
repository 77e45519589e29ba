//! The benchmark harness behind `clathrate bench` / `make bench`: named
//! cases in groups, each group's first case the baseline the others are
//! compared with in the same run. Per case: particle-steps per second,
//! nanoseconds per interaction (contact, bond or Mie pair), peak heap per
//! particle, and the ratio to the group's baseline.
//!
//! Timing is the best of `BLOCKS` blocks of `steps` steps after a warm-up,
//! the cases of a group timed in interleaved rounds: the machine is shared,
//! the fastest block is the one least disturbed, and interleaving exposes
//! every case of a group to the same disturbances.

use super::{dense_packing, memory, mie_liquid};
use crate::engine::{step, time_step, Workspace};
use crate::model::{Kind, Role, Scene, SurfaceTension};
use crate::telemetry::TelemetryWriter;
use std::time::Instant;

/// Timed blocks per case; the fastest counts.
pub const BLOCKS: usize = 5;

/// One benchmark case.
pub struct Case {
    pub group: String,
    pub label: String,
    pub threads: usize,
    pub build: Box<dyn Fn() -> Scene + Send + Sync>,
    /// Compute the telemetry scalars (kinetic energy, unbalanced force).
    pub scalars: bool,
    /// Record per-disk attraction and the Mie energy (what experiments read).
    pub record_mie: bool,
    /// Contact Verlet skin in smallest radii (None: the default).
    pub skin: Option<f64>,
    /// Run the portable (SSE2) Mie row kernel even where wider vectors exist.
    pub portable_mie: bool,
    /// Sum the contact forces on one thread (the parallel gather's baseline).
    pub serial_gather: bool,
}

#[derive(Clone, Debug)]
pub struct Measurement {
    pub group: String,
    pub label: String,
    pub particles: usize,
    pub threads: usize,
    pub steps: u64,
    /// Interactions (contacts + bonds + Mie list pairs) per particle, each
    /// counted once per disk it touches.
    pub interactions_per_particle: f64,
    pub particle_steps_per_s: f64,
    pub ns_per_interaction: f64,
    /// Peak heap growth while building and stepping, per particle (None
    /// without the counting allocator).
    pub bytes_per_particle: Option<f64>,
}

/// A case made ready to time: its scene after the warm-up, in its pool.
struct Ready {
    pool: rayon::ThreadPool,
    scene: Scene,
    ws: Workspace,
    dt: f64,
    bytes_per_particle: Option<f64>,
    best: f64,
    interactions: f64,
}

fn prepare(case: &Case) -> Ready {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(case.threads)
        .build()
        .expect("thread pool");
    let (scene, ws, dt, bytes_per_particle) = pool.install(|| {
        let base = memory::reset_peak();
        let mut scene = (case.build)();
        let dt = time_step(&scene).expect("free particles");
        let mut ws = Workspace::default();
        ws.skip_scalars = !case.scalars;
        ws.mie.record = case.record_mie;
        ws.mie.portable_kernel = case.portable_mie;
        ws.serial_gather = case.serial_gather;
        if let Some(k) = case.skin {
            ws.set_contact_skin(k);
        }
        for _ in 0..20 {
            step(&mut scene, &mut ws, dt).expect("stable warm-up");
        }
        let peak = memory::peak();
        let n = scene.particles.len() as f64;
        let bytes = (peak > base).then(|| (peak - base) as f64 / n);
        (scene, ws, dt, bytes)
    });
    Ready {
        pool,
        scene,
        ws,
        dt,
        bytes_per_particle,
        best: f64::INFINITY,
        interactions: 0.0,
    }
}

/// Time one block of `steps` steps; keep it if it is the fastest so far.
fn time_block(r: &mut Ready, steps: u64) {
    let Ready {
        pool,
        scene,
        ws,
        dt,
        best,
        interactions,
        ..
    } = r;
    pool.install(|| {
        let t0 = Instant::now();
        let mut count = 0u64;
        for _ in 0..steps {
            let s = step(scene, ws, *dt).expect("stable benchmark");
            count +=
                (s.pair_contacts + s.wall_contacts + s.bonds) as u64 + ws.mie.list_len() as u64;
        }
        let secs = t0.elapsed().as_secs_f64();
        if secs < *best {
            *best = secs;
            *interactions = count as f64 / steps as f64;
        }
    });
}

/// Measure the cases of one group: all are built and warmed up first, then
/// timed in rounds (one block of each case per round, `BLOCKS` rounds), so
/// that a slow spell of the shared machine hits every case alike and the
/// ratios to the baseline stay meaningful.
pub fn measure_group(cases: &[&Case], steps: u64) -> Vec<Measurement> {
    let mut ready: Vec<Ready> = cases.iter().map(|c| prepare(c)).collect();
    for _ in 0..BLOCKS {
        for r in ready.iter_mut() {
            time_block(r, steps);
        }
    }
    cases
        .iter()
        .zip(ready)
        .map(|(case, r)| {
            let n = r.scene.particles.len();
            Measurement {
                group: case.group.clone(),
                label: case.label.clone(),
                particles: n,
                threads: case.threads,
                steps,
                interactions_per_particle: 2.0 * r.interactions / n as f64,
                particle_steps_per_s: n as f64 * steps as f64 / r.best,
                ns_per_interaction: r.best * 1e9 / (r.interactions * steps as f64).max(1.0),
                bytes_per_particle: r.bytes_per_particle,
            }
        })
        .collect()
}

/// Measure all cases, group by group (groups in first-seen order).
pub fn measure_all(cases: &[Case], steps: u64) -> Vec<Measurement> {
    let mut groups: Vec<&str> = Vec::new();
    for c in cases {
        if !groups.contains(&c.group.as_str()) {
            groups.push(&c.group);
        }
    }
    groups
        .iter()
        .flat_map(|g| {
            let members: Vec<&Case> = cases.iter().filter(|c| c.group == *g).collect();
            measure_group(&members, steps)
        })
        .collect()
}

fn case(
    group: &str,
    label: &str,
    threads: usize,
    build: impl Fn() -> Scene + Send + Sync + 'static,
) -> Case {
    Case {
        group: group.into(),
        label: label.into(),
        threads,
        build: Box::new(build),
        scalars: true,
        record_mie: false,
        skin: None,
        portable_mie: false,
        serial_gather: false,
    }
}

/// The dense packing, settled for 50 steps, with a bond at every contact.
fn bonded_packing(n: usize) -> Scene {
    bonded(dense_packing(n, 7))
}

/// `s` settled for 50 steps, then bonded at every contact (strong bonds).
fn bonded(mut s: Scene) -> Scene {
    let dt = time_step(&s).expect("free");
    let mut ws = Workspace::default();
    for _ in 0..50 {
        step(&mut s, &mut ws, dt).expect("settles");
    }
    let p: crate::stages::bond::BondParams =
        toml::from_str("tensile_strength = 1e6\nshear_strength = 1e6").expect("params");
    let mut tel = TelemetryWriter::new("bench").expect("telemetry");
    crate::stages::bond::run(&s, &p, &mut tel).expect("bond")
}

/// The granular kernel at each size and thread count.
pub fn granular_cases(sizes: &[usize], threads: &[usize]) -> Vec<Case> {
    let mut v = Vec::new();
    for &n in sizes {
        for &t in threads {
            v.push(case(
                &format!("granular {n}"),
                "dense packing",
                t,
                move || dense_packing(n, 7),
            ));
            if t > 1 {
                let mut serial = case(
                    &format!("granular {n}"),
                    "dense packing, contact forces gathered on one thread",
                    t,
                    move || dense_packing(n, 7),
                );
                serial.serial_gather = true;
                v.push(serial);
            }
        }
    }
    v
}

/// A scene pays only for what it has: the same 10 000-disk packing with and
/// without each feature, one thread.
pub fn feature_cases() -> Vec<Case> {
    let n = 10_000;
    let g = "features (10000, 1 thread)";
    let mut v = vec![
        case(g, "dense packing", 1, move || dense_packing(n, 7)),
        case(g, "+ surface tension set, no hydrate disk", 1, move || {
            let mut s = dense_packing(n, 7);
            let spring = s.kinds[0].material.clone();
            let kind = s.add_kind(Kind::of_role(Role::Hydrate, spring)).unwrap();
            s.set_surface_tension(SurfaceTension {
                kind,
                gamma: 0.039,
                correction: 0.8,
                cutoff: Some(6.0),
            })
            .unwrap();
            s
        }),
        case(g, "+ a bond at every contact", 1, move || bonded_packing(n)),
        case(g, "half the disks fixed", 1, move || {
            let mut s = dense_packing(n, 7);
            for i in (0..s.particles.len()).step_by(2) {
                s.particles.fixed[i] = true;
            }
            s
        }),
    ];
    let mut lean = case(g, "telemetry scalars not computed", 1, move || {
        dense_packing(n, 7)
    });
    lean.scalars = false;
    v.push(lean);
    v.push(case(
        g,
        "rigid plates: 3300 clumps of 3 disks",
        1,
        move || clumped_plates(n),
    ));
    v.push(case(
        g,
        "rigid plates, bonded at every contact",
        1,
        move || bonded(clumped_plates(n)),
    ));
    v
}

/// The dense packing with every three neighbours along a lattice row made
/// one rigid plate (the rest of a row stays free disks): ≈ 3300 plates in
/// contact with each other.
fn clumped_plates(members: usize) -> Scene {
    let mut s = dense_packing(members, 7);
    let cols = (members as f64).sqrt().round() as usize;
    let groups: Vec<Vec<u32>> = (0..s.particles.len() / cols)
        .flat_map(|row| {
            (0..cols / 3).map(move |k| {
                let first = (row * cols + 3 * k) as u32;
                vec![first, first + 1, first + 2]
            })
        })
        .collect();
    s.add_clumps(groups);
    s
}

/// The contact Verlet skin (speed only: results are bit-identical for any
/// skin, tested): the default first, then smaller and larger ones.
pub fn skin_cases() -> Vec<Case> {
    let g = "contact skin (10000, 1 thread)";
    let default = crate::engine::neighbours::DEFAULT_SKIN;
    [default, 0.05, 0.1, 0.2, 0.5, 1.0]
        .into_iter()
        .map(|k| {
            let mut c = case(g, &format!("skin {k} r_min"), 1, move || {
                dense_packing(10_000, 7)
            });
            c.skin = Some(k);
            c
        })
        .collect()
}

/// The Mie kernel: 10 000 agitated disks, cutoffs 6σ and 2.5σ.
pub fn mie_cases(threads: &[usize]) -> Vec<Case> {
    let mut v = Vec::new();
    for c in [6.0, 2.5] {
        for &t in threads {
            v.push(case(
                &format!("mie rc={c}σ (10000)"),
                "agitated liquid",
                t,
                move || mie_liquid(10_000, Some(c), 7),
            ));
        }
        let mut rec = case(
            &format!("mie rc={c}σ (10000)"),
            "+ recording attraction and energy",
            1,
            move || mie_liquid(10_000, Some(c), 7),
        );
        rec.record_mie = true;
        v.push(rec);
        let mut portable = case(
            &format!("mie rc={c}σ (10000)"),
            "portable SSE2 kernel (no AVX)",
            1,
            move || mie_liquid(10_000, Some(c), 7),
        );
        portable.portable_mie = true;
        v.push(portable);
    }
    v
}

/// Print the measurements as a table, with each group's ratio to its first
/// case.
pub fn print_table(rows: &[Measurement]) {
    crate::say!(
        "{:<31} {:<40} {:>6} {:>3} {:>8} {:>16} {:>8} {:>9} {:>7}",
        "group",
        "case",
        "disks",
        "thr",
        "inter/p",
        "particle-steps/s",
        "ns/inter",
        "B/disk",
        "ratio"
    );
    let mut base: Option<(&str, f64)> = None;
    for r in rows {
        let b = match base {
            Some((g, b)) if g == r.group => b,
            _ => {
                base = Some((&r.group, r.particle_steps_per_s));
                r.particle_steps_per_s
            }
        };
        crate::say!(
            "{:<31} {:<40} {:>6} {:>3} {:>8.2} {:>16.3e} {:>8.2} {:>9} {:>6.2}×",
            r.group,
            r.label,
            r.particles,
            r.threads,
            r.interactions_per_particle,
            r.particle_steps_per_s,
            r.ns_per_interaction,
            r.bytes_per_particle
                .map_or("n/a".to_string(), |b| format!("{b:.0}")),
            r.particle_steps_per_s / b
        );
    }
}
