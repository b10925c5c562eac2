//! Hysteresis without rate: Mullins-type damage of the whole bond, in the
//! form of Ogden & Roxburgh. With W the linear contact bond's energy and
//! W_max the largest W the bond has stored, the force is η ∇W with
//! η = 1 − d (1 − W/W_max) below W_max and 1 on the primary path: unloading
//! and reloading follow a softer curve through the origin and rejoin the
//! primary path at W_max. d = `damage` ∈ [0, 1). History: W_max. The
//! tangent η H + (d/W_max) ∇W ∇Wᵀ is exact and symmetric.
//! Diagnosis cause `hysteresis`.

use super::linear_contact::LinearContact;
use super::{
    scale_by_energy, BondKinematics, BondLaw, BondPhysics, BondResponse, LawEntry, LawParams,
};

pub const NAME: &str = "mullins_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "bond softened below its largest past energy (Mullins, Ogden-Roxburgh form) ([law.parameters] damage in [0, 1))",
    build: |p: &LawParams| {
        p.check_parameters(&["damage"])?;
        let d = p.parameter("damage", 0.0, |v| (0.0..1.0).contains(&v), "[0, 1)")?;
        Ok(Box::new(MullinsBond {
            base: LinearContact::new(p)?,
            damage: d,
        }))
    },
};

#[derive(Debug, Clone)]
pub struct MullinsBond {
    base: LinearContact,
    pub damage: f64,
}

impl BondLaw for MullinsBond {
    fn name(&self) -> &str {
        NAME
    }

    fn is_elastic(&self) -> bool {
        false
    }

    fn state_len(&self) -> usize {
        1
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
        let (w, wmax) = (r.energy.unwrap_or(0.0), state[0]);
        if w >= wmax {
            return BondResponse { energy: None, ..r };
        }
        let eta = 1.0 - self.damage * (1.0 - w / wmax);
        scale_by_energy(&r, None, eta, self.damage / wmax, with_tangent)
    }

    fn commit(&self, phys: &BondPhysics, kin: &BondKinematics, state: &mut [f64]) {
        let w = self
            .base
            .evaluate(phys, kin, state, false)
            .energy
            .unwrap_or(0.0);
        state[0] = state[0].max(w);
    }
}
