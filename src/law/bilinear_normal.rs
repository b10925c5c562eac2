//! Tension–compression asymmetry: the linear contact bond whose normal
//! spring is kn in tension and kc = `compression_ratio` × kn in compression
//! (energy ½ k(δ) δ², continuous force, tangent jumping at δ = 0); shear as
//! in `linear_contact`. Diagnosis cause `tension_compression_asymmetry`.

use super::linear_contact::LinearContact;
use super::{
    add_normal_force, BondKinematics, BondLaw, BondPhysics, BondResponse, LawEntry, LawParams,
};

pub const NAME: &str = "bilinear_normal";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "bond with normal stiffness kn in tension and compression_ratio x kn in compression ([law.parameters] compression_ratio > 0, default 1)",
    build: |p: &LawParams| {
        p.check_parameters(&["compression_ratio"])?;
        let rc = p.parameter("compression_ratio", 1.0, |v| v.is_finite() && v > 0.0, "a finite number > 0")?;
        Ok(Box::new(BilinearNormal {
            base: LinearContact::new(p)?,
            compression_ratio: rc,
        }))
    },
};

#[derive(Debug, Clone)]
pub struct BilinearNormal {
    base: LinearContact,
    pub compression_ratio: f64,
}

impl BondLaw for BilinearNormal {
    fn name(&self) -> &str {
        NAME
    }

    fn physics(&self, radius: f64, length0: f64) -> BondPhysics {
        self.base.physics(radius, length0)
    }

    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let mut r = self.base.evaluate(phys, kin, state, with_tangent);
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
