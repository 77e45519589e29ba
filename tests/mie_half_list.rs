//! The Mie pass (half list, reactions summed per receiver, division-free
//! kernel) against a brute-force sum over every pair with the law itself.

use clathrate::engine::mie_7_6::{pair_force, pair_potential};
use clathrate::engine::{mie_pass, step, time_step, Workspace};
use nalgebra::Vector2;

/// An agitated Mie liquid of `n` disks after `steps` steps (disks off the
/// lattice, some overlapping, some at the cutoff).
fn liquid(n: usize, cutoff: Option<f64>, steps: usize) -> clathrate::model::Scene {
    let mut scene = clathrate::bench::mie_liquid(n, cutoff, 3);
    let dt = time_step(&scene).unwrap();
    let mut ws = Workspace::default();
    for _ in 0..steps {
        step(&mut scene, &mut ws, dt).unwrap();
    }
    scene
}

fn brute_force(scene: &clathrate::model::Scene) -> (Vec<Vector2<f64>>, f64) {
    let st = scene.surface_tensions()[0].clone();
    let gamma = st.effective_gamma();
    let cutoff = st.cutoff.unwrap_or(f64::INFINITY);
    let p = &scene.particles;
    let mut f = vec![Vector2::zeros(); p.len()];
    let mut energy = 0.0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = p.pos[j] - p.pos[i];
            let sigma = p.radius[i] + p.radius[j];
            let r = d.norm();
            if r >= cutoff * sigma {
                continue;
            }
            let fr = pair_force(gamma, sigma, r).0 / r;
            f[i] -= fr * d;
            f[j] += fr * d;
            energy += pair_potential(gamma, sigma, r);
        }
    }
    (f, energy)
}

#[test]
fn half_list_forces_and_energy_match_the_brute_force_pair_sum() {
    for cutoff in [Some(2.5), Some(6.0), None] {
        let scene = liquid(600, cutoff, 60);
        let st = scene.surface_tensions()[0].clone();
        let (exact, energy) = brute_force(&scene);
        let scale = exact.iter().map(|f| f.norm()).fold(0.0, f64::max);
        for record in [false, true] {
            let mut ws = Workspace::default();
            ws.mie.record = record;
            let mut f = vec![Vector2::zeros(); scene.particles.len()];
            mie_pass::accumulate(&scene, &st, &mut ws.mie, &mut f);
            let worst = f
                .iter()
                .zip(&exact)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            // Summation order differs from the brute force: agreement to
            // rounding of the largest force.
            assert!(
                worst <= 1e-12 * scale,
                "cutoff {cutoff:?}, record {record}: worst {worst:e} of {scale:e}"
            );
            if record {
                let e = ws.mie.potential_energy;
                assert!(
                    (e - energy).abs() <= 1e-12 * energy.abs(),
                    "energy {e} vs {energy}"
                );
            }
        }
    }
}

#[test]
fn recording_does_not_change_a_bit_of_the_forces() {
    // The recording pass runs the portable kernel; the fast one may be AVX2.
    let scene = liquid(600, Some(3.0), 60);
    let st = scene.surface_tensions()[0].clone();
    let run = |record: bool| {
        let mut ws = Workspace::default();
        ws.mie.record = record;
        let mut f = vec![Vector2::zeros(); scene.particles.len()];
        mie_pass::accumulate(&scene, &st, &mut ws.mie, &mut f);
        f.iter()
            .map(|v| (v.x.to_bits(), v.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(false), run(true));
}

#[test]
fn vector_and_portable_kernels_agree_bit_for_bit_also_when_recording() {
    let scene = liquid(600, Some(6.0), 60);
    let st = scene.surface_tensions()[0].clone();
    let run = |portable: bool| {
        let mut ws = Workspace::default();
        ws.mie.record = true;
        ws.mie.portable_kernel = portable;
        let mut f = vec![Vector2::zeros(); scene.particles.len()];
        mie_pass::accumulate(&scene, &st, &mut ws.mie, &mut f);
        let bits = |v: &[Vector2<f64>]| {
            v.iter()
                .map(|v| (v.x.to_bits(), v.y.to_bits()))
                .collect::<Vec<_>>()
        };
        (
            bits(&f),
            bits(&ws.mie.attraction),
            ws.mie.potential_energy.to_bits(),
        )
    };
    assert_eq!(run(true), run(false));
}

#[test]
fn vector_and_portable_kernels_agree_bit_for_bit_on_a_compressed_liquid() {
    // Compressed hydrate overlaps in many pairs at once: the spring branch
    // runs in the vector kernel's lanes and must give the portable bits.
    let mut scene = liquid(600, Some(3.0), 60);
    let p = &mut scene.particles;
    let n = p.len() as f64;
    let centre = p.pos.iter().fold(Vector2::zeros(), |s, x| s + x) / n;
    for x in p.pos.iter_mut() {
        *x = centre + 0.9 * (*x - centre);
    }
    let (mut overlapping, mut pairs) = (0usize, 0usize);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let (r, sigma) = ((p.pos[j] - p.pos[i]).norm(), p.radius[i] + p.radius[j]);
            if r < 3.0 * sigma {
                pairs += 1;
                overlapping += usize::from(r < sigma);
            }
        }
    }
    assert!(
        overlapping * 20 > pairs,
        "the test needs many overlapping pairs: {overlapping} of {pairs}"
    );
    let st = scene.surface_tensions()[0].clone();
    let (exact, _) = brute_force(&scene);
    let scale = exact.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let run = |portable: bool| {
        let mut ws = Workspace::default();
        ws.mie.portable_kernel = portable;
        let mut f = vec![Vector2::zeros(); scene.particles.len()];
        mie_pass::accumulate(&scene, &st, &mut ws.mie, &mut f);
        f
    };
    let (fast, portable) = (run(false), run(true));
    let bits = |v: &[Vector2<f64>]| {
        v.iter()
            .map(|v| (v.x.to_bits(), v.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&fast), bits(&portable));
    let worst = fast
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12 * scale, "worst {worst:e} of {scale:e}");
}
