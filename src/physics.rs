//! Bond physics, computed once per specimen and law: the one place where a
//! law's `physics()` (kn, ks, L0 from E*, kn/ks and R, eq. 1) is called for
//! a specimen. The solver reads the per-bond table; the lattice theory, the
//! peer writers, the crosscheck and the study read its lattice bond.
//!
//! Why two views of one thing: a bond's reference length in the solver is
//! its own |r0|, from the sites' coordinates (equal to 2R up to round-off
//! in the regular packings); the lattice theory and the peers (one bond
//! type per input file) need the lattice's nominal bond, L0 = 2R exactly.
//! Both are made here from the same law and radius, so they cannot drift.

use crate::law::star::StarSmallStrain;
use crate::law::{BondLaw, BondPhysics};
use crate::specimen::{Specimen, SpecimenParams};

/// The nearest-neighbour bond of a lattice under a law, at small strain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeBond {
    /// Grown radius R/(1 − overlap) the law's kn is computed from \[m\].
    pub radius_m: f64,
    /// Physics of the nominal bond (L0 = 2R, the lattice's neighbour distance).
    pub phys: BondPhysics,
    /// Small-strain normal stiffness of the bond [N/m].
    pub kn: f64,
    /// Small-strain shear stiffness of the bond [N/m].
    pub ks: f64,
    /// What the law's star term (if any) adds at small strain.
    pub star: StarSmallStrain,
}

impl LatticeBond {
    /// The lattice bond of `law` on the lattice of `params`.
    pub fn of(law: &dyn BondLaw, params: &SpecimenParams) -> Self {
        let radius_m = params.grown_radius();
        let length0 = 2.0 * params.radius_m;
        let phys = law.physics(radius_m, length0);
        let (kn, ks) = law.small_strain_stiffness(&phys);
        let star = law.star_term().map_or(StarSmallStrain::default(), |t| {
            t.small_strain(
                length0,
                params.packing.coordination() as f64,
                params.packing.volume_per_site(params.radius_m),
            )
        });
        LatticeBond {
            radius_m,
            phys,
            kn,
            ks,
            star,
        }
    }

    /// The nominal bond length 2R \[m\].
    pub fn length0_m(&self) -> f64 {
        self.phys.length0
    }

    /// The normal stiffness the lattice's deviatoric response sees [N/m].
    pub fn kn_total(&self) -> f64 {
        self.kn + self.star.extra_kn
    }
}

/// The physics of every bond of one specimen under one law.
#[derive(Debug, Clone)]
pub struct BondTable {
    /// The lattice's nominal bond.
    pub lattice: LatticeBond,
    /// Each bond's physics, in bond order, with its own reference length.
    pub per_bond: Vec<BondPhysics>,
}

impl BondTable {
    pub fn of(specimen: &Specimen, law: &dyn BondLaw) -> Self {
        let r = specimen.radius();
        BondTable {
            lattice: LatticeBond::of(law, &specimen.params),
            per_bond: specimen
                .bonds
                .iter()
                .map(|b| law.physics(r, b.length0()))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::{self, LawParams};
    use crate::specimen::Packing;

    /// In a regular packing every bond is a nearest-neighbour bond: the
    /// per-bond table and the lattice bond must agree to round-off (eq. 1
    /// gives kn = π R E*/2 whatever the length).
    #[test]
    fn per_bond_physics_is_the_lattice_bond() {
        let law = law::build(&LawParams::default()).unwrap();
        for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
            let params = SpecimenParams {
                packing,
                length_m: 3e-3,
                width_m: 3e-3,
                ..SpecimenParams::default()
            };
            let s = Specimen::build(&params).unwrap();
            let t = BondTable::of(&s, law.as_ref());
            let kn = std::f64::consts::PI * params.grown_radius() * 20e6 / 2.0;
            assert!((t.lattice.kn - kn).abs() <= 1e-15 * kn);
            assert!((t.lattice.ks - kn / 4.5).abs() <= 1e-15 * kn);
            assert_eq!(t.per_bond.len(), s.bonds.len());
            for p in &t.per_bond {
                assert!((p.kn - t.lattice.phys.kn).abs() <= 1e-15 * kn);
                assert!((p.length0 / t.lattice.length0_m() - 1.0).abs() < 1e-12);
            }
        }
    }
}
