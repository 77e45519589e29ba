//! Hash of the state after a fixed number of steps of the benchmark scenes:
//! a refactoring of the kernels must leave these unchanged (bit-identical).
//! Usage: cargo run --release --example state_hash [-- CACHE ID...]
//! (with a cache: the scenes of those checkpoints, provenance left out).
use clathrate::engine::{step, time_step, Workspace};
use sha2::{Digest, Sha256};

fn hash(s: &clathrate::model::Scene) -> String {
    let bytes = bincode::serde::encode_to_vec(s, bincode::config::standard()).expect("encode");
    Sha256::digest(&bytes)
        .iter()
        .take(8)
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some((cache, ids)) = args.split_first() {
        let cache = clathrate::pipeline::Cache::new(cache);
        for id in ids {
            let c = cache.load(id).expect("checkpoint");
            println!("{} {}", &id[..12], hash(&c.scene));
        }
        return;
    }
    let scenes = [
        ("dense packing", clathrate::bench::dense_packing(5000, 3)),
        (
            "mie liquid",
            clathrate::bench::mie_liquid(2000, Some(6.0), 3),
        ),
    ];
    for (name, mut s) in scenes {
        let dt = time_step(&s).expect("free particles");
        let mut ws = Workspace::default();
        for _ in 0..300 {
            step(&mut s, &mut ws, dt).expect("stable");
        }
        println!("{name:14} {}", hash(&s));
    }
}
