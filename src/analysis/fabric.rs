//! Fabric of a hydrate body (thesis p3 §4.4): the hydrate disks are
//! rasterised, the voids between them closed by image processing
//! (morphological closing, `imageproc`), and the ellipse of the same second
//! moments fitted to the closed shape: semi-axes a ≥ b, aspect ratio
//! R = a/b and the major axis' angle. For a uniform ellipse the variance
//! along a principal axis is (semi-axis)²/4, so a = 2√λ₁, b = 2√λ₂ with
//! λ the eigenvalues of the pixel covariance.

use crate::model::{Role, Scene};
use imageproc::distance_transform::Norm;
use imageproc::image::{GrayImage, Luma};

/// The fitted ellipse of a shape, in metres and degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fabric {
    /// Semi-axes, a ≥ b, m.
    pub a: f64,
    pub b: f64,
    /// a / b.
    pub ratio: f64,
    /// Angle of the major axis from +x, degrees in [0, 180).
    pub angle_deg: f64,
    /// Area of the (closed) shape, m².
    pub area: f64,
    /// Centre of the shape, m.
    pub centre: (f64, f64),
}

/// A raster of a region of the plane: pixel (i, j) covers
/// [x0 + i·h, x0 + (i+1)·h) × [y0 + j·h, y0 + (j+1)·h).
pub struct Raster {
    pub image: GrayImage,
    pub x0: f64,
    pub y0: f64,
    /// Pixel size, m.
    pub h: f64,
}

impl Raster {
    /// An empty raster covering `bounds` (x0, x1, y0, y1) with pixel `h`
    /// and a margin of `margin` pixels (room for the closing).
    pub fn covering(bounds: (f64, f64, f64, f64), h: f64, margin: u32) -> Raster {
        let (x0, x1, y0, y1) = bounds;
        let m = margin as f64 * h;
        let w = (((x1 - x0) + 2.0 * m) / h).ceil() as u32 + 1;
        let ht = (((y1 - y0) + 2.0 * m) / h).ceil() as u32 + 1;
        Raster {
            image: GrayImage::new(w, ht),
            x0: x0 - m,
            y0: y0 - m,
            h,
        }
    }

    /// Set every pixel whose centre satisfies `inside(x, y)`.
    pub fn fill(&mut self, inside: impl Fn(f64, f64) -> bool) {
        let (w, ht) = self.image.dimensions();
        for j in 0..ht {
            for i in 0..w {
                let (x, y) = self.centre(i, j);
                if inside(x, y) {
                    self.image.put_pixel(i, j, Luma([255]));
                }
            }
        }
    }

    /// Set the pixels inside each disk (x, y, r).
    pub fn fill_disks(&mut self, disks: &[(f64, f64, f64)]) {
        let (w, ht) = self.image.dimensions();
        for &(cx, cy, r) in disks {
            let lo_i = (((cx - r - self.x0) / self.h).floor().max(0.0)) as u32;
            let hi_i = (((cx + r - self.x0) / self.h).ceil() as u32).min(w.saturating_sub(1));
            let lo_j = (((cy - r - self.y0) / self.h).floor().max(0.0)) as u32;
            let hi_j = (((cy + r - self.y0) / self.h).ceil() as u32).min(ht.saturating_sub(1));
            for j in lo_j..=hi_j {
                for i in lo_i..=hi_i {
                    let (x, y) = self.centre(i, j);
                    if (x - cx).powi(2) + (y - cy).powi(2) <= r * r {
                        self.image.put_pixel(i, j, Luma([255]));
                    }
                }
            }
        }
    }

    fn centre(&self, i: u32, j: u32) -> (f64, f64) {
        (
            self.x0 + (i as f64 + 0.5) * self.h,
            self.y0 + (j as f64 + 0.5) * self.h,
        )
    }

    /// Morphological closing (dilate, then erode) with a disk of `radius`
    /// pixels: gaps narrower than about twice the radius are filled.
    pub fn closed(&self, radius: u8) -> Raster {
        Raster {
            image: imageproc::morphology::close(&self.image, Norm::L2, radius),
            x0: self.x0,
            y0: self.y0,
            h: self.h,
        }
    }

    /// Number of set pixels.
    pub fn count(&self) -> usize {
        self.image.pixels().filter(|p| p.0[0] > 0).count()
    }

    /// Connected regions of set pixels (8-connectivity).
    pub fn regions(&self) -> usize {
        let labels = imageproc::region_labelling::connected_components(
            &self.image,
            imageproc::region_labelling::Connectivity::Eight,
            Luma([0u8]),
        );
        labels.pixels().map(|p| p.0[0]).max().unwrap_or(0) as usize
    }

    /// Only the largest connected region (8-connectivity; the first label
    /// on a tie): the hydrate body, without disks that drifted off it.
    pub fn largest_region(&self) -> Raster {
        let labels = imageproc::region_labelling::connected_components(
            &self.image,
            imageproc::region_labelling::Connectivity::Eight,
            Luma([0u8]),
        );
        let mut sizes: Vec<usize> = Vec::new();
        for p in labels.pixels() {
            let l = p.0[0] as usize;
            if l > 0 {
                if sizes.len() < l {
                    sizes.resize(l, 0);
                }
                sizes[l - 1] += 1;
            }
        }
        let keep = sizes
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
            .map_or(0, |(i, _)| i as u32 + 1);
        let mut image = GrayImage::new(self.image.width(), self.image.height());
        for (i, j, p) in labels.enumerate_pixels() {
            if keep > 0 && p.0[0] == keep {
                image.put_pixel(i, j, Luma([255]));
            }
        }
        Raster {
            image,
            x0: self.x0,
            y0: self.y0,
            h: self.h,
        }
    }

    /// The ellipse of the same second moments as the set pixels (`None`
    /// for fewer than three).
    pub fn ellipse(&self) -> Option<Fabric> {
        let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
        let (w, ht) = self.image.dimensions();
        let set = |i: u32, j: u32| self.image.get_pixel(i, j).0[0] > 0;
        for j in 0..ht {
            for i in 0..w {
                if set(i, j) {
                    let (x, y) = self.centre(i, j);
                    n += 1.0;
                    sx += x;
                    sy += y;
                }
            }
        }
        if n < 3.0 {
            return None;
        }
        let (mx, my) = (sx / n, sy / n);
        let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
        for j in 0..ht {
            for i in 0..w {
                if set(i, j) {
                    let (x, y) = self.centre(i, j);
                    let (dx, dy) = (x - mx, y - my);
                    cxx += dx * dx;
                    cyy += dy * dy;
                    cxy += dx * dy;
                }
            }
        }
        // A pixel is a square of side h, not a point: its own variance h²/12.
        let own = self.h * self.h / 12.0;
        let (cxx, cyy, cxy) = (cxx / n + own, cyy / n + own, cxy / n);
        let mean = 0.5 * (cxx + cyy);
        let diff = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
        let (l1, l2) = (mean + diff, (mean - diff).max(0.0));
        let angle = (0.5 * (2.0 * cxy).atan2(cxx - cyy))
            .to_degrees()
            .rem_euclid(180.0);
        let (a, b) = (2.0 * l1.sqrt(), 2.0 * l2.sqrt());
        Some(Fabric {
            a,
            b,
            ratio: a / b,
            angle_deg: angle,
            area: n * self.h * self.h,
            centre: (mx, my),
        })
    }
}

/// The fabric of the disks of kinds with `role` of a scene: rasterised with pixel `h`,
/// voids closed with a disk of `closing` pixels, the largest connected
/// body kept, ellipse fitted.
pub fn fabric_of(scene: &Scene, role: Role, h: f64, closing: u8) -> Option<Fabric> {
    body_of(scene, role, h, closing).map(|(_, f)| f)
}

/// As [`fabric_of`], with the closed raster of the body (for drawing).
pub fn body_of(scene: &Scene, role: Role, h: f64, closing: u8) -> Option<(Raster, Fabric)> {
    let p = &scene.particles;
    let mine = scene.has_role(role);
    let disks: Vec<(f64, f64, f64)> = (0..p.len())
        .filter(|&i| mine[i])
        .map(|i| (p.pos[i].x, p.pos[i].y, p.radius[i]))
        .collect();
    let bounds = disks.iter().fold(
        (f64::MAX, f64::MIN, f64::MAX, f64::MIN),
        |(x0, x1, y0, y1), &(x, y, r)| (x0.min(x - r), x1.max(x + r), y0.min(y - r), y1.max(y + r)),
    );
    if disks.is_empty() {
        return None;
    }
    let mut raster = Raster::covering(bounds, h, closing as u32 + 2);
    raster.fill_disks(&disks);
    let body = raster.closed(closing).largest_region();
    let f = body.ellipse()?;
    Some((body, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raster() -> Raster {
        Raster::covering((-5.0, 5.0, -5.0, 5.0), 0.02, 4)
    }

    #[test]
    fn a_disk_is_round() {
        let mut r = raster();
        r.fill(|x, y| x * x + y * y <= 4.0);
        let f = r.ellipse().unwrap();
        assert!((f.ratio - 1.0).abs() < 0.01, "R = {}", f.ratio);
        assert!(
            (f.a - 2.0).abs() < 0.01 && (f.b - 2.0).abs() < 0.01,
            "{f:?}"
        );
    }

    #[test]
    fn an_ellipse_of_ratio_three_at_thirty_degrees() {
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let mut r = raster();
        r.fill(|x, y| {
            let (u, v) = (x * c + y * s, -x * s + y * c);
            (u / 3.0).powi(2) + v * v <= 1.0
        });
        let f = r.ellipse().unwrap();
        assert!((f.ratio - 3.0).abs() < 0.02, "R = {}", f.ratio);
        assert!((f.angle_deg - 30.0).abs() < 0.2, "angle {}", f.angle_deg);
        assert!(
            (f.a - 3.0).abs() < 0.02 && (f.b - 1.0).abs() < 0.01,
            "{f:?}"
        );
    }

    #[test]
    fn a_rectangle_has_its_side_ratio() {
        // Variance L²/12 along each side: the equivalent ellipse has
        // semi-axes L/√3, so R is the side ratio, 4.
        let mut r = raster();
        r.fill(|x, y| x.abs() <= 4.0 && y.abs() <= 1.0);
        let f = r.ellipse().unwrap();
        assert!((f.ratio - 4.0).abs() < 0.03, "R = {}", f.ratio);
        assert!(f.angle_deg.abs() < 0.1 || (f.angle_deg - 180.0).abs() < 0.1);
        assert!((f.a - 8.0 / 3f64.sqrt()).abs() < 0.02, "{f:?}");
    }

    #[test]
    fn closing_fills_the_gaps_of_a_ring_of_disks() {
        // 24 disks of radius 0.3 on a circle of radius 3: neighbours are
        // 2·3·sin(π/24) = 0.78 apart, gaps of 0.18 = 9 pixels.
        let disks: Vec<(f64, f64, f64)> = (0..24)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 24.0;
                (3.0 * t.cos(), 3.0 * t.sin(), 0.3)
            })
            .collect();
        let mut r = raster();
        r.fill_disks(&disks);
        assert_eq!(r.regions(), 24, "separate disks before closing");
        let closed = r.closed(8);
        assert_eq!(closed.regions(), 1, "one connected ring after closing");
        assert!(closed.count() > r.count());
        let f = closed.ellipse().unwrap();
        assert!((f.ratio - 1.0).abs() < 0.02, "R = {}", f.ratio);
        // The hole in the middle (radius ≈ 2.7) is far wider than the
        // closing: the ring stays a ring.
        let (w, h) = closed.image.dimensions();
        assert_eq!(closed.image.get_pixel(w / 2, h / 2).0[0], 0);
    }

    #[test]
    fn a_drifted_disk_does_not_bend_the_body() {
        // A body of R = 3 at 30° plus one small disk far off its axis: the
        // largest region alone is fitted.
        let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let mut r = raster();
        r.fill(|x, y| {
            let (u, v) = (x * c + y * sn, -x * sn + y * c);
            (u / 3.0).powi(2) + v * v <= 1.0 || (x + 3.5).powi(2) + (y - 3.5).powi(2) <= 0.25
        });
        assert_eq!(r.regions(), 2);
        let all = r.ellipse().unwrap();
        let body = r.largest_region();
        assert_eq!(body.regions(), 1);
        let f = body.ellipse().unwrap();
        assert!(
            (f.ratio - 3.0).abs() < 0.02 && (f.angle_deg - 30.0).abs() < 0.2,
            "{f:?}"
        );
        assert!(
            (all.ratio - 3.0).abs() > 0.1,
            "the stray disk moves the fit of all pixels: {all:?}"
        );
    }
}
