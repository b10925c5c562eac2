//! Rubber-like near-incompressibility by a volumetric energy per particle:
//! the linear contact bond plus, for each particle p,
//!
//! U_p = ½ K Ω_p (ln J_p)²,   J_p = V_p / V0_p,   V_p = Σ_{b ∋ p} L_b³
//!
//! (the star volume of [`super::star`]), with Ω_p the volume the particle
//! represents. On a lattice whose stars are isotropic, ln J_p = tr ε to first
//! order, so the term adds exactly K δ_ij δ_kl to the stiffness: bulk modulus
//! up by K, shear moduli unchanged. With kn = ks every cubic packing (and
//! HCP) is isotropic with ν = 0, and K then sets ν anywhere in [0, 0.5)
//! while E → 3G: the two moduli of an isotropic solid, independently.
//! Hyperelastic (one energy, symmetric tangent), objective (lengths only),
//! ln J keeps the energy finite in tension and infinite as J → 0.
//! Parameter `bulk_modulus_pa` K ≥ 0 (default 0 = linear_contact).

use super::compose::{Composed, Part};
use super::contract::{BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec};
use super::params::LawParams;
use super::star::{Star, StarSmallStrain, StarTension, StarTerm};

pub const NAME: &str = "volumetric_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "linear contact bond plus a volumetric energy K Ω (ln J)^2/2 per particle, J its star volume ratio ([law.parameters] bulk_modulus_pa K >= 0, default 0)",
    parameters: &[BULK_MODULUS_PA],
    build: |p: &LawParams| {
        let k = p.value(&BULK_MODULUS_PA)?;
        Ok(Box::new(Composed::new(NAME, p, VolumetricBond {
            bulk_modulus_pa: k,
        })?))
    },
};

const BULK_MODULUS_PA: ParamSpec = ParamSpec {
    name: "bulk_modulus_pa",
    unit: "Pa",
    default: 0.0,
    valid: |v| v.is_finite() && v >= 0.0,
    allowed: "a finite number >= 0 [Pa]",
    working: 1e8,
    meaning: "bulk modulus K the volumetric energy adds",
};

#[derive(Debug, Clone)]
pub struct VolumetricBond {
    pub bulk_modulus_pa: f64,
}

impl VolumetricBond {
    /// U_p and its first two derivatives in V_p.
    fn potential(&self, s: &Star) -> (f64, f64, f64) {
        let k = self.bulk_modulus_pa * s.omega;
        let lj = s.ratio().ln();
        (
            0.5 * k * lj * lj,
            k * lj / s.volume,
            k * (1.0 - lj) / (s.volume * s.volume),
        )
    }
}

impl Part for VolumetricBond {
    fn apply(
        &self,
        _phys: &BondPhysics,
        _kin: &BondKinematics,
        base: BondResponse,
        _state: &[f64],
        _with_tangent: bool,
    ) -> BondResponse {
        base
    }

    fn star_term(&self) -> Option<&dyn StarTerm> {
        (self.bulk_modulus_pa > 0.0).then_some(self as &dyn StarTerm)
    }
}

impl StarTerm for VolumetricBond {
    fn tension(&self, length: f64, _length0: f64, ends: [&Star; 2]) -> StarTension {
        let (_, d1i, d2i) = self.potential(ends[0]);
        let (_, d1j, d2j) = self.potential(ends[1]);
        let l2 = length * length;
        StarTension {
            tension: 3.0 * l2 * (d1i + d1j),
            d_length: 6.0 * length * (d1i + d1j),
            d_volume: [3.0 * l2 * d2i, 3.0 * l2 * d2j],
        }
    }

    fn star_energy(&self, star: &Star) -> Option<f64> {
        Some(self.potential(star).0)
    }

    fn small_strain(&self, _length0: f64, _z: f64, _omega: f64) -> StarSmallStrain {
        StarSmallStrain {
            extra_kn: 0.0,
            lambda_pa: self.bulk_modulus_pa,
        }
    }
}
