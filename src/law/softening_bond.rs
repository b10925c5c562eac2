//! Nonlinear elasticity: the linear contact bond softened as a whole
//! (normal and shear alike) with its own energy W:
//! E = Wc ln(1 + W/Wc), Wc = ½ kn (s0 L0)², so the bond's stiffness falls by
//! the factor 1/(1 + W/Wc) — reversibly, the same in tension and
//! compression. s0 = `saturation_stretch` (the normal stretch δ/L0 at which
//! a pure stretch has softened the bond to half); s0 → ∞ is the linear bond.
//! Softening the whole bond matters: BCC's E along \[100\] is set mostly by
//! ks (E → 3ks/a for kn ≫ ks). Diagnosis cause `nonlinear_elasticity`.

use super::compose::{Composed, Part};
use super::contract::{
    scale_by_energy, BondKinematics, BondPhysics, BondResponse, LawEntry, ParamSpec,
};
use super::params::LawParams;

pub const NAME: &str = "softening_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "nonlinear elastic bond: energy Wc ln(1 + W/Wc) of the linear bond's W, Wc = kn (s0 L0)^2/2 ([law.parameters] saturation_stretch s0 > 0, default inf = linear)",
    parameters: &[SATURATION_STRETCH],
    build: |p: &LawParams| {
        let s0 = p.value(&SATURATION_STRETCH)?;
        Ok(Box::new(Composed::new(NAME, p, SofteningBond {
            saturation_stretch: s0,
        })?))
    },
};

pub(super) const SATURATION_STRETCH: ParamSpec = ParamSpec {
    name: "saturation_stretch",
    unit: "",
    default: f64::INFINITY,
    valid: |v| v > 0.0,
    allowed: "> 0 (inf = linear)",
    working: 0.5,
    meaning: "normal stretch at which a pure stretch has halved the bond stiffness",
};

#[derive(Debug, Clone)]
pub struct SofteningBond {
    pub saturation_stretch: f64,
}

impl SofteningBond {
    /// The softened energy Wc ln(1 + W/Wc) of the linear bond's energy W.
    pub fn softened_energy(&self, phys: &BondPhysics, w: f64) -> f64 {
        if self.saturation_stretch.is_infinite() {
            return w;
        }
        let wc = 0.5 * phys.kn * (self.saturation_stretch * phys.length0).powi(2);
        wc * (w / wc).ln_1p()
    }
}

impl Part for SofteningBond {
    fn apply(
        &self,
        phys: &BondPhysics,
        _kin: &BondKinematics,
        base: BondResponse,
        _state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let r = base;
        if self.saturation_stretch.is_infinite() {
            return r;
        }
        let wc = 0.5 * phys.kn * (self.saturation_stretch * phys.length0).powi(2);
        let w = r.energy.unwrap_or(0.0);
        let q = 1.0 + w / wc;
        scale_by_energy(
            &r,
            // ln_1p: at small strain W/Wc ~ 1e-12, and ln(1 + x) formed as
            // ln(q) would keep only ε/x of the energy's digits.
            Some(wc * (w / wc).ln_1p()),
            1.0 / q,
            -1.0 / (wc * q * q),
            with_tangent,
        )
    }
}
