//! Tension–compression asymmetry: the linear contact bond whose normal
//! spring is kn in tension and kc = `compression_ratio` × kn in compression
//! (energy ½ k(δ) δ², continuous force, tangent jumping at δ = 0); shear as
//! in `linear_contact`. Diagnosis cause `tension_compression_asymmetry`.

use super::compose::{Composed, Part};
use super::contract::{
    add_normal_force, BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec,
};
use super::params::LawParams;

pub const NAME: &str = "bilinear_normal";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "bond with normal stiffness kn in tension and compression_ratio x kn in compression ([law.parameters] compression_ratio > 0, default 1)",
    parameters: &[COMPRESSION_RATIO],
    build: |p: &LawParams| {
        let rc = p.value(&COMPRESSION_RATIO)?;
        Ok(Box::new(Composed::new(NAME, p, BilinearNormal {
            compression_ratio: rc,
        })?))
    },
};

const COMPRESSION_RATIO: ParamSpec = ParamSpec {
    name: "compression_ratio",
    unit: "",
    default: 1.0,
    valid: |v| v.is_finite() && v > 0.0,
    allowed: "a finite number > 0",
    working: 2.0,
    meaning: "normal stiffness in compression / in tension",
};

#[derive(Debug, Clone)]
pub struct BilinearNormal {
    pub compression_ratio: f64,
}

impl Part for BilinearNormal {
    fn apply(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        _state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let mut r = base;
        let d = kin.r.norm() - phys.length0;
        if d < 0.0 {
            let extra = (self.compression_ratio - 1.0) * phys.kn;
            if let Some(e) = r.energy.as_mut() {
                *e += 0.5 * extra * d * d;
            }
            add_normal_force(&mut r, kin, extra * d, extra, with_tangent);
        }
        r
    }
}
