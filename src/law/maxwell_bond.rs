//! Rate dependence: the linear contact bond with a Maxwell branch on the
//! whole bond (normal and shear): a standard linear solid per bond. With
//! f = ∇W the linear bond's generalised force, the branch force q obeys
//! dq/dt = m df/dt − q/τ (a spring m × the bond in series with a dashpot of
//! relaxation time τ), integrated exactly over the step for a force that
//! changes linearly in time: q = q0 e + m (f − f0) (τ/Δt)(1 − e),
//! e = exp(−Δt/τ), Δt = `BondKinematics::dt` (Δt = 0: the instantaneous
//! response (1 + m) f). The bond's force is f + q, its tangent
//! (1 + m (τ/Δt)(1 − e)) H. m = `maxwell_ratio`, τ = `relaxation_time_s`.
//! History: q0 and f0 of the committed state (12 numbers).
//! Diagnosis cause `rate_dependence`.

use super::compose::{Composed, Part};
use super::contract::{BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec, Vector6};
use super::params::LawParams;

pub const NAME: &str = "maxwell_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "viscoelastic bond: the linear bond parallel to a Maxwell branch ([law.parameters] maxwell_ratio m >= 0, relaxation_time_s > 0)",
    parameters: &[MAXWELL_RATIO, RELAXATION_TIME_S],
    build: |p: &LawParams| {
        let m = p.value(&MAXWELL_RATIO)?;
        let tau = p.value(&RELAXATION_TIME_S)?;
        Ok(Box::new(Composed::new(NAME, p, MaxwellBond {
            maxwell_ratio: m,
            relaxation_time_s: tau,
        })?))
    },
};

const MAXWELL_RATIO: ParamSpec = ParamSpec {
    name: "maxwell_ratio",
    unit: "",
    default: 0.0,
    valid: |v| v.is_finite() && v >= 0.0,
    allowed: "a finite number >= 0",
    working: 0.5,
    meaning: "stiffness of the Maxwell branch / the bond's",
};

const RELAXATION_TIME_S: ParamSpec = ParamSpec {
    name: "relaxation_time_s",
    unit: "s",
    default: 1.0,
    valid: |v| v.is_finite() && v > 0.0,
    allowed: "a finite number > 0 [s]",
    working: 1.0,
    meaning: "relaxation time of the Maxwell branch",
};

#[derive(Debug, Clone)]
pub struct MaxwellBond {
    pub maxwell_ratio: f64,
    pub relaxation_time_s: f64,
}

impl MaxwellBond {
    /// (decay e, rate factor (τ/Δt)(1 − e)) over a step of `dt`.
    fn factors(&self, dt: f64) -> (f64, f64) {
        if dt > 0.0 {
            let e = (-dt / self.relaxation_time_s).exp();
            (e, self.relaxation_time_s / dt * (1.0 - e))
        } else {
            (1.0, 1.0)
        }
    }

    fn branch(&self, f: &Vector6, dt: f64, state: &[f64]) -> Vector6 {
        let q0 = Vector6::from_column_slice(&state[0..6]);
        let f0 = Vector6::from_column_slice(&state[6..12]);
        let (e, phi) = self.factors(dt);
        q0 * e + self.maxwell_ratio * phi * (f - f0)
    }
}

impl Part for MaxwellBond {
    fn is_elastic(&self) -> bool {
        false
    }

    fn state_len(&self) -> usize {
        12
    }

    /// The instantaneous stiffness (Δt = 0): (1 + m) kn and (1 + m) ks.
    fn small_strain_stiffness(&self, phys: &BondPhysics) -> (f64, f64) {
        (
            (1.0 + self.maxwell_ratio) * phys.kn,
            (1.0 + self.maxwell_ratio) * phys.ks,
        )
    }

    fn apply(
        &self,
        _phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let mut r = base;
        let q = self.branch(&r.grad, kin.dt, state);
        r.grad += q;
        r.energy = None;
        if with_tangent {
            r.hess *= 1.0 + self.maxwell_ratio * self.factors(kin.dt).1;
        }
        r
    }

    fn commit(
        &self,
        _phys: &BondPhysics,
        kin: &BondKinematics,
        base: &BondResponse,
        state: &mut [f64],
    ) {
        let f = base.grad;
        let q = self.branch(&f, kin.dt, state);
        state[0..6].copy_from_slice(q.as_slice());
        state[6..12].copy_from_slice(f.as_slice());
    }
}
