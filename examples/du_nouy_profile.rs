//! Where the liquid surface meets the probe in a du Noüy checkpoint: probe
//! layer heights, the highest liquid disk beside the probe and far from it.
//! Usage: cargo run --release --example du_nouy_profile -- CACHE ID [PICTURE_DIR]
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let cache = clathrate::pipeline::Cache::new(&a[1]);
    let s = cache.load(&a[2])?.scene;
    let p = &s.particles;
    let probe: Vec<usize> = (0..p.len()).filter(|&i| p.fixed[i]).collect();
    let (x0, x1) = probe.iter().fold((f64::MAX, f64::MIN), |(a, b), &i| {
        (
            a.min(p.pos[i].x - p.radius[i]),
            b.max(p.pos[i].x + p.radius[i]),
        )
    });
    let (y0, y1) = probe.iter().fold((f64::MAX, f64::MIN), |(a, b), &i| {
        (a.min(p.pos[i].y), b.max(p.pos[i].y))
    });
    let d = 2.0 * p.radius[probe[0]];
    let free = (0..p.len()).filter(|&i| !p.fixed[i]);
    // Liquid levels as the 98th percentile of heights, so that a few
    // evaporated disks do not count.
    let (mut near, mut far) = (Vec::new(), Vec::new());
    for i in free {
        let x = p.pos[i].x;
        if x > x0 - 2.0 * d && x < x1 + 2.0 * d {
            near.push(p.pos[i].y);
        } else if x < x0 - 10.0 * d || x > x1 + 10.0 * d {
            far.push(p.pos[i].y);
        }
    }
    let level = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[(v.len() as f64 * 0.98) as usize]
    };
    // Far from the probe, also the level where the density falls to half
    // its bulk value (robust against vapour): bins one diameter high.
    let bins = ((y1 + 40.0 * d) / d) as usize;
    let mut count = vec![0usize; bins];
    for &y in &far {
        count[((y / d) as usize).min(bins - 1)] += 1;
    }
    let bulk = count.iter().take(bins / 3).max().copied().unwrap_or(0);
    let half = count
        .iter()
        .rposition(|&c| 2 * c >= bulk)
        .map_or(0.0, |k| (k as f64 + 1.0) * d);
    let vapour = count.iter().skip((half / d) as usize + 2).sum::<usize>();
    let (near, far) = (level(near), level(far));
    let layer = |y: f64| (y - y0) / (y1 - y0) * 29.0;
    println!(
        "probe layers 0..29 at y {y0:.3e}..{y1:.3e}; liquid top beside probe = layer {:.1}, far = layer {:.1}, far half-density level = layer {:.1}, far disks above it {vapour}",
        layer(near),
        layer(far),
        layer(half)
    );
    if let Some(out) = a.get(3) {
        // A picture of the final state: probe dark, liquid light.
        use clathrate::figures::scene_plot::{disks_of, scene_figure, ScenePlot};
        use plotters::style::RGBColor;
        let disks = disks_of(p, |i| {
            if p.fixed[i] {
                RGBColor(60, 60, 60)
            } else {
                RGBColor(170, 190, 220)
            }
        });
        let plot = ScenePlot {
            rods: Vec::new(),
            scale_bar: None,
            title: a[2][..12].to_string(),
            bounds: (0.0, s.walls.width(), 0.0, s.walls.height()),
            disks,
            dashed: vec![],
            segments: vec![],
            key: vec![],
        };
        scene_figure(std::path::Path::new(out), &a[2][..12], 700, &plot)?;
    }
    Ok(())
}
