//! Golden digests of the simulated state (`analysis::state_digest`: positions,
//! velocities, spins, radii, contact history, bonds, clumps, walls with servo
//! state, clock — not the checkpoint format, not provenance) at the end of
//! every stage of every smoke pipeline. They were stored before the engine
//! was reshaped for matter that changes (issue 10) and prove that the
//! refactor changed no bit of the physics. Checkpoint ids and cache keys may
//! change with the format and the key scheme; these may not, unless the
//! physics is changed on purpose — then rerun with
//! `CLATHRATE_BLESS_GOLDEN=1 cargo test --release --test golden_digests`
//! and say why in the commit.
//!
//! Deliberate changes so far: the Mie half list (issue 10), and then its
//! members in cell order with per-task reaction buffers, changed the order
//! in which each disk's Mie forces are summed, so `du_nouy` and
//! `pore_growth grow` moved by rounding (forces agree with a brute-force
//! pair sum to 1e-12 of the largest, `tests/mie_half_list.rs`); every other
//! line is the one stored before the refactor. `pore_growth` was added
//! after the grow stage landed; `fabric` and `oedometer_hydrate` before
//! the physics moved into the checkpoint (issue 17). Growth per disk
//! (issue 18) is the default now (`rate_dispersion` = 0.5); the three
//! growth-study pipelines set `rate_dispersion = 0` — lock-step, as their
//! committed figures were made — and every stored line is unchanged, so
//! the refactor of the growth fix moved nothing else (with the default,
//! every grow stage and the stages after it differ, on purpose). Then
//! `pore_growth` itself moved to the fluid hydrate and the thesis' grain
//! stiffness (issue 18 item 5: 3.8e10 N/m, a `scale` stage, the grow
//! defaults), so its lines were blessed anew; its `scale` line (factor 1)
//! equals its `compress` line, and every other pipeline's is unchanged.
//! Then the Mie pass moved to integer (fixed-point) sums so that its
//! forces no longer depend on the list (issue 19: the list is kept across
//! steps): each pair's force is rounded to γ_eff · 2⁻⁴⁰, so every stage
//! with hydrate moved by that rounding (forces still agree with the
//! brute-force sum to 1e-12 of the largest, `tests/mie_half_list.rs`);
//! every line without a Mie law is unchanged. (Blessed twice in that
//! session: the second time the quantum's reciprocal moved into 42γ, one
//! multiply less per pair, which rounds F/r once less.) Then
//! `pore_growth` moved to issue 18's growth state (the rescaling
//! thermostat, 0.3 well depths, correction 1.345): its `grow` line was
//! blessed anew, every other line is unchanged.

mod common;

use clathrate::analysis::state_digest::state_digest;

const GOLDEN: &str = "tests/golden/state_digests.txt";
const PIPELINES: &[&str] = &[
    "oedometer",
    "plates",
    "shells",
    "random_ensemble",
    "du_nouy",
    "pore_growth",
    "fabric",
    "oedometer_hydrate",
    "oedometer_thesis",
    "fabric_thesis",
];

fn digests() -> Vec<String> {
    let mut lines = Vec::new();
    for name in PIPELINES {
        let dir = tempfile::tempdir().unwrap();
        let path = common::root().join(format!("pipeline/{name}.toml"));
        for r in common::run(&path, dir.path(), Some(2), &[], None) {
            let c = common::load(dir.path(), &r.id);
            lines.push(format!("{name} {} {}", r.label, state_digest(&c.scene)));
        }
    }
    lines
}

#[test]
fn simulated_state_of_every_smoke_pipeline_matches_the_stored_digests() {
    let now = digests();
    let path = common::root().join(GOLDEN);
    if std::env::var_os("CLATHRATE_BLESS_GOLDEN").is_some() {
        std::fs::write(&path, now.join("\n") + "\n").unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).expect("golden digests file");
    let stored: Vec<&str> = stored.lines().collect();
    let changed: Vec<String> = stored
        .iter()
        .zip(&now)
        .filter(|(s, n)| **s != n.as_str())
        .map(|(s, n)| format!("stored {s}\n   now {n}"))
        .collect();
    assert!(
        changed.is_empty(),
        "simulated state changed:\n{}",
        changed.join("\n")
    );
    assert_eq!(stored.len(), now.len(), "stage count changed: {now:#?}");
}
