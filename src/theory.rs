//! Exact elasticity of the infinite bonded lattice.
//!
//! Derivation (small strain). A bond with reference branch vector d = L0 n
//! between sites s and s' stores ½ Δᵀ(kn n nᵀ + ks P)Δ, where Δ = ε d + u_s'
//! − u_s − (θ_s + θ_s') × d/2 is the relative displacement at the contact
//! point (P = I − n nᵀ; the rotation term is normal to n). Under a uniform
//! strain ε the energy density is W = (1/V) Σ_bonds of that.
//!
//! Bravais lattices (SC, BCC, FCC): every site is a centre of inversion, so
//! the net force and, because the bond fabric Σ d⊗d is isotropic, the net
//! torque vanish at u = θ = 0: the affine (Cauchy-Born) field is exact and
//! C_ijkl = (L0²/V) Σ_b [(kn − ks) n_i n_j n_k n_l + ks sym(δ_ik n_j n_l)],
//! which gives the closed forms of [`cubic_closed_form`]:
//! - SC  (a = 2R):      C11 = kn/a,            C12 = 0,             C44 = ks/(2a)
//! - BCC (a = 4R/√3):   C11 = 2(kn + 2ks)/(3a), C12 = 2(kn − ks)/(3a), C44 = (2kn + ks)/(3a)
//! - FCC (a = 2√2 R):   C11 = 2(kn + ks)/a,     C12 = (kn − ks)/a,     C44 = (kn + ks)/a
//!
//! so along \[100\]: ν = C12/(C11 + C12) = (kn − ks)/(2kn + ks) (BCC), (kn −
//! ks)/(3kn + ks) (FCC), 0 (SC); E = 6 kn ks/(a(2kn + ks)) (BCC),
//! 4kn(kn + 3ks)/(a(3kn + ks)) (FCC), kn/a (SC). BCC with ks = 0 has C11 =
//! C12 and SC with ks = 0 has C44 = 0: both are mechanisms.
//!
//! HCP has two sites per primitive cell and is not centrosymmetric about a
//! site: the sub-lattices shift and the particles rotate under strain.
//! [`lattice_stiffness`] condenses those internal degrees of freedom
//! exactly: C = (K_εε − K_εq K_qq⁺ K_qε)/V over one conventional cell, with
//! K_qq⁺ the pseudo-inverse (its null space, rigid translations and gear
//! rotations, is not loaded by a strain).
//!
//! A law with a star term (a volumetric multibody term, `law::star`) adds,
//! on these lattices whose stars are isotropic, an extra normal stiffness
//! and λ_v δ_ij δ_kl ([`LatticeBond`]): C11, C12 += λ_v, C44 unchanged. The
//! volumetric part does not couple to HCP's internal shift (each site's
//! neighbours sum to zero), so the condensation stays exact.

use crate::error::{Error, Result};
use crate::physics::LatticeBond;
use crate::specimen::{Packing, SpecimenParams};
use nalgebra::{DMatrix, Matrix3, Matrix6, SMatrix, Vector3, Vector6};

/// 6×6 stiffness in Voigt order (xx, yy, zz, yz, xz, xy), engineering shear
/// strains, in Pa.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiffness {
    pub voigt: Matrix6<f64>,
}

/// Voigt stress vector of a unit uniaxial stress along `d`.
fn uniaxial_voigt(d: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(
        d.x * d.x,
        d.y * d.y,
        d.z * d.z,
        d.y * d.z,
        d.x * d.z,
        d.x * d.y,
    )
}

/// Elastic response to a uniaxial stress along one direction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Uniaxial {
    /// Young's modulus along the loading direction \[Pa\].
    pub young_modulus_pa: f64,
    /// ν to the first lateral direction (y for loading along x).
    pub poisson_ratio_1: f64,
    /// ν to the second lateral direction (z for loading along x).
    pub poisson_ratio_2: f64,
}

impl Stiffness {
    /// Compliance S = C⁻¹, or the unstable mode when C is singular.
    pub fn compliance(&self) -> Result<Matrix6<f64>> {
        self.check_stable()?;
        self.voigt
            .try_inverse()
            .ok_or_else(|| Error::UnstableLattice("stiffness matrix is singular".into()))
    }

    /// Refuses a stiffness with a zero or negative strain-energy mode and
    /// names the mode. Eigenvalues are taken in Mandel form (shear × √2) so
    /// that they are the energies of unit-norm strains.
    pub fn check_stable(&self) -> Result<()> {
        let t = Matrix6::from_diagonal(&Vector6::new(
            1.0,
            1.0,
            1.0,
            0.5f64.sqrt(),
            0.5f64.sqrt(),
            0.5f64.sqrt(),
        ));
        let m = t * self.voigt * t;
        let eig = m.symmetric_eigen();
        let max = eig.eigenvalues.iter().cloned().fold(0.0f64, f64::max);
        let (k, min) =
            eig.eigenvalues
                .iter()
                .cloned()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (k, v)| if v < acc.1 { (k, v) } else { acc },
                );
        if max <= 0.0 || min <= 1e-9 * max {
            let v = eig.eigenvectors.column(k);
            let normal = v.rows(0, 3).norm();
            let shear = v.rows(3, 3).norm();
            let trace = v[0] + v[1] + v[2];
            let kind = if shear > normal {
                "a shear strain (C44-type, e.g. ε_xy) costs no energy"
            } else if trace.abs() < 1e-6 {
                "a volume-preserving normal strain (e.g. ε_xx = −ε_yy; C11 = C12) costs no energy"
            } else {
                "a normal strain costs no energy"
            };
            return Err(Error::UnstableLattice(format!(
                "{kind}: strain-energy eigenvalue {min:.3e} Pa vs largest {max:.3e} Pa, mode (xx, yy, zz, yz, xz, xy) = ({:.3}, {:.3}, {:.3}, {:.3}, {:.3}, {:.3})",
                v[0], v[1], v[2], v[3], v[4], v[5]
            )));
        }
        Ok(())
    }

    /// E along `dir` and ν to the two lateral directions `lat1`, `lat2`.
    pub fn uniaxial(
        &self,
        dir: Vector3<f64>,
        lat1: Vector3<f64>,
        lat2: Vector3<f64>,
    ) -> Result<Uniaxial> {
        let s = self.compliance()?;
        let sd = uniaxial_voigt(&dir.normalize());
        let strain = s * sd;
        // Normal strain along m from engineering Voigt strains.
        let along = |m: &Vector3<f64>| {
            let m = m.normalize();
            m.x * m.x * strain[0]
                + m.y * m.y * strain[1]
                + m.z * m.z * strain[2]
                + m.y * m.z * strain[3]
                + m.x * m.z * strain[4]
                + m.x * m.y * strain[5]
        };
        let e_dd = along(&dir);
        Ok(Uniaxial {
            young_modulus_pa: 1.0 / e_dd,
            poisson_ratio_1: -along(&lat1) / e_dd,
            poisson_ratio_2: -along(&lat2) / e_dd,
        })
    }

    /// Loading along x, lateral y and z: the paper's test.
    pub fn uniaxial_x(&self) -> Result<Uniaxial> {
        self.uniaxial(Vector3::x(), Vector3::y(), Vector3::z())
    }
}

/// How far a lattice is from isotropic: E and ν along the cube's \[100\],
/// \[110\] and \[111\], and the moduli ratios that summarise it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Directional {
    pub along_100: Uniaxial,
    /// Loading along \[110\]: ν to \[001\] (`poisson_ratio_1`) and to [1-10].
    pub along_110: Uniaxial,
    /// Loading along \[111\]: ν to [1-10] and to [11-2] (equal for cubic).
    pub along_111: Uniaxial,
    /// Zener ratio 2 C44 / (C11 − C12): 1 for an isotropic solid.
    pub zener_ratio: f64,
    /// Voigt-average bulk over shear modulus K/G (5/3 at ν = 1/4, → ∞ as ν → 1/2).
    pub bulk_over_shear: f64,
}

impl Stiffness {
    /// E and ν along the three cube directions, the Zener ratio and K/G.
    pub fn directional(&self) -> Result<Directional> {
        let c = &self.voigt;
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let k =
            (c[(0, 0)] + c[(1, 1)] + c[(2, 2)] + 2.0 * (c[(0, 1)] + c[(0, 2)] + c[(1, 2)])) / 9.0;
        let g = (c[(0, 0)] + c[(1, 1)] + c[(2, 2)] - (c[(0, 1)] + c[(0, 2)] + c[(1, 2)])
            + 3.0 * (c[(3, 3)] + c[(4, 4)] + c[(5, 5)]))
            / 15.0;
        Ok(Directional {
            along_100: self.uniaxial_x()?,
            along_110: self.uniaxial(v(1.0, 1.0, 0.0), v(0.0, 0.0, 1.0), v(1.0, -1.0, 0.0))?,
            along_111: self.uniaxial(v(1.0, 1.0, 1.0), v(1.0, -1.0, 0.0), v(1.0, 1.0, -2.0))?,
            zener_ratio: 2.0 * c[(3, 3)] / (c[(0, 0)] - c[(0, 1)]),
            bulk_over_shear: k / g,
        })
    }
}

/// Cubic constants (C11, C12, C44) of the nearest-neighbour bonded SC, BCC
/// or FCC lattice in closed form (see the module docs); None for HCP.
pub fn cubic_closed_form(
    packing: Packing,
    kn: f64,
    ks: f64,
    lattice_constant: f64,
) -> Option<(f64, f64, f64)> {
    let a = lattice_constant;
    match packing {
        Packing::Sc => Some((kn / a, 0.0, ks / (2.0 * a))),
        Packing::Bcc => Some((
            2.0 * (kn + 2.0 * ks) / (3.0 * a),
            2.0 * (kn - ks) / (3.0 * a),
            (2.0 * kn + ks) / (3.0 * a),
        )),
        Packing::Fcc => Some((2.0 * (kn + ks) / a, (kn - ks) / a, (kn + ks) / a)),
        Packing::Hcp => None,
    }
}

/// The lattice theory of a law's nominal bond ([`LatticeBond`], computed
/// once in `physics`): its closed forms and condensed stiffness.
impl LatticeBond {
    /// (C11, C12, C44) of a cubic packing in closed form.
    pub fn cubic(&self, packing: Packing, lattice_constant: f64) -> Option<(f64, f64, f64)> {
        let (c11, c12, c44) =
            cubic_closed_form(packing, self.kn_total(), self.ks, lattice_constant)?;
        Some((c11 + self.star.lambda_pa, c12 + self.star.lambda_pa, c44))
    }

    /// The condensed lattice stiffness ([`lattice_stiffness`]) with the
    /// star term's part, and the coordination.
    pub fn lattice(&self, params: &SpecimenParams) -> (Stiffness, f64) {
        let (mut c, z) = lattice_stiffness(
            params.packing,
            params.radius_m,
            params.cutoff(),
            self.kn_total(),
            self.ks,
        );
        for a in 0..3 {
            for b in 0..3 {
                c.voigt[(a, b)] += self.star.lambda_pa;
            }
        }
        (c, z)
    }
}

/// Cubic stiffness matrix from (C11, C12, C44).
pub fn cubic_matrix(c11: f64, c12: f64, c44: f64) -> Stiffness {
    let mut c = Matrix6::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c[(i, j)] = if i == j { c11 } else { c12 };
        }
        c[(i + 3, i + 3)] = c44;
    }
    Stiffness { voigt: c }
}

/// Bonds of one conventional cell: (site, site', reference branch vector),
/// each directed pair once (so each bond appears twice).
fn cell_bonds(packing: Packing, radius: f64, cutoff: f64) -> Vec<(usize, usize, Vector3<f64>)> {
    let cell = packing.cell(radius);
    let basis: Vec<Vector3<f64>> = packing
        .basis()
        .iter()
        .map(|f| f.component_mul(&cell))
        .collect();
    let reach = |k: usize| (cutoff / cell[k]).ceil() as i64 + 1;
    let mut out = Vec::new();
    for (s, xs) in basis.iter().enumerate() {
        for (t, xt) in basis.iter().enumerate() {
            for i in -reach(0)..=reach(0) {
                for j in -reach(1)..=reach(1) {
                    for k in -reach(2)..=reach(2) {
                        let shift =
                            Vector3::new(i as f64 * cell.x, j as f64 * cell.y, k as f64 * cell.z);
                        let d = xt + shift - xs;
                        let l = d.norm();
                        if l > 1e-12 * radius && l <= cutoff {
                            out.push((s, t, d));
                        }
                    }
                }
            }
        }
    }
    out
}

/// Exact small-strain stiffness of the infinite lattice of `packing`
/// (centres spaced for touching spheres of radius `radius`) with every pair
/// closer than `cutoff` bonded by springs kn, ks, internal degrees of
/// freedom condensed. Also returns the coordination number.
pub fn lattice_stiffness(
    packing: Packing,
    radius: f64,
    cutoff: f64,
    kn: f64,
    ks: f64,
) -> (Stiffness, f64) {
    let cell = packing.cell(radius);
    let volume = cell.x * cell.y * cell.z;
    let nsite = packing.basis().len();
    let bonds = cell_bonds(packing, radius, cutoff);
    // Unknowns: u (3) and θ (3) per site, then the 6 Voigt strains.
    let nq = 6 * nsite;
    let n = nq + 6;
    let mut k = DMatrix::<f64>::zeros(n, n);
    for &(s, t, d) in &bonds {
        let nrm = d.normalize();
        let kb: Matrix3<f64> =
            kn * nrm * nrm.transpose() + ks * (Matrix3::identity() - nrm * nrm.transpose());
        // Δ = B y, B: 3 × n.
        let mut b = DMatrix::<f64>::zeros(3, n);
        for a in 0..3 {
            b[(a, 6 * t + a)] += 1.0;
            b[(a, 6 * s + a)] -= 1.0;
        }
        // −(θ × d/2) = (d/2) × θ = [d/2]× θ, for θ_s and θ_t.
        let half = crate::law::skew(&(0.5 * d));
        for a in 0..3 {
            for c in 0..3 {
                b[(a, 6 * s + 3 + c)] += half[(a, c)];
                b[(a, 6 * t + 3 + c)] += half[(a, c)];
            }
        }
        // ε d with engineering shears γ4 = 2ε_yz, γ5 = 2ε_xz, γ6 = 2ε_xy.
        let e = nq;
        b[(0, e)] += d.x;
        b[(1, e + 1)] += d.y;
        b[(2, e + 2)] += d.z;
        b[(1, e + 3)] += 0.5 * d.z;
        b[(2, e + 3)] += 0.5 * d.y;
        b[(0, e + 4)] += 0.5 * d.z;
        b[(2, e + 4)] += 0.5 * d.x;
        b[(0, e + 5)] += 0.5 * d.y;
        b[(1, e + 5)] += 0.5 * d.x;
        let kb = DMatrix::from_iterator(3, 3, kb.iter().cloned());
        // Each bond is listed twice (both directions): weight ½.
        k += 0.5 * b.transpose() * kb * &b;
    }
    let kqq = k.view((0, 0), (nq, nq)).into_owned();
    let kqe = k.view((0, nq), (nq, 6)).into_owned();
    let kee = k.view((nq, nq), (6, 6)).into_owned();
    let pinv = pseudo_inverse(&kqq);
    let c = (kee - kqe.transpose() * pinv * kqe) / volume;
    let voigt = SMatrix::<f64, 6, 6>::from_iterator(c.iter().cloned());
    let coordination = bonds.len() as f64 / nsite as f64;
    (
        Stiffness {
            voigt: 0.5 * (voigt + voigt.transpose()),
        },
        coordination,
    )
}

/// Pseudo-inverse of a symmetric positive semi-definite matrix, dropping
/// eigenvalues below 1e-12 of the largest (its floppy modes).
pub fn pseudo_inverse(m: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = m.clone().symmetric_eigen();
    let max = eig.eigenvalues.iter().cloned().fold(0.0f64, f64::max);
    let mut out = DMatrix::zeros(m.nrows(), m.ncols());
    for (k, &lam) in eig.eigenvalues.iter().enumerate() {
        if lam > 1e-12 * max {
            let v = eig.eigenvectors.column(k);
            out += (1.0 / lam) * v * v.transpose();
        }
    }
    out
}

/// Result of a finite uniaxial strain of an infinite Bravais lattice.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FiniteUniaxial {
    /// Axial engineering strain ε = λ1 − 1.
    pub strain: f64,
    /// Lateral engineering strain λ2 − 1 at zero lateral stress.
    pub lateral_strain: f64,
    /// Axial Kirchhoff stress τ_xx = (1/V0) Σ r ⊗ f \[Pa\], the quantity a
    /// fixed measurement sphere averages.
    pub kirchhoff_stress_pa: f64,
}

/// Uniaxial finite strain along x of the cubic Bravais lattice with the
/// finite-strain linear contact bond (θ = 0 by symmetry, λ2 = λ3), lateral
/// stress relaxed to zero. None for HCP (not Bravais).
pub fn uniaxial_finite(
    packing: Packing,
    radius: f64,
    cutoff: f64,
    kn: f64,
    ks: f64,
    strain: f64,
) -> Option<FiniteUniaxial> {
    if packing == Packing::Hcp {
        return None;
    }
    let cell = packing.cell(radius);
    let volume = cell.x * cell.y * cell.z;
    let bonds = cell_bonds(packing, radius, cutoff);
    // Energy per volume: E_b = ½kn(L − L0)² + (ks L0²/2)(1 − (n·n0)²), the
    // linear contact bond with a_i = a_j = n0.
    let w = |l1: f64, l2: f64| -> f64 {
        let f = Vector3::new(l1, l2, l2);
        bonds
            .iter()
            .map(|(_, _, d)| {
                let l0 = d.norm();
                let r = d.component_mul(&f);
                let l = r.norm();
                let c = r.dot(d) / (l * l0);
                0.25 * kn * (l - l0).powi(2) + 0.25 * ks * l0 * l0 * (1.0 - c * c)
            })
            .sum::<f64>()
            / volume
    };
    Some(uniaxial_from_energy(w, strain))
}

/// Uniaxial finite strain from an energy density w(λ1, λ2) [J/m³] of a
/// cell stretched by diag(λ1, λ2, λ2): λ2 is found by Newton on ∂w/∂λ2 = 0
/// (zero lateral stress), by central differences, which are exact to
/// O(h²) for the smooth energies of the bond laws.
pub fn uniaxial_from_energy(w: impl Fn(f64, f64) -> f64, strain: f64) -> FiniteUniaxial {
    // Five-point first derivatives: O(h⁴) truncation and O(ε/h) roundoff,
    // both near 1e-12 relative at h = 1e-3; the second derivative only
    // steers Newton and needs no accuracy.
    let h = 1e-3;
    let d1 = |f: &dyn Fn(f64) -> f64, x: f64| {
        (-f(x + 2.0 * h) + 8.0 * f(x + h) - 8.0 * f(x - h) + f(x - 2.0 * h)) / (12.0 * h)
    };
    let l1 = 1.0 + strain;
    let mut l2 = 1.0;
    for _ in 0..50 {
        let g = d1(&|y| w(l1, y), l2);
        let hh = (d1(&|y| w(l1, y), l2 + h) - d1(&|y| w(l1, y), l2 - h)) / (2.0 * h);
        let step = g / hh;
        l2 -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    let p11 = d1(&|x| w(x, l2), l1);
    FiniteUniaxial {
        strain,
        lateral_strain: l2 - 1.0,
        kirchhoff_stress_pa: p11 * l1,
    }
}
