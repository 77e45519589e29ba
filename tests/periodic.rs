//! The periodic boundary along x (`model::PeriodicX`): the Mie pass sees
//! every pair across the boundary at its nearest image, a shift of the
//! whole strip changes no force, disks leaving one side come back on the
//! other, runs agree bit for bit across thread counts and kernel paths,
//! and scenes the boundary does not support are refused by name.

use clathrate::engine::mie_7_6::pair_force;
use clathrate::engine::{mie_pass, step, time_step, Workspace};
use clathrate::experiments::tension::{slab, TensionParams};
use clathrate::model::{Fix, Kind, KindId, Material, Role, Scene};
use nalgebra::Vector2;

fn params() -> TensionParams {
    let mut p: TensionParams = serde_json::from_str("{}").unwrap();
    p.slab_width = 24.0;
    p.slab_thickness = 12.0;
    p
}

/// The slab after `steps` steps (disks off the lattice, some across the
/// boundary).
fn agitated(steps: usize) -> Scene {
    let mut s = slab(&params(), 3).unwrap();
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    for _ in 0..steps {
        step(&mut s, &mut ws, dt).unwrap();
    }
    s
}

fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn mie_forces(s: &Scene) -> Vec<Vector2<f64>> {
    let st = s.surface_tensions()[0].clone();
    let mut ws = Workspace::default();
    let mut f = vec![Vector2::zeros(); s.particles.len()];
    mie_pass::accumulate(s, &st, &mut ws.mie, &mut f);
    f
}

#[test]
fn forces_across_the_boundary_match_the_nearest_image_pair_sum() {
    let s = agitated(300);
    let per = s.periodic_x().unwrap().clone();
    let st = s.surface_tensions()[0].clone();
    let (gamma, cutoff) = (st.effective_gamma(), st.cutoff.unwrap());
    let p = &s.particles;
    let mut exact = vec![Vector2::zeros(); p.len()];
    let mut across = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let mut d = p.pos[j] - p.pos[i];
            let wrapped = d.x.abs() > 0.5 * per.length;
            d.x = per.nearest(d.x);
            let sigma = p.radius[i] + p.radius[j];
            let r = d.norm();
            if r >= cutoff * sigma {
                continue;
            }
            across += wrapped as usize;
            let fr = pair_force(gamma, sigma, r).0 / r;
            exact[i] -= fr * d;
            exact[j] += fr * d;
        }
    }
    assert!(
        across > 20,
        "only {across} pairs interact across the boundary"
    );
    let f = mie_forces(&s);
    let scale = exact.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let worst = f
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12 * scale, "worst {worst:e} of {scale:e}");
    // Every pair once: the forces sum to zero (to rounding).
    let net: Vector2<f64> = f.iter().sum();
    assert!(net.norm() <= 1e-12 * scale * p.len() as f64, "net {net}");
}

#[test]
fn shifting_the_whole_strip_changes_no_force() {
    let s = agitated(200);
    let per = s.periodic_x().unwrap().clone();
    let mut shifted = s.clone();
    for q in shifted.particles.pos.iter_mut() {
        q.x = per.wrap(q.x + 0.37 * per.length);
    }
    let (a, b) = (mie_forces(&s), mie_forces(&shifted));
    let scale = a.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-9 * scale, "worst {worst:e} of {scale:e}");
}

#[test]
fn disks_stay_in_the_strip_and_walls_across_it_are_not_met() {
    let s = agitated(2000);
    let per = s.periodic_x().unwrap();
    assert!(s
        .particles
        .pos
        .iter()
        .all(|q| q.x >= per.lo && q.x < per.lo + per.length));
    // Disks sit on x = lo and x = lo + length at the start: none may be
    // in contact with the left or right wall.
    assert!(s.contacts.walls.iter().all(|c| c.w >= 2));
}

#[test]
fn periodic_runs_agree_across_threads_and_kernel_paths() {
    let run = |threads: usize, portable: bool| {
        with_threads(threads, || {
            let mut s = slab(&params(), 5).unwrap();
            let dt = time_step(&s).unwrap();
            let mut ws = Workspace::default();
            ws.mie.portable_kernel = portable;
            for _ in 0..400 {
                step(&mut s, &mut ws, dt).unwrap();
            }
            s
        })
    };
    let one = run(1, false);
    assert!(one == run(2, false), "1 and 2 threads differ");
    assert!(one == run(2, true), "AVX2 and portable kernels differ");
}

#[test]
fn unsupported_periodic_scenes_are_refused_by_name() {
    let s = slab(&params(), 1).unwrap();
    // A grain among the hydrate: the contact pass has no images.
    let mut mixed = s.clone();
    let sand = Material {
        kn: 1e9,
        ks: 1e9,
        friction: 0.3,
        density: 2650.0,
    };
    let grit = mixed
        .add_kind(Kind {
            name: "grit".into(),
            role: Role::Sediment,
            material: sand,
        })
        .unwrap();
    for k in 0..mixed.kinds.len() as u32 {
        let law = clathrate::model::PairLaw::linear_between(
            &mixed.kinds[k as usize],
            &mixed.kinds[grit.index()],
        );
        mixed.set_law(KindId(k), grit, law).unwrap();
    }
    mixed.particles.kind[0] = grit;
    let e = mixed.check_interactions().unwrap_err().to_string();
    assert!(e.contains("periodic_x") && e.contains("grit"), "{e}");
    // A period shorter than three interaction ranges.
    let mut short = s.clone();
    for f in short.fixes.iter_mut() {
        if let Fix::Periodic(p) = f {
            p.length *= 0.2;
        }
    }
    let e = short.check_interactions().unwrap_err().to_string();
    assert!(e.contains("shorter than three interaction ranges"), "{e}");
    // A disk outside the strip.
    let mut outside = s.clone();
    outside.particles.pos[0].x = -1.0;
    let e = outside.check_interactions().unwrap_err().to_string();
    assert!(e.contains("outside the strip"), "{e}");
}
