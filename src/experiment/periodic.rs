//! The periodic cell: the infinite lattice with no surfaces. Its 6×6
//! stiffness is computed from the bond law's own tangent (not from the
//! closed forms of `theory`, which it is tested against): the Hessian of the
//! cell's energy in the particles' displacements and rotations and the six
//! macroscopic strains, with the internal degrees of freedom condensed
//! (C = (K_εε − K_εq K_qq⁺ K_qε)/V), which is the internal relaxation HCP needs.

use crate::error::{Error, Result};
use crate::law::BondLaw;
use crate::solver::{State, System};
use crate::specimen::{Specimen, SpecimenParams};
use crate::theory::{self, pseudo_inverse, Stiffness, Uniaxial};
use nalgebra::{DMatrix, SMatrix};
use serde::Serialize;

/// E, ν and the stiffness of the infinite lattice.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodicResult {
    /// E along x [Pa].
    pub young_modulus_pa: f64,
    /// Mean of the two lateral Poisson's ratios for loading along x.
    pub poisson_ratio: f64,
    pub poisson_ratio_y: f64,
    pub poisson_ratio_z: f64,
    /// 6×6 stiffness, Voigt order (xx, yy, zz, yz, xz, xy), engineering shear [Pa].
    pub stiffness_voigt_pa: [[f64; 6]; 6],
    /// Particles and bonds of the periodic cell.
    pub particles: usize,
    pub bonds: usize,
    pub coordination: f64,
    /// Conventional cells per edge of the periodic box.
    pub cells: usize,
    #[serde(skip)]
    pub stiffness: Stiffness,
}

/// The infinite lattice's stiffness from the exact theory, with the law's
/// small-strain kn and ks; refuses a lattice with a zero-energy strain mode.
pub fn check_lattice_stable(params: &SpecimenParams, law: &dyn BondLaw) -> Result<Stiffness> {
    let r = params.grown_radius();
    let phys = law.physics(r, 2.0 * params.radius_m);
    let (kn, ks) = law.small_strain_stiffness(&phys);
    let (c, _) =
        theory::lattice_stiffness(params.packing, params.radius_m, params.cutoff(), kn, ks);
    c.check_stable().map_err(|e| match e {
        Error::UnstableLattice(m) => Error::UnstableLattice(format!(
            "{} packing with kn = {kn:.4e} N/m, ks = {ks:.4e} N/m (kn/ks = {}): {m}",
            params.packing,
            kn / ks
        )),
        other => other,
    })?;
    Ok(c)
}

/// Stiffness of the periodic cell of `cells`³ conventional cells.
pub fn run(params: &SpecimenParams, law: &dyn BondLaw, cells: usize) -> Result<PeriodicResult> {
    let specimen = Specimen::build_periodic(params, cells)?;
    let system = System::new(&specimen, law);
    let n = specimen.len();
    let state = State::reference(n);
    let responses = system.responses(&state, true);
    let ell = specimen.radius();
    let nq = 6 * n;
    let mut k = DMatrix::<f64>::zeros(nq + 6, nq + 6);
    for (bond, resp) in specimen.bonds.iter().zip(&responses) {
        let (i, j) = (bond.i.index(), bond.j.index());
        let d = bond.r0;
        // q_bond (12) → local unknowns (the two particles' 12, then the 6
        // macroscopic strains); the strain enters r = (I + ε) r0 + u_j − u_i
        // exactly as a displacement of j by ε r0.
        let mut t = SMatrix::<f64, 12, 18>::zeros();
        for a in 0..6 {
            let s = if a < 3 { 1.0 } else { 1.0 / ell };
            t[(a, a)] = s;
            t[(6 + a, 6 + a)] = s;
        }
        let be = SMatrix::<f64, 3, 6>::new(
            d.x,
            0.0,
            0.0,
            0.0,
            0.5 * d.z,
            0.5 * d.y, //
            0.0,
            d.y,
            0.0,
            0.5 * d.z,
            0.0,
            0.5 * d.x, //
            0.0,
            0.0,
            d.z,
            0.5 * d.y,
            0.5 * d.x,
            0.0,
        );
        for a in 0..3 {
            for c in 0..6 {
                t[(6 + a, 12 + c)] = be[(a, c)];
            }
        }
        let local = t.transpose() * resp.hess * t;
        let global = |l: usize| match l {
            0..=5 => 6 * i + l,
            6..=11 => 6 * j + l - 6,
            _ => nq + l - 12,
        };
        for a in 0..18 {
            for c in 0..18 {
                k[(global(a), global(c))] += local[(a, c)];
            }
        }
    }
    let volume = {
        let s = specimen.periodic.expect("periodic specimen");
        s.x * s.y * s.z
    };
    let kqq = k.view((0, 0), (nq, nq)).into_owned();
    let kqe = k.view((0, nq), (nq, 6)).into_owned();
    let kee = k.view((nq, nq), (6, 6)).into_owned();
    let c = (kee - kqe.transpose() * pseudo_inverse(&kqq) * kqe) / volume;
    let voigt = SMatrix::<f64, 6, 6>::from_iterator(c.iter().cloned());
    let stiffness = Stiffness {
        voigt: 0.5 * (voigt + voigt.transpose()),
    };
    stiffness.check_stable().map_err(|e| match e {
        Error::UnstableLattice(m) => {
            Error::UnstableLattice(format!("{} periodic cell: {m}", params.packing))
        }
        other => other,
    })?;
    let Uniaxial {
        young_modulus_pa,
        poisson_ratio_1,
        poisson_ratio_2,
    } = stiffness.uniaxial_x()?;
    let mut arr = [[0.0; 6]; 6];
    for (a, row) in arr.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = stiffness.voigt[(a, b)];
        }
    }
    Ok(PeriodicResult {
        young_modulus_pa,
        poisson_ratio: 0.5 * (poisson_ratio_1 + poisson_ratio_2),
        poisson_ratio_y: poisson_ratio_1,
        poisson_ratio_z: poisson_ratio_2,
        stiffness_voigt_pa: arr,
        particles: n,
        bonds: specimen.bonds.len(),
        coordination: specimen.coordination(),
        cells,
        stiffness,
    })
}
