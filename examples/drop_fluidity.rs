//! Does a `tension` drop flow, or turn as a solid? Over a hold after the
//! stage's relaxation: the mean-square displacement of the body's disks
//! about the drift (what `melting` reports), the same after the best rigid
//! rotation about the centre is taken out too, the cage-relative one
//! (each disk's displacement less the mean of its first neighbours'), and
//! the share of first-neighbour bonds (within 1.3σ) that survive — in mean
//! diameters² and per sample time.
//! Usage: cargo run --release --example drop_fluidity -- RADIUS_RMAX SEED [HOLD] [AGITATION]
use clathrate::engine::{step, time_step, Workspace};
use clathrate::experiments::phase::sample;
use clathrate::experiments::tension::{drop, TensionParams};
use clathrate::model::KindId;
use nalgebra::Vector2;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let r_set: f64 = a[1].parse()?;
    let seed: u64 = a[2].parse()?;
    let hold: usize = a.get(3).map_or(Ok(40_000), |x| x.parse())?;
    let mut p: TensionParams = serde_json::from_str("{}")?;
    if let Some(ag) = a.get(4) {
        p.agitation = ag.parse()?;
    }
    let mut s = drop(&p, r_set, seed)?;
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    ws.skip_scalars = true;
    for _ in 0..20_000 {
        step(&mut s, &mut ws, dt)?;
    }
    let body = sample(&s.particles, KindId(0)).body;
    let start: Vec<Vector2<f64>> = body.iter().map(|&i| s.particles.pos[i]).collect();
    let rad: Vec<f64> = body.iter().map(|&i| s.particles.radius[i]).collect();
    let d_mean = 2.0 * rad.iter().sum::<f64>() / rad.len() as f64;
    let n = body.len();
    // First neighbours at the start.
    let mut nb: Vec<Vec<usize>> = vec![vec![]; n];
    for i in 0..n {
        for j in (i + 1)..n {
            if (start[i] - start[j]).norm() < 1.3 * (rad[i] + rad[j]) {
                nb[i].push(j);
                nb[j].push(i);
            }
        }
    }
    let bonds: usize = nb.iter().map(|v| v.len()).sum::<usize>() / 2;
    println!("disks {n}, bonds {bonds}, mean diameter {d_mean:.3e} m");
    println!("steps  msd_drift  msd_no_rotation  msd_cage  bonds_kept  rotation_rad   (msd in mean diameters^2)");
    let every = hold / 10;
    for k in 1..=hold {
        step(&mut s, &mut ws, dt)?;
        if k % every != 0 {
            continue;
        }
        let now: Vec<Vector2<f64>> = body.iter().map(|&i| s.particles.pos[i]).collect();
        let c0 = start.iter().sum::<Vector2<f64>>() / n as f64;
        let c1 = now.iter().sum::<Vector2<f64>>() / n as f64;
        let u: Vec<Vector2<f64>> = (0..n).map(|i| (now[i] - c1) - (start[i] - c0)).collect();
        let msd = u.iter().map(|x| x.norm_squared()).sum::<f64>() / n as f64;
        // Best rigid rotation (2D Procrustes) of start about c0 onto now about c1.
        let (mut sn, mut cs) = (0.0, 0.0);
        for i in 0..n {
            let (p0, p1) = (start[i] - c0, now[i] - c1);
            cs += p0.dot(&p1);
            sn += p0.x * p1.y - p0.y * p1.x;
        }
        let th = sn.atan2(cs);
        let rot = nalgebra::Rotation2::new(th);
        let msd_rot = (0..n)
            .map(|i| ((now[i] - c1) - rot * (start[i] - c0)).norm_squared())
            .sum::<f64>()
            / n as f64;
        let disp: Vec<Vector2<f64>> = (0..n).map(|i| now[i] - start[i]).collect();
        let (mut cage, mut m) = (0.0, 0);
        for i in 0..n {
            if nb[i].len() >= 4 {
                let mean =
                    nb[i].iter().map(|&j| disp[j]).sum::<Vector2<f64>>() / nb[i].len() as f64;
                cage += (disp[i] - mean).norm_squared();
                m += 1;
            }
        }
        let kept = (0..n)
            .flat_map(|i| nb[i].iter().map(move |&j| (i, j)))
            .filter(|&(i, j)| i < j && (now[i] - now[j]).norm() < 1.3 * (rad[i] + rad[j]))
            .count();
        let d2 = d_mean * d_mean;
        println!(
            "{k:6}  {:8.3}  {:8.3}  {:8.3}  {:6.3}  {:8.3}",
            msd / d2,
            msd_rot / d2,
            cage / m.max(1) as f64 / d2,
            kept as f64 / bonds as f64,
            th
        );
    }
    Ok(())
}
