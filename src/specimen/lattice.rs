//! Lattice sites of the four regular packings, in their conventional
//! orthorhombic cells with the cube axes (HCP: a along x, c along z).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The regular packings of mono-sized spheres the paper compares (plus SC).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Packing {
    /// Simple cubic: 6 neighbours, packing fraction π/6.
    Sc,
    /// Body-centred cubic: 8 neighbours along the body diagonals, 0.68.
    #[default]
    Bcc,
    /// Face-centred cubic: 12 neighbours, 0.74.
    Fcc,
    /// Hexagonal close-packed with the ideal c/a = √(8/3): 12 neighbours, 0.74.
    Hcp,
}

impl Packing {
    pub const ALL: [Packing; 4] = [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp];

    /// Lowercase name as used in experiment files and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Packing::Sc => "sc",
            Packing::Bcc => "bcc",
            Packing::Fcc => "fcc",
            Packing::Hcp => "hcp",
        }
    }

    pub fn parse(s: &str) -> Option<Packing> {
        Packing::ALL
            .into_iter()
            .find(|p| p.name() == s.to_ascii_lowercase())
    }

    /// Nearest-neighbour (touching) distance is 2R; this is the cubic lattice
    /// constant a (HCP: the in-plane a) for spheres of radius `r` that touch.
    pub fn lattice_constant(self, r: f64) -> f64 {
        match self {
            Packing::Sc => 2.0 * r,
            Packing::Bcc => 4.0 * r / 3f64.sqrt(),
            Packing::Fcc => 2.0 * 2f64.sqrt() * r,
            Packing::Hcp => 2.0 * r,
        }
    }

    /// Edge lengths of the conventional orthorhombic cell.
    pub fn cell(self, r: f64) -> Vector3<f64> {
        let a = self.lattice_constant(r);
        match self {
            Packing::Hcp => Vector3::new(a, 3f64.sqrt() * a, a * (8.0f64 / 3.0).sqrt()),
            _ => Vector3::new(a, a, a),
        }
    }

    /// Sites of the conventional cell in fractional coordinates.
    pub fn basis(self) -> Vec<Vector3<f64>> {
        let v = Vector3::new;
        match self {
            Packing::Sc => vec![v(0.0, 0.0, 0.0)],
            Packing::Bcc => vec![v(0.0, 0.0, 0.0), v(0.5, 0.5, 0.5)],
            Packing::Fcc => vec![
                v(0.0, 0.0, 0.0),
                v(0.5, 0.5, 0.0),
                v(0.5, 0.0, 0.5),
                v(0.0, 0.5, 0.5),
            ],
            Packing::Hcp => vec![
                v(0.0, 0.0, 0.0),
                v(0.5, 0.5, 0.0),
                v(0.5, 1.0 / 6.0, 0.5),
                v(0.0, 2.0 / 3.0, 0.5),
            ],
        }
    }

    /// Nearest-neighbour count of the infinite lattice at zero overlap.
    pub fn coordination(self) -> usize {
        match self {
            Packing::Sc => 6,
            Packing::Bcc => 8,
            Packing::Fcc | Packing::Hcp => 12,
        }
    }

    /// Volume of the lattice per site: the volume each particle represents
    /// in a stress average (the exact porosity correction of a lattice).
    pub fn volume_per_site(self, r: f64) -> f64 {
        let c = self.cell(r);
        c.x * c.y * c.z / self.basis().len() as f64
    }

    /// Spacing of the lattice planes normal to x (one layer of sites each).
    pub fn layer_spacing_x(self, r: f64) -> f64 {
        let a = self.lattice_constant(r);
        match self {
            Packing::Sc => a,
            _ => a / 2.0,
        }
    }
}

impl std::fmt::Display for Packing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Sites of `packing` whose spheres of radius `r` lie inside the box
/// `[0, size]`, lattice origin at (r, r, r). Ordered z, then y, then x, so
/// the ordering is deterministic and spatially local.
pub fn fill_box(packing: Packing, r: f64, size: Vector3<f64>) -> Vec<Vector3<f64>> {
    let cell = packing.cell(r);
    let basis = packing.basis();
    let eps = 1e-9 * r;
    let lo = Vector3::repeat(r);
    let hi = size - Vector3::repeat(r);
    let n = |k: usize| ((size[k] / cell[k]).ceil() as i64) + 1;
    let mut sites = Vec::new();
    for kz in 0..n(2) {
        for ky in 0..n(1) {
            for kx in 0..n(0) {
                for f in &basis {
                    let p = lo
                        + Vector3::new(
                            (kx as f64 + f.x) * cell.x,
                            (ky as f64 + f.y) * cell.y,
                            (kz as f64 + f.z) * cell.z,
                        );
                    if (0..3).all(|k| p[k] >= lo[k] - eps && p[k] <= hi[k] + eps) {
                        sites.push(p);
                    }
                }
            }
        }
    }
    sites.sort_by(|a, b| {
        (a.z, a.y, a.x)
            .partial_cmp(&(b.z, b.y, b.x))
            .expect("finite coordinates")
    });
    sites
}
