//! LAMMPS's multibody volume term (bond_style bpm/spring `volume/factor yes`,
//! Clemmer, Monti & Lechman, Soft Matter 20, 1702 (2024)) on the linear
//! contact bond: each bond carries, besides kn and ks, the central force
//!
//! τ_b = a_v (L_b/L0_b − [(V_i + V_j)/(V0_i + V0_j)]^{1/3})   (tension +)
//!
//! with V the star volume proxy Σ L³ of [`super::star`] (LAMMPS's own). In a
//! uniform volume change every bond strain equals J^{1/3} − 1 and τ = 0: the
//! term acts on the deviatoric part only, as an extra normal stiffness
//! a_v/L0 there. a_v < 0 softens shear against volume (ν up); on a lattice
//! the bulk modulus is that of the springs alone.
//! It is a force law, not an energy: the force on bond b depends on its
//! neighbours' lengths but not conversely in the same way, so the tangent is
//! not symmetric off the uniform state and work around a closed loop need
//! not vanish (the validation suite measures it). The static solver uses the
//! symmetric part of the tangent. Parameter `volume_factor_n` a_v \[N\],
//! > −kn L0 for a stable lattice (default 0 = linear_contact).

use super::compose::{Composed, Part};
use super::contract::{BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec, PeerModel};
use super::params::LawParams;
use super::star::{Star, StarSmallStrain, StarTension, StarTerm};

pub const NAME: &str = "volume_factor_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "linear contact bond plus LAMMPS bpm/spring's volume/factor force a_v (L/L0 - ((Vi+Vj)/(V0i+V0j))^(1/3)) ([law.parameters] volume_factor_n a_v [N], default 0)",
    parameters: &[VOLUME_FACTOR_N],
    build: |p: &LawParams| {
        let av = p.value(&VOLUME_FACTOR_N)?;
        Ok(Box::new(Composed::new(NAME, p, VolumeFactorBond {
            volume_factor_n: av,
        })?))
    },
};

const VOLUME_FACTOR_N: ParamSpec = ParamSpec {
    name: "volume_factor_n",
    unit: "N",
    default: 0.0,
    valid: f64::is_finite,
    allowed: "a finite number [N] (> -kn L0 for a stable lattice)",
    working: -2.0,
    meaning: "LAMMPS bpm/spring's volume/factor a_v",
};

#[derive(Debug, Clone)]
pub struct VolumeFactorBond {
    pub volume_factor_n: f64,
}

impl Part for VolumeFactorBond {
    fn is_elastic(&self) -> bool {
        self.volume_factor_n == 0.0
    }

    fn peer_equivalents(&self, params: &LawParams) -> Vec<PeerModel> {
        if params.kn_over_ks.is_infinite() {
            vec![PeerModel::LammpsBpmSpringVolume]
        } else {
            Vec::new()
        }
    }

    fn apply(
        &self,
        _phys: &BondPhysics,
        _kin: &BondKinematics,
        base: BondResponse,
        _state: &[f64],
        _with_tangent: bool,
    ) -> BondResponse {
        let mut r = base;
        if self.volume_factor_n != 0.0 {
            // The pair energy alone is not the system's: there is none.
            r.energy = None;
        }
        r
    }

    fn star_term(&self) -> Option<&dyn StarTerm> {
        (self.volume_factor_n != 0.0).then_some(self as &dyn StarTerm)
    }
}

impl StarTerm for VolumeFactorBond {
    fn tension(&self, length: f64, length0: f64, ends: [&Star; 2]) -> StarTension {
        let av = self.volume_factor_n;
        let v0 = ends[0].volume0 + ends[1].volume0;
        let j = (ends[0].volume + ends[1].volume) / v0;
        let cbrt = j.cbrt();
        let dv = -av * cbrt / (3.0 * j * v0);
        StarTension {
            tension: av * (length / length0 - cbrt),
            d_length: av / length0,
            d_volume: [dv, dv],
        }
    }

    fn star_energy(&self, _star: &Star) -> Option<f64> {
        None
    }

    fn small_strain(&self, length0: f64, z: f64, omega: f64) -> StarSmallStrain {
        StarSmallStrain {
            extra_kn: self.volume_factor_n / length0,
            lambda_pa: -self.volume_factor_n * length0 * z / (18.0 * omega),
        }
    }
}
