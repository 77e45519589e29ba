//! The Mie pass keeps its neighbour list while the skin budget lasts
//! (displacement plus cutoff × radius growth) and adds split children to
//! it; its forces are integer sums, so the kept list must give the very
//! bits a list rebuilt every step gives — through growth and splits, at
//! any skin, resumed from any step, on any thread count.

use clathrate::analysis::state_digest::state_digest;
use clathrate::bench::growth::growing_cluster;
use clathrate::engine::Workspace;
use clathrate::registry::StageParams;
use clathrate::stages::grow::growth_step;
use clathrate::stages::GrowParams;

/// Growth a little slower than the Δr limits allow, splitting at 1/30 of
/// the grains, agitated: disks move, grow and split every few steps.
fn grow_params() -> GrowParams {
    let t: toml::Table = toml::from_str("area_rate = 1e7\ntarget_area_fraction = 0.9\n").unwrap();
    match StageParams::parse("grow", t).unwrap() {
        StageParams::Grow(p) => p,
        _ => unreachable!(),
    }
}

struct Run {
    digests: Vec<String>,
    rebuilds: u64,
    added: u64,
    splits: usize,
}

/// `steps` growth steps of the 400-disk bench cluster from `scene`, the
/// state's digest after each.
fn run(
    scene: &mut clathrate::model::Scene,
    steps: usize,
    every_step: bool,
    skin: Option<f64>,
) -> Run {
    let p = grow_params();
    let mut ws = Workspace::default();
    ws.mie.rebuild_every_step = every_step;
    ws.mie.skin_factor = skin;
    let mut digests = Vec::new();
    let mut splits = 0;
    for _ in 0..steps {
        splits += growth_step(scene, &mut ws, &p).unwrap().splits.len();
        digests.push(state_digest(scene));
    }
    Run {
        digests,
        rebuilds: ws.mie.rebuilds,
        added: ws.mie.added,
        splits,
    }
}

const STEPS: usize = 300;

#[test]
fn kept_list_gives_the_bits_of_a_list_rebuilt_every_step_through_growth_and_splits() {
    let start = growing_cluster(400);
    let reference = run(&mut start.clone(), STEPS, true, None);
    assert!(reference.splits > 20, "splits: {}", reference.splits);
    for skin in [None, Some(0.3), Some(3.0)] {
        let kept = run(&mut start.clone(), STEPS, false, skin);
        eprintln!(
            "skin {skin:?}: {} builds, {} disks added, {} splits in {STEPS} steps",
            kept.rebuilds, kept.added, kept.splits
        );
        assert!(
            kept.rebuilds < STEPS as u64 / 2,
            "skin {skin:?}: the list was rebuilt {} times in {STEPS} steps",
            kept.rebuilds
        );
        assert!(
            kept.added > 0,
            "skin {skin:?}: no child was added to a kept list"
        );
        for (k, (a, b)) in reference.digests.iter().zip(&kept.digests).enumerate() {
            assert_eq!(a, b, "skin {skin:?}: states differ after step {}", k + 1);
        }
    }
}

#[test]
fn growth_resumed_mid_run_with_a_fresh_list_continues_bit_for_bit() {
    let mut a = growing_cluster(400);
    let whole = run(&mut a, STEPS, false, None);
    let mut b = growing_cluster(400);
    let first = run(&mut b, 137, false, None);
    // The checkpoint holds no list: encode, decode, go on with a new one.
    let config = bincode::config::standard();
    let bytes = bincode::serde::encode_to_vec(&b, config).unwrap();
    let (mut resumed, _): (clathrate::model::Scene, usize) =
        bincode::serde::decode_from_slice(&bytes, config).unwrap();
    let rest = run(&mut resumed, STEPS - 137, false, None);
    let joined: Vec<String> = first.digests.into_iter().chain(rest.digests).collect();
    assert_eq!(whole.digests, joined);
}

#[test]
fn kept_list_growth_is_identical_on_one_and_two_threads() {
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&mut growing_cluster(400), 200, false, None).digests)
    };
    assert_eq!(on(1), on(2));
}
