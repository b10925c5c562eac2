//! The linear contact bond with a cubic stiffening of the normal spring:
//! E = ½ kn δ² + ⅓ k3 δ³/L0 + (shear as in `linear_contact`), δ = L − L0,
//! k3 = alpha · kn. The tangent normal stiffness kn (1 + 2 alpha δ/L0) grows
//! in tension and falls in compression (a tension–compression asymmetry);
//! it is the worked example of `docs/new_bond_law.md`.

use super::compose::{Composed, Part};
use super::contract::{
    add_normal_force, BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec,
};
use super::params::LawParams;

pub const NAME: &str = "cubic_normal";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "linear contact bond plus a cubic normal term k3 = alpha kn ([law.parameters] alpha, default 0)",
    parameters: &[ALPHA],
    build: |p: &LawParams| {
        let alpha = p.value(&ALPHA)?;
        Ok(Box::new(Composed::new(NAME, p, CubicNormal {
            alpha,
        })?))
    },
};

const ALPHA: ParamSpec = ParamSpec {
    name: "alpha",
    unit: "",
    default: 0.0,
    valid: f64::is_finite,
    allowed: "a finite number",
    working: 5.0,
    meaning:
        "cubic normal term k3 = alpha kn: the tangent kn (1 + 2 alpha δ/L0) stiffens in tension",
};

#[derive(Debug, Clone)]
pub struct CubicNormal {
    /// k3/kn [-].
    pub alpha: f64,
}

impl Part for CubicNormal {
    fn apply(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        _state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let mut r = base;
        let (l, l0) = (kin.r.norm(), phys.length0);
        let (d, k3) = (l - l0, self.alpha * phys.kn);
        if let Some(e) = r.energy.as_mut() {
            *e += k3 * d * d * d / (3.0 * l0);
        }
        // dE/dL of the cubic term and its derivative.
        add_normal_force(
            &mut r,
            kin,
            k3 * d * d / l0,
            2.0 * k3 * d / l0,
            with_tangent,
        );
        r
    }
}
