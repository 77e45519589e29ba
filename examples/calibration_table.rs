//! Shear-box calibration table: Mohr–Coulomb friction angle and cohesion per
//! plate length, shear direction and inter-particle friction, from the
//! `plates` pipeline swept over σn = 100/200/300 kPa (through the cache, so
//! runs already made by `make figures` are reused), with the wall time of
//! each stage that had to run.
//! Usage: cargo run --release --example calibration_table -- [smoke|full] [LENGTHS] [DIRECTIONS] [BOND_STRENGTHS]
//! e.g. `-- full 1,3 horizontal,vertical 5` (bond tensile = shear strength, N/m).
use clathrate::analysis::mohr_coulomb::MohrCoulomb;
use clathrate::pipeline::{run_pipeline, Cache, RunOptions, Scale};
use clathrate::telemetry::read_events;
use std::path::Path;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let scale = if a.get(1).map(String::as_str) == Some("smoke") {
        Scale::Smoke
    } else {
        Scale::Full
    };
    let lengths: Vec<u32> = a
        .get(2)
        .map_or("3", String::as_str)
        .split(',')
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let directions: Vec<String> = a
        .get(3)
        .map_or("horizontal", String::as_str)
        .split(',')
        .map(String::from)
        .collect();
    let bonds: Vec<f64> = a
        .get(4)
        .map_or("5", String::as_str)
        .split(',')
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let cache = Cache::new("data/cache");
    println!("length direction  bond N/m  friction  peak τ at 100/200/300 kPa (kPa)   φ (°)   c (kPa)  R²");
    let mut timings: Vec<(String, f64)> = Vec::new();
    for &k in &lengths {
        for dir in &directions {
            for &bond in &bonds {
                for mu in [0.3, 0.5, 0.7] {
                    let mut points = Vec::new();
                    for sn in [100e3, 200e3, 300e3] {
                        let mut o = RunOptions::new("data/cache", scale);
                        o.sets = vec![
                            format!("prepare.material.friction={mu}"),
                            format!("plates.length={k}"),
                            format!("shear.normal_stress={sn}"),
                            format!("shear.direction={dir}"),
                            format!("bond.tensile_strength={bond}"),
                            format!("bond.shear_strength={bond}"),
                        ];
                        let mut t0 = Instant::now();
                        let r = run_pipeline(Path::new("pipeline/plates.toml"), &o, |s| {
                            if !s.hit {
                                timings.push((
                                    format!("k={k} {dir} μ={mu} σn={} kPa: {}", sn / 1e3, s.label),
                                    t0.elapsed().as_secs_f64(),
                                ));
                            }
                            t0 = Instant::now();
                        })?;
                        let id = &r.iter().find(|s| s.label == "shear").expect("shear").id;
                        let peak = read_events(&cache.telemetry(id)?)?
                            .into_iter()
                            .find(|e| e["event"] == "shear_result")
                            .and_then(|e| e["detail"]["peak_shear_stress"].as_f64())
                            .unwrap_or(f64::NAN);
                        points.push((sn, peak));
                    }
                    let fit = MohrCoulomb::fit(&points).expect("three stresses");
                    println!(
                    "{k:>6} {dir:<10} {bond:>8} {mu:>8}  {:>8.1} {:>8.1} {:>8.1}            {:>6.1} {:>8.1}  {:.3}",
                    points[0].1 / 1e3,
                    points[1].1 / 1e3,
                    points[2].1 / 1e3,
                    fit.friction_angle_deg,
                    fit.cohesion / 1e3,
                    fit.r_squared
                );
                }
            }
        }
    }
    println!("\nstage wall times (runs that were not cached):");
    for (what, secs) in &timings {
        println!("  {what}: {secs:.1} s");
    }
    Ok(())
}
