//! The linear contact bond with a cubic stiffening of the normal spring:
//! E = ½ kn δ² + ⅓ k3 δ³/L0 + (shear as in `linear_contact`), δ = L − L0,
//! k3 = alpha · kn. The tangent normal stiffness kn (1 + 2 alpha δ/L0) grows
//! in tension and falls in compression (a tension–compression asymmetry);
//! it is the worked example of `docs/new_bond_law.md`.

use super::linear_contact::LinearContact;
use super::{BondKinematics, BondLaw, BondPhysics, BondResponse, LawEntry, LawParams};
use nalgebra::Matrix3;

pub const NAME: &str = "cubic_normal";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "linear contact bond plus a cubic normal term k3 = alpha kn ([law.parameters] alpha, default 0)",
    build: |p: &LawParams| {
        p.check_parameters(&["alpha"])?;
        let alpha = p.parameters.get("alpha").copied().unwrap_or(0.0);
        if !alpha.is_finite() {
            return Err(crate::Error::invalid("law.parameters.alpha", alpha, "a finite number"));
        }
        Ok(Box::new(CubicNormal {
            base: LinearContact::new(p)?,
            alpha,
        }))
    },
};

#[derive(Debug, Clone)]
pub struct CubicNormal {
    base: LinearContact,
    /// k3/kn [-].
    pub alpha: f64,
}

impl BondLaw for CubicNormal {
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
        let (l, l0) = (kin.r.norm(), phys.length0);
        let (n, d, k3) = (kin.r / l, l - l0, self.alpha * phys.kn);
        if let Some(e) = r.energy.as_mut() {
            *e += k3 * d * d * d / (3.0 * l0);
        }
        // dE/dL of the cubic term, along n.
        let f = k3 * d * d / l0;
        for a in 0..3 {
            r.grad[a] += f * n[a];
        }
        if with_tangent {
            let h = (2.0 * k3 * d / l0) * n * n.transpose()
                + (f / l) * (Matrix3::identity() - n * n.transpose());
            for a in 0..3 {
                for b in 0..3 {
                    r.hess[(a, b)] += h[(a, b)];
                }
            }
        }
        r
    }
}
