//! Hysteresis without rate: Mullins-type damage of the whole bond, in the
//! form of Ogden & Roxburgh. The primary (virgin) path is the linear
//! contact bond, or with `saturation_stretch` finite the softening bond's
//! (a filled rubber's virgin curve bends as well: without it the extension
//! cannot fit a Mullins test of a real rubber). With W that path's energy and
//! W_max the largest W the bond has stored, the force is η ∇W with
//! η = 1 − d tanh(u/m)/tanh(1/m), u = 1 − W/W_max, below W_max (linear,
//! 1 − d u, for m = `damage_shape` infinite) and 1 on the primary path: unloading
//! and reloading follow a softer curve through the origin and rejoin the
//! primary path at W_max. d = `damage` ∈ [0, 1). History: W_max. The
//! tangent η H + (dη/dW) ∇W ∇Wᵀ is exact and symmetric.
//! Diagnosis cause `hysteresis`.

use super::compose::{Composed, Part};
use super::contract::{
    scale_by_energy, BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec,
};
use super::params::LawParams;
use super::softening_bond::{SofteningBond, SATURATION_STRETCH};

pub const NAME: &str = "mullins_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "bond softened below its largest past energy (Mullins, Ogden-Roxburgh form) ([law.parameters] damage in [0, 1); saturation_stretch > 0 of the virgin path, default inf = linear)",
    parameters: &[DAMAGE, DAMAGE_SHAPE, VIRGIN_SATURATION_STRETCH],
    build: |p: &LawParams| {
        let d = p.value(&DAMAGE)?;
        let m = p.value(&DAMAGE_SHAPE)?;
        let s0 = p.value(&VIRGIN_SATURATION_STRETCH)?;
        Ok(Box::new(Composed::new(NAME, p, MullinsBond {
            damage: d,
            shape: m,
            virgin: SofteningBond {
                saturation_stretch: s0,
            },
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

const DAMAGE_SHAPE: ParamSpec = ParamSpec {
    name: "damage_shape",
    unit: "",
    default: f64::INFINITY,
    valid: |v| v > 0.0,
    allowed: "> 0 (inf = damage linear in W/W_max)",
    // Moderate: at m = 0.3 the explicit path's small dynamic overshoot past
    // W_max is remembered as 0.52 % of E at validate-law's 0.01 m/s (the
    // solver_agreement tolerance is 0.5 %), 0.25 % at 0.005 m/s: the
    // sharper the damage, the slower a quasi-static explicit test must be.
    working: 1.0,
    meaning: "Ogden-Roxburgh's m over W_max: small values lose the stiffness just below W_max",
};

/// The softening bond's parameter, here for the virgin path (working value
/// finite so that validate-law exercises the combination).
const VIRGIN_SATURATION_STRETCH: ParamSpec = ParamSpec {
    working: 0.5,
    meaning: "normal stretch at which a pure stretch has halved the virgin path's stiffness",
    ..SATURATION_STRETCH
};

#[derive(Debug, Clone)]
pub struct MullinsBond {
    pub damage: f64,
    /// m: η = 1 − d tanh(u/m)/tanh(1/m), u = 1 − W/W_max (Ogden &
    /// Roxburgh's tanh form, normalised so that d is still the stiffness
    /// lost at the origin); m → ∞ is the linear form 1 − d u.
    pub shape: f64,
    /// The primary path (linear when its saturation stretch is infinite).
    pub virgin: SofteningBond,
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
        phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let r = self.virgin.apply(phys, kin, base, state, with_tangent);
        let (w, wmax) = (r.energy.unwrap_or(0.0), state[0]);
        if w >= wmax {
            return BondResponse { energy: None, ..r };
        }
        let u = 1.0 - w / wmax;
        // η(u) and dη/dW; the linear form's closed limit where m is
        // infinite (tanh(u/m)/tanh(1/m) → u).
        let (eta, deta_dw) = if self.shape.is_infinite() {
            (1.0 - self.damage * u, self.damage / wmax)
        } else {
            let m = self.shape;
            let norm = (1.0 / m).tanh();
            let t = (u / m).tanh();
            (
                1.0 - self.damage * t / norm,
                self.damage * (1.0 - t * t) / (m * norm * wmax),
            )
        };
        scale_by_energy(&r, None, eta, deta_dw, with_tangent)
    }

    fn commit(
        &self,
        phys: &BondPhysics,
        _kin: &BondKinematics,
        base: &BondResponse,
        state: &mut [f64],
    ) {
        let w = self
            .virgin
            .softened_energy(phys, base.energy.unwrap_or(0.0));
        state[0] = state[0].max(w);
    }
}
