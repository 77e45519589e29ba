//! Sum each wall's normal contact force by the role of the particle
//! touching it (sediment or hydrate), from a cached checkpoint: which phase
//! carries the load a wall reads.
//! Usage: cargo run --release --example wall_load_by_role -- CACHE ID
use clathrate::model::Role;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let cache = clathrate::pipeline::Cache::new(&a[1]);
    let s = cache.load(&a[2])?.scene;
    let names = ["left", "right", "bottom", "top"];
    println!("wall,role,contacts,force_N_per_m,stress_Pa");
    for (w, name) in names.iter().enumerate() {
        let length = if w < 2 {
            s.walls.height()
        } else {
            s.walls.width()
        };
        for role in [Role::Sediment, Role::Hydrate] {
            let (n, f) = s
                .contacts
                .walls
                .iter()
                .filter(|c| c.w as usize == w && s.role_of(c.i as usize) == role)
                .fold((0, 0.0), |(n, f), c| (n + 1, f + c.fn_));
            println!("{name},{role:?},{n},{f:.4e},{:.4e}", f / length);
        }
    }
    Ok(())
}
