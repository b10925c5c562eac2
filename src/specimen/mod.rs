//! The specimen: sphere centres on a regular lattice, their (grown) radius,
//! and the bonds between touching spheres. Nothing here knows about forces.

pub mod bonds;
pub mod lattice;

pub use lattice::Packing;

use crate::error::{check_range, Error, Result};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Index of a particle in [`Specimen::positions`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ParticleId(pub u32);

impl ParticleId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Index of a bond in [`Specimen::bonds`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct BondId(pub u32);

/// A bond between particles `i` and `j` (i ≤ j). `r0` is the reference
/// branch vector x_j − x_i \[m\]; in a periodic cell it includes the image
/// shift, so the same bond type serves finite and periodic specimens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bond {
    pub i: ParticleId,
    pub j: ParticleId,
    pub r0: Vector3<f64>,
}

impl Bond {
    pub fn new(i: ParticleId, j: ParticleId, r0: Vector3<f64>) -> Self {
        Bond { i, j, r0 }
    }
    /// Reference centre distance δ \[m\].
    pub fn length0(&self) -> f64 {
        self.r0.norm()
    }
}

/// Geometry of a specimen, as given in the experiment file. Defaults are the
/// paper's: a 10 mm BCC cube of R = 0.3 mm spheres (5,488 of them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpecimenParams {
    /// Packing: "sc", "bcc", "fcc" or "hcp" (HCP: ideal c/a, c-axis along z).
    pub packing: Packing,
    /// Particle radius before growth \[m\]; neighbouring centres sit at 2R.
    pub radius_m: f64,
    /// Box length L0 along the loading axis x \[m\].
    pub length_m: f64,
    /// Box width D0 along y and z \[m\].
    pub width_m: f64,
    /// Particle overlap by eq. 3, (2R − δ)/(2R) as a fraction in [0, 0.3):
    /// radii grow to R/(1 − overlap), centres stay.
    pub overlap: f64,
    /// Particle density [kg/m³] (Table 1: 1100).
    pub density_kg_m3: f64,
    /// Relative tolerance of bond detection: pairs with δ ≤ 2R(1 + tol) bond.
    pub bond_tolerance: f64,
}

impl Default for SpecimenParams {
    fn default() -> Self {
        SpecimenParams {
            packing: Packing::Bcc,
            radius_m: 3e-4,
            length_m: 0.01,
            width_m: 0.01,
            overlap: 0.0,
            density_kg_m3: 1100.0,
            bond_tolerance: 1e-6,
        }
    }
}

impl SpecimenParams {
    /// Refuses any field outside its allowed range, naming it.
    pub fn validate(&self) -> Result<()> {
        self.validate_lattice()?;
        self.validate_box()
    }

    /// The fields that define the lattice (all but the box size).
    pub fn validate_lattice(&self) -> Result<()> {
        // Any consistent unit system (the library is unit-free; tested):
        // magnitudes that keep every derived quantity far from overflow
        // and denormals. Experiment files are SI: see `check_si`.
        check_range("specimen.radius_m", self.radius_m, 1e-30, 1e30, "m")?;
        check_range(
            "specimen.density_kg_m3",
            self.density_kg_m3,
            1e-30,
            1e30,
            "kg/m3",
        )?;
        if !(self.overlap.is_finite() && (0.0..0.3).contains(&self.overlap)) {
            return Err(Error::invalid(
                "specimen.overlap",
                self.overlap,
                "[0, 0.3) (a fraction, not %)",
            ));
        }
        if !(self.bond_tolerance.is_finite() && (0.0..=0.1).contains(&self.bond_tolerance)) {
            return Err(Error::invalid(
                "specimen.bond_tolerance",
                self.bond_tolerance,
                "[0, 0.1]",
            ));
        }
        Ok(())
    }

    /// The physical ranges of SI inputs (experiment files, CLI flags):
    /// R from 1 µm to 1 m, density from 1 to 1e5 kg/m³.
    pub fn check_si(&self) -> Result<()> {
        check_range("specimen.radius_m", self.radius_m, 1e-6, 1.0, "m")?;
        check_range(
            "specimen.density_kg_m3",
            self.density_kg_m3,
            1.0,
            1e5,
            "kg/m3",
        )
    }

    /// The box must hold at least two cells in every direction.
    pub fn validate_box(&self) -> Result<()> {
        let cell = self.packing.cell(self.radius_m);
        // At most 10^5 radii per edge: beyond that the particle count alone
        // overflows any machine (the memory estimate refuses far sooner).
        let max = 1e5 * self.radius_m;
        for (field, v) in [
            ("specimen.length_m", self.length_m),
            ("specimen.width_m", self.width_m),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max * (1.0 + 1e-12)) {
                return Err(Error::invalid(
                    field,
                    crate::error::num(v),
                    &format!(
                        "more than 0 and at most 1e5 radii: {max:.4e} m for radius_m = {:e} [m]",
                        self.radius_m
                    ),
                ));
            }
        }
        let min_len = 2.0 * cell.x + 2.0 * self.radius_m;
        if self.length_m < min_len {
            return Err(Error::invalid(
                "specimen.length_m",
                self.length_m,
                &format!(
                    ">= {min_len:.4e} (two {} cells plus one diameter)",
                    self.packing
                ),
            ));
        }
        let min_w = 2.0 * cell.y.max(cell.z) + 2.0 * self.radius_m;
        if self.width_m < min_w {
            return Err(Error::invalid(
                "specimen.width_m",
                self.width_m,
                &format!(
                    ">= {min_w:.4e} (two {} cells plus one diameter)",
                    self.packing
                ),
            ));
        }
        Ok(())
    }

    /// Particles and bonds of the finite specimen, before it is built: box
    /// volume over the volume per site (an upper bound: sites must also
    /// fit one radius in from each face) and half the coordination per
    /// particle (BCC's second neighbours bond beyond 13.4 % overlap).
    pub fn estimated_counts(&self) -> (usize, usize) {
        let v = self.length_m * self.width_m * self.width_m;
        let n = (v / self.packing.volume_per_site(self.radius_m)).ceil();
        let z = self.packing.coordination() as f64 * if self.overlap > 0.13 { 1.75 } else { 1.0 };
        (n as usize, (0.5 * z * n) as usize)
    }

    /// Radius after growth for the requested overlap (eq. 3 with δ = 2R).
    pub fn grown_radius(&self) -> f64 {
        self.radius_m / (1.0 - self.overlap)
    }

    /// Bond cutoff distance: 2 × grown radius × (1 + tolerance).
    pub fn cutoff(&self) -> f64 {
        2.0 * self.grown_radius() * (1.0 + self.bond_tolerance)
    }
}

/// A bonded assembly of mono-sized spheres.
#[derive(Debug, Clone)]
pub struct Specimen {
    pub params: SpecimenParams,
    /// Reference sphere centres \[m\].
    pub positions: Vec<Vector3<f64>>,
    /// Bonds sorted by (i, j).
    pub bonds: Vec<Bond>,
    /// Edge lengths of the periodic box, for a periodic cell; None if finite.
    pub periodic: Option<Vector3<f64>>,
}

impl Specimen {
    /// The finite specimen: the box L0 × D0 × D0 filled with the packing.
    pub fn build(params: &SpecimenParams) -> Result<Specimen> {
        params.validate()?;
        // The specimen alone (centres, bonds, the cell grid of the search:
        // ~150 bytes per particle and bond) must fit; the solvers check
        // their own, larger needs (solver::memory) before they start.
        let (n, b) = params.estimated_counts();
        let need = 150.0 * (n + b) as f64;
        // Small specimens (the sweeps build hundreds) skip the look-up.
        let avail = (need > crate::machine::CHECK_ABOVE_BYTES)
            .then(crate::machine::available_memory_bytes)
            .flatten();
        if let Some(avail) = avail {
            if need > 0.5 * avail {
                return Err(Error::invalid(
                    "specimen (length_m, width_m, radius_m)",
                    format!("about {n} particles and {b} bonds"),
                    &format!(
                        "a specimen that fits in memory: building it alone needs about {}, the machine has {} available",
                        crate::machine::gib(need),
                        crate::machine::gib(avail)
                    ),
                ));
            }
        }
        let size = Vector3::new(params.length_m, params.width_m, params.width_m);
        let positions = lattice::fill_box(params.packing, params.radius_m, size);
        let bonds = bonds::detect(&positions, params.cutoff());
        Ok(Specimen {
            params: params.clone(),
            positions,
            bonds,
            periodic: None,
        })
    }

    /// A periodic cell of `cells` conventional cells per direction: the
    /// infinite lattice with no surfaces. Box sizes of the params are ignored.
    pub fn build_periodic(params: &SpecimenParams, cells: usize) -> Result<Specimen> {
        params.validate_lattice()?;
        if cells == 0 {
            return Err(Error::invalid("periodic.cells", cells, ">= 1"));
        }
        let mut p = params.clone();
        let cell = params.packing.cell(params.radius_m);
        p.length_m = cell.x * cells as f64;
        p.width_m = cell.y * cells as f64;
        let size = cell * cells as f64;
        let basis = params.packing.basis();
        let mut positions = Vec::new();
        for kz in 0..cells {
            for ky in 0..cells {
                for kx in 0..cells {
                    for f in &basis {
                        let frac = Vector3::new(kx as f64 + f.x, ky as f64 + f.y, kz as f64 + f.z);
                        positions.push(frac.component_mul(&cell));
                    }
                }
            }
        }
        let bonds = bonds::detect_periodic(&positions, size, params.cutoff());
        Ok(Specimen {
            params: p,
            positions,
            bonds,
            periodic: Some(size),
        })
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The largest edge of the specimen's bounding box (of the periodic
    /// box for a cell) \[m\]: no particle of a quasi-static test moves this far.
    pub fn extent(&self) -> f64 {
        if let Some(b) = self.periodic {
            return b.max();
        }
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &self.positions {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (hi - lo).max().max(2.0 * self.radius())
    }

    /// Grown particle radius R \[m\].
    pub fn radius(&self) -> f64 {
        self.params.grown_radius()
    }

    /// Mean coordination number 2·bonds/N (the paper's Fig. 5c).
    pub fn coordination(&self) -> f64 {
        2.0 * self.bonds.len() as f64 / self.len().max(1) as f64
    }

    /// Number of bonds of each particle.
    pub fn bond_counts(&self) -> Vec<usize> {
        let mut n = vec![0usize; self.len()];
        for b in &self.bonds {
            n[b.i.index()] += 1;
            n[b.j.index()] += 1;
        }
        n
    }

    /// Mass of one sphere \[kg\] (grown radius, so overlapped mass counts twice,
    /// as in PFC).
    pub fn particle_mass(&self) -> f64 {
        let r = self.radius();
        self.params.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }
}
