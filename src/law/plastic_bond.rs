//! Permanent set: an elastoplastic normal spring with linear isotropic
//! hardening. Trial force kn (δ − δp); yield at |F| = kn L0 s_y + H α with
//! H = `hardening` × kn and α the accumulated plastic stretch \[m\]; the
//! return map gives the consistent tangent kn H/(kn + H) while yielding.
//! s_y = `yield_stretch`. History: δp, α. Shear as in `linear_contact`.
//! Diagnosis cause `permanent_set`.

use super::compose::{Composed, Part};
use super::contract::{
    add_normal_force, BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec,
};
use super::params::LawParams;

pub const NAME: &str = "plastic_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "elastoplastic normal spring with linear hardening ([law.parameters] yield_stretch > 0, hardening >= 0)",
    parameters: &[YIELD_STRETCH, HARDENING],
    build: |p: &LawParams| {
        let sy = p.value(&YIELD_STRETCH)?;
        let h = p.value(&HARDENING)?;
        Ok(Box::new(Composed::new(NAME, p, PlasticBond {
            yield_stretch: sy,
            hardening: h,
        })?))
    },
};

const YIELD_STRETCH: ParamSpec = ParamSpec {
    name: "yield_stretch",
    unit: "",
    default: f64::INFINITY,
    valid: |v| v > 0.0,
    allowed: "> 0 (inf = elastic)",
    working: 0.01,
    meaning: "normal stretch at first yield",
};

const HARDENING: ParamSpec = ParamSpec {
    name: "hardening",
    unit: "",
    default: 0.0,
    valid: |v| v.is_finite() && v >= 0.0,
    allowed: "a finite number >= 0",
    working: 0.1,
    meaning: "plastic tangent / elastic kn",
};

#[derive(Debug, Clone)]
pub struct PlasticBond {
    pub yield_stretch: f64,
    pub hardening: f64,
}

impl PlasticBond {
    /// (force, tangent, plastic increment Δγ with its sign) at stretch `d`.
    fn return_map(&self, phys: &BondPhysics, d: f64, state: &[f64]) -> (f64, f64, f64) {
        let (kn, hh) = (phys.kn, self.hardening * phys.kn);
        let (dp, alpha) = (state[0], state[1]);
        let trial = kn * (d - dp);
        let fy = kn * phys.length0 * self.yield_stretch + hh * alpha;
        if trial.abs() <= fy {
            return (trial, kn, 0.0);
        }
        let gamma = (trial.abs() - fy) / (kn + hh);
        let sign = trial.signum();
        (trial - kn * gamma * sign, kn * hh / (kn + hh), gamma * sign)
    }
}

impl Part for PlasticBond {
    fn is_elastic(&self) -> bool {
        false
    }

    fn state_len(&self) -> usize {
        2
    }

    fn apply(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let mut r = base;
        r.energy = None;
        let d = kin.r.norm() - phys.length0;
        let (f, df, _) = self.return_map(phys, d, state);
        add_normal_force(&mut r, kin, f - phys.kn * d, df - phys.kn, with_tangent);
        r
    }

    fn commit(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        _base: &BondResponse,
        state: &mut [f64],
    ) {
        let d = kin.r.norm() - phys.length0;
        let (_, _, g) = self.return_map(phys, d, state);
        state[0] += g;
        state[1] += g.abs();
    }
}
