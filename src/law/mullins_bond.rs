//! Hysteresis without rate: Mullins-type damage of the whole bond, in the
//! form of Ogden & Roxburgh. With W the linear contact bond's energy and
//! W_max the largest W the bond has stored, the force is η ∇W with
//! η = 1 − d (1 − W/W_max) below W_max and 1 on the primary path: unloading
//! and reloading follow a softer curve through the origin and rejoin the
//! primary path at W_max. d = `damage` ∈ [0, 1). History: W_max. The
//! tangent η H + (d/W_max) ∇W ∇Wᵀ is exact and symmetric.
//! Diagnosis cause `hysteresis`.

use super::compose::{Composed, Part};
use super::contract::{
    scale_by_energy, BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec,
};
use super::params::LawParams;

pub const NAME: &str = "mullins_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "bond softened below its largest past energy (Mullins, Ogden-Roxburgh form) ([law.parameters] damage in [0, 1))",
    parameters: &[DAMAGE],
    build: |p: &LawParams| {
        let d = p.value(&DAMAGE)?;
        Ok(Box::new(Composed::new(NAME, p, MullinsBond {
            damage: d,
        })?))
    },
};

const DAMAGE: ParamSpec = ParamSpec {
    name: "damage",
    unit: "",
    default: 0.0,
    valid: |v| (0.0..1.0).contains(&v),
    allowed: "[0, 1)",
    working: 0.3,
    meaning: "stiffness lost below the largest past energy",
};

#[derive(Debug, Clone)]
pub struct MullinsBond {
    pub damage: f64,
}

impl Part for MullinsBond {
    fn is_elastic(&self) -> bool {
        false
    }

    fn state_len(&self) -> usize {
        1
    }

    fn apply(
        &self,
        _phys: &BondPhysics,
        _kin: &BondKinematics,
        base: BondResponse,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let r = base;
        let (w, wmax) = (r.energy.unwrap_or(0.0), state[0]);
        if w >= wmax {
            return BondResponse { energy: None, ..r };
        }
        let eta = 1.0 - self.damage * (1.0 - w / wmax);
        scale_by_energy(&r, None, eta, self.damage / wmax, with_tangent)
    }

    fn commit(
        &self,
        _phys: &BondPhysics,
        _kin: &BondKinematics,
        base: &BondResponse,
        state: &mut [f64],
    ) {
        let w = base.energy.unwrap_or(0.0);
        state[0] = state[0].max(w);
    }
}
