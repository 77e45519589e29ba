//! The parallel passes (neighbour search, contact forces, integration) split
//! work into chunks; a scene large enough to span several chunks must give
//! bit-identical state with 1, 2 and 3 threads.

use clathrate::bench::{dense_packing, mie_liquid};
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::Scene;

/// `f` run in a pool of `threads` threads.
fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn run(threads: usize) -> (Scene, Vec<u64>) {
    with_threads(threads, || {
        let mut s = dense_packing(12_000, 3);
        let dt = time_step(&s).unwrap();
        let mut ws = Workspace::default();
        let mut ke_bits = Vec::new();
        for _ in 0..60 {
            let st = step(&mut s, &mut ws, dt).unwrap();
            ke_bits.push(st.kinetic_energy.to_bits());
        }
        (s, ke_bits)
    })
}

#[test]
fn one_two_and_three_threads_agree_bit_for_bit() {
    let (a, ka) = run(1);
    assert!(
        a.contacts.pairs.len() > 20_000,
        "scene spans several chunks"
    );
    for t in [2, 3] {
        let (b, kb) = run(t);
        assert_eq!(ka, kb, "kinetic energy history differs with {t} threads");
        let enc =
            |s: &Scene| bincode::serde::encode_to_vec(s, bincode::config::standard()).unwrap();
        assert!(enc(&a) == enc(&b), "state differs with {t} threads");
    }
}

/// The dense packing with its particles stored in a scattered order
/// (index k holds lattice disk k·7919 mod n), so that a chunk of sorted
/// contacts touches indices all over the scene: the parallel gather then
/// filters per contact instead of owning whole chunks.
fn scattered_run(threads: usize) -> Vec<u8> {
    with_threads(threads, || {
        let mut s = dense_packing(12_000, 5);
        let q = s.particles.clone();
        let n = q.len();
        let mut p = clathrate::model::Particles::default();
        for k in 0..n {
            let i = (k * 7919) % n;
            p.push(
                q.id[i],
                q.pos[i],
                q.vel[i],
                q.omega[i],
                q.radius[i],
                q.density[i],
                q.kind[i],
            );
        }
        s.particles = p;
        let dt = time_step(&s).unwrap();
        let mut ws = Workspace::default();
        for _ in 0..40 {
            step(&mut s, &mut ws, dt).unwrap();
        }
        bincode::serde::encode_to_vec(&s, bincode::config::standard()).unwrap()
    })
}

#[test]
fn scattered_particle_order_agrees_across_threads() {
    let a = scattered_run(1);
    assert!(a == scattered_run(2), "state differs with 2 threads");
    assert!(a == scattered_run(3), "state differs with 3 threads");
}

#[test]
fn verlet_list_reuse_does_not_change_results() {
    // A fresh workspace rebuilds the neighbour list every step; a kept one
    // reuses it within the skin. The states must agree bit for bit.
    let mut a = dense_packing(3_000, 5);
    let mut b = a.clone();
    let dt = time_step(&a).unwrap();
    let mut kept = Workspace::default();
    for _ in 0..100 {
        step(&mut a, &mut kept, dt).unwrap();
        step(&mut b, &mut Workspace::default(), dt).unwrap();
    }
    assert!(kept.list_rebuilds() < 100, "the list was reused");
    assert!(a == b, "reusing the Verlet list changed the result");
}

#[test]
fn contact_skin_changes_speed_only() {
    // Thin and thick skins rebuild at different steps (and the thin one
    // often); the states must agree bit for bit after a run with motion.
    let mut scenes: Vec<Scene> = Vec::new();
    let mut rebuilds = Vec::new();
    for skin in [0.05, 0.3, 1.0] {
        let mut s = dense_packing(2_000, 8);
        let dt = time_step(&s).unwrap();
        let mut ws = Workspace::default();
        ws.set_contact_skin(skin);
        for _ in 0..300 {
            step(&mut s, &mut ws, dt).unwrap();
        }
        rebuilds.push(ws.list_rebuilds());
        scenes.push(s);
    }
    assert!(rebuilds[0] > rebuilds[2], "rebuilds per skin: {rebuilds:?}");
    assert!(scenes[0] == scenes[1] && scenes[1] == scenes[2]);
}

#[test]
fn mie_kernel_paths_agree_bit_for_bit() {
    // The Mie row kernel runs as AVX-512, AVX2 or portable SSE2 code,
    // whichever the CPU has; all must give the same bits (with recording on,
    // so the attraction and energy sums are compared too).
    let mut scenes = Vec::new();
    let mut records = Vec::new();
    for portable in [false, true] {
        let mut s = mie_liquid(2_000, Some(6.0), 4);
        let dt = time_step(&s).unwrap();
        let mut ws = Workspace::default();
        ws.mie.portable_kernel = portable;
        ws.mie.record = true;
        for _ in 0..100 {
            step(&mut s, &mut ws, dt).unwrap();
        }
        let att: Vec<[u64; 2]> = ws
            .mie
            .attraction
            .iter()
            .map(|a| [a.x.to_bits(), a.y.to_bits()])
            .collect();
        records.push((att, ws.mie.potential_energy.to_bits()));
        scenes.push(s);
    }
    assert!(scenes[0] == scenes[1], "state differs between kernel paths");
    assert!(records[0] == records[1], "recorded sums differ");
}
