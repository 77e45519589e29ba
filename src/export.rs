//! `clathrate export`: a checkpoint as VTK XML PolyData for ParaView (as
//! YADE's and LAMMPS's users open their samples), and its telemetry as CSV.
//!
//! - `<id>-particles.vtp`: one vertex per particle at its centre (z = 0),
//!   point data `id`, `kind` (0 sediment, 1 hydrate, 2 methane), `radius`
//!   (m), `velocity` (m/s), `omega` (rad/s), `body` (clump index, −1 for a
//!   free disk), `fixed`, `force` (N/m: resultant of the stored pair-contact
//!   and bond forces and the wall normal forces of the last step).
//!   ParaView draws disks with the Glyph filter scaled by `radius`.
//! - `<id>-contacts.vtp`: one line per pair contact or bond, centre to
//!   centre, cell data `normal_force` (N/m, compression positive),
//!   `shear_force` (N/m), `bonded` (1 for an intact bond).
//! - `<id>-telemetry.csv`: the scalar records of the run that made the
//!   checkpoint, one row per record.
//!
//! ASCII, so a diff or grep works on it; floats are written with Rust's
//! shortest round-trip form, so the values read back exactly.

use crate::model::{Axis, Scene};
use crate::telemetry::ScalarRecord;
use anyhow::{Context, Result};
use nalgebra::Vector2;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Per-particle resultant of the stored contact forces of the last step.
pub fn contact_forces(scene: &Scene) -> Vec<Vector2<f64>> {
    let p = &scene.particles;
    let mut f = vec![Vector2::zeros(); p.len()];
    // F_i = −F_n n + F_s t, F_j = −F_i (n from i to j, t = perp(n)).
    let mut pair = |i: usize, j: usize, fn_: f64, fs: f64| {
        let d = p.pos[j] - p.pos[i];
        let norm = d.norm();
        if norm > 0.0 {
            let n = d / norm;
            let t = Vector2::new(-n.y, n.x);
            let fi = -fn_ * n + fs * t;
            f[i] += fi;
            f[j] -= fi;
        }
    };
    for c in &scene.contacts.pairs {
        pair(c.i as usize, c.j as usize, c.fn_, c.fs);
    }
    for b in &scene.bonds {
        pair(b.i as usize, b.j as usize, b.fn_, b.fs);
    }
    for c in &scene.contacts.walls {
        let w = &scene.walls.walls[c.w as usize];
        let push = c.fn_ * w.inward();
        match w.axis {
            Axis::X => f[c.i as usize].x += push,
            Axis::Y => f[c.i as usize].y += push,
        }
    }
    f
}

fn array<T: std::fmt::Display>(
    out: &mut String,
    ty: &str,
    name: &str,
    comps: usize,
    v: impl Iterator<Item = T>,
) {
    let _ = write!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">\n         "
    );
    for x in v {
        let _ = write!(out, " {x}");
    }
    out.push_str("\n        </DataArray>\n");
}

/// The file header, the piece with its counts and the particle centres as
/// its points (both files share them).
fn piece_with_points(scene: &Scene, verts: usize, lines: usize) -> String {
    let p = &scene.particles;
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"{lines}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">",
        p.len()
    );
    s.push_str("      <Points>\n");
    array(
        &mut s,
        "Float64",
        "Points",
        3,
        p.pos.iter().flat_map(|c| [c.x, c.y, 0.0]),
    );
    s.push_str("      </Points>\n");
    s
}

/// The particles as a PolyData of vertices.
pub fn particles_vtp(scene: &Scene) -> String {
    let p = &scene.particles;
    let n = p.len();
    let force = contact_forces(scene);
    let mut s = piece_with_points(scene, n, 0);
    s.push_str("      <Verts>\n");
    array(&mut s, "Int64", "connectivity", 1, 0..n as i64);
    array(&mut s, "Int64", "offsets", 1, 1..=n as i64);
    s.push_str("      </Verts>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    array(&mut s, "UInt32", "id", 1, p.id.iter());
    array(
        &mut s,
        "Int32",
        "kind",
        1,
        p.kind.iter().map(|k| k.index() as i32),
    );
    array(&mut s, "Float64", "radius", 1, p.radius.iter());
    array(
        &mut s,
        "Float64",
        "velocity",
        3,
        p.vel.iter().flat_map(|v| [v.x, v.y, 0.0]),
    );
    array(&mut s, "Float64", "omega", 1, p.omega.iter());
    array(
        &mut s,
        "Int64",
        "body",
        1,
        p.clump.iter().map(|c| c.map_or(-1, |b| b as i64)),
    );
    array(
        &mut s,
        "UInt8",
        "fixed",
        1,
        p.fixed.iter().map(|&f| f as u8),
    );
    array(
        &mut s,
        "Float64",
        "force",
        3,
        force.iter().flat_map(|f| [f.x, f.y, 0.0]),
    );
    s.push_str("      </PointData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}

/// Pair contacts and bonds as a PolyData of lines.
pub fn contacts_vtp(scene: &Scene) -> String {
    // One line per pair; a bond and the contact of the same pair are one
    // line carrying the bond's forces.
    let mut lines: BTreeMap<(u32, u32), (f64, f64, u8)> = BTreeMap::new();
    for c in &scene.contacts.pairs {
        lines.insert((c.i, c.j), (c.fn_, c.fs, 0));
    }
    for b in &scene.bonds {
        lines.insert((b.i, b.j), (b.fn_, b.fs, 1));
    }
    let m = lines.len();
    let mut s = piece_with_points(scene, 0, m);
    s.push_str("      <Lines>\n");
    array(
        &mut s,
        "Int64",
        "connectivity",
        1,
        lines.keys().flat_map(|&(i, j)| [i as i64, j as i64]),
    );
    array(&mut s, "Int64", "offsets", 1, (1..=m as i64).map(|k| 2 * k));
    s.push_str("      </Lines>\n      <CellData Scalars=\"normal_force\">\n");
    array(
        &mut s,
        "Float64",
        "normal_force",
        1,
        lines.values().map(|v| v.0),
    );
    array(
        &mut s,
        "Float64",
        "shear_force",
        1,
        lines.values().map(|v| v.1),
    );
    array(&mut s, "UInt8", "bonded", 1, lines.values().map(|v| v.2));
    s.push_str("      </CellData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}

/// Scalar telemetry as CSV with a header row.
pub fn scalars_csv(records: &[ScalarRecord]) -> String {
    let mut s = String::from("step,time_s,kinetic_energy_J_per_m,unbalanced_ratio,stress_left_Pa,stress_right_Pa,stress_bottom_Pa,stress_top_Pa,porosity,void_ratio,pair_contacts,wall_contacts\n");
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.step,
            r.time,
            r.kinetic_energy,
            r.unbalanced_ratio,
            r.stress_left,
            r.stress_right,
            r.stress_bottom,
            r.stress_top,
            r.porosity,
            r.void_ratio,
            r.pair_contacts,
            r.wall_contacts
        );
    }
    s
}

/// Write the files into `dir` (created): particles, contacts and — where
/// the checkpoint has telemetry (`records`) — its time series; returns
/// their paths.
pub fn export(
    scene: &Scene,
    records: Option<&[ScalarRecord]>,
    id: &str,
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = &id[..id.len().min(12)];
    let mut files = vec![
        (format!("{stem}-particles.vtp"), particles_vtp(scene)),
        (format!("{stem}-contacts.vtp"), contacts_vtp(scene)),
    ];
    if let Some(records) = records {
        files.push((format!("{stem}-telemetry.csv"), scalars_csv(records)));
    }
    let mut out = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        crate::pipeline::cache::atomic_write(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}
