//! A free hydrate cluster in zero gravity grown to three radii: its shape
//! (aspect ratio, compactness) and its interior (Laplace) pressure against
//! γ/R. Usage: cargo run --release --example free_cluster [-- R1,R2,R3 HOLD]
//! (radii in maximum hydrate radii; HOLD = steps averaged at each radius).
use clathrate::analysis::hydrate_shape::{cluster_shape, interior_pressure};
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::Role;
use clathrate::registry::StageParams;
use clathrate::stages::{grow, GrowParams};
use clathrate::telemetry::TelemetryWriter;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let radii: Vec<f64> = a
        .get(1)
        .map_or("6,9,13".into(), |s| s.clone())
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let hold: u64 = a.get(2).map_or(4000, |s| s.parse().unwrap());
    let r_max = 1e-6;
    let side = 120.0 * r_max;
    let mut scene = grow::empty_box(side);
    println!("R/r_max  disks  aspect  compactness  P_in (Pa)  gamma_eff/R (Pa)  P R / gamma_eff");
    for (k, &rr) in radii.iter().enumerate() {
        let frac = 0.85 * std::f64::consts::PI * (rr * r_max).powi(2) / (side * side);
        let mut t = toml::Table::new();
        t.insert("area_rate".into(), toml::Value::Float(200.0));
        t.insert("target_area_fraction".into(), toml::Value::Float(frac));
        t.insert("max_radius".into(), toml::Value::Float(r_max));
        t.insert("walls".into(), toml::Value::String("rigid".into()));
        t.insert(
            "nuclei".into(),
            toml::Value::Integer(if k == 0 { 1 } else { 0 }),
        );
        t.insert("telemetry_every".into(), toml::Value::Integer(1000));
        if let Ok(e) = std::env::var("KE") {
            t.insert(
                "kinetic_energy".into(),
                toml::Value::Float(e.parse().unwrap()),
            );
        }
        let StageParams::Grow(p) = StageParams::parse("grow", t)? else {
            unreachable!()
        };
        let p: GrowParams = p;
        p.validate()?;
        let mut tel = TelemetryWriter::new("grow")?;
        scene = StageParams::Grow(p).run(Some(&scene), &mut tel)?;
        // Hold without growth and average.
        let mut ws = Workspace::default();
        let (mut psum, mut n) = (0.0, 0);
        let mut shape = cluster_shape(&scene, Role::Hydrate).unwrap();
        for s in 0..hold {
            let dt = time_step(&scene).unwrap();
            step(&mut scene, &mut ws, dt)?;
            if s >= hold / 4 && s % 10 == 0 {
                shape = cluster_shape(&scene, Role::Hydrate).unwrap();
                let r = (shape.area / std::f64::consts::PI).sqrt();
                psum += interior_pressure(&scene, Role::Hydrate, shape.centroid, 0.5 * r);
                n += 1;
            }
        }
        let r = (shape.area / std::f64::consts::PI / 0.85).sqrt();
        let g = scene
            .surface_tension(scene.kind_with_role(Role::Hydrate).unwrap())
            .unwrap()
            .effective_gamma();
        let pin = psum / n as f64;
        println!(
            "{rr:7.1} {:6} {:7.3} {:12.3} {:10.1} {:17.1} {:16.3}",
            shape.disks,
            shape.aspect_ratio,
            shape.compactness,
            pin,
            g / r,
            pin * r / g
        );
    }
    Ok(())
}
