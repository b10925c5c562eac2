//! Nonlinear elasticity: the linear contact bond softened as a whole
//! (normal and shear alike) with its own energy W:
//! E = Wc ln(1 + W/Wc), Wc = ½ kn (s0 L0)², so the bond's stiffness falls by
//! the factor 1/(1 + W/Wc) — reversibly, the same in tension and
//! compression. s0 = `saturation_stretch` (the normal stretch δ/L0 at which
//! a pure stretch has softened the bond to half); s0 → ∞ is the linear bond.
//! Softening the whole bond matters: BCC's E along [100] is set mostly by
//! ks (E → 3ks/a for kn ≫ ks). Diagnosis cause `nonlinear_elasticity`.

use super::linear_contact::LinearContact;
use super::{
    scale_by_energy, BondKinematics, BondLaw, BondPhysics, BondResponse, LawEntry, LawParams,
};

pub const NAME: &str = "softening_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "nonlinear elastic bond: energy Wc ln(1 + W/Wc) of the linear bond's W, Wc = kn (s0 L0)^2/2 ([law.parameters] saturation_stretch s0 > 0, default inf = linear)",
    build: |p: &LawParams| {
        p.check_parameters(&["saturation_stretch"])?;
        let s0 = p.parameter("saturation_stretch", f64::INFINITY, |v| v > 0.0, "> 0 (inf = linear)")?;
        Ok(Box::new(SofteningBond {
            base: LinearContact::new(p)?,
            saturation_stretch: s0,
        }))
    },
};

#[derive(Debug, Clone)]
pub struct SofteningBond {
    base: LinearContact,
    pub saturation_stretch: f64,
}

impl BondLaw for SofteningBond {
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
        let r = self.base.evaluate(phys, kin, state, with_tangent);
        if self.saturation_stretch.is_infinite() {
            return r;
        }
        let wc = 0.5 * phys.kn * (self.saturation_stretch * phys.length0).powi(2);
        let w = r.energy.unwrap_or(0.0);
        let q = 1.0 + w / wc;
        scale_by_energy(
            &r,
            Some(wc * q.ln()),
            1.0 / q,
            -1.0 / (wc * q * q),
            with_tangent,
        )
    }
}
