//! Tension–compression asymmetry of the whole bond: the linear contact
//! bond's energy W (normal and shear alike) scaled by g(δ) = 1 + (r_c − 1)
//! s(δ), s(δ) = ½ (1 − tanh(δ/(w L0))), δ = L − L0: a compressed bond is r_c
//! times as stiff as a stretched one, switched smoothly over a stretch w.
//! Why the whole bond: BCC's E along \[100\] is set mostly by ks (E → 3ks/a
//! for kn ≫ ks), so an asymmetric normal spring alone (`bilinear_normal`)
//! cannot move the specimen's compression modulus by the 30–50 % rubbers
//! show. E = g W is an energy: forces g ∇W + W g' ∇δ, exact tangent below.
//! r_c = `compression_ratio` (1 = linear), w = `switch_stretch`.
//! Diagnosis cause `tension_compression_asymmetry`.

use super::compose::{Composed, Part};
use super::contract::{
    BondKinematics, BondPhysics, BondResponse, LawEntry, Matrix6, ParamSpec, Vector6,
};
use super::params::LawParams;
use nalgebra::Matrix3;

pub const NAME: &str = "asymmetric_bond";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "whole-bond tension/compression asymmetry: the linear bond's energy x (1 + (r_c - 1) s(delta)), s a smooth step to compression ([law.parameters] compression_ratio r_c > 0, switch_stretch w > 0)",
    parameters: &[COMPRESSION_RATIO, SWITCH_STRETCH],
    build: |p: &LawParams| {
        let compression_ratio = p.value(&COMPRESSION_RATIO)?;
        let switch_stretch = p.value(&SWITCH_STRETCH)?;
        Ok(Box::new(Composed::new(NAME, p, AsymmetricBond {
            compression_ratio,
            switch_stretch,
        })?))
    },
};

const COMPRESSION_RATIO: ParamSpec = ParamSpec {
    name: "compression_ratio",
    unit: "",
    default: 1.0,
    valid: |v| v.is_finite() && v > 0.0,
    allowed: "a finite number > 0",
    working: 1.5,
    meaning: "stiffness of the whole bond in compression / in tension",
};

const SWITCH_STRETCH: ParamSpec = ParamSpec {
    name: "switch_stretch",
    unit: "",
    default: 1e-4,
    valid: |v| v.is_finite() && v > 0.0,
    allowed: "a finite number > 0",
    working: 1e-4,
    meaning:
        "normal stretch over which the bond switches from its tension to its compression stiffness",
};

#[derive(Debug, Clone)]
pub struct AsymmetricBond {
    pub compression_ratio: f64,
    pub switch_stretch: f64,
}

impl AsymmetricBond {
    /// (g, g', g'') at the normal elongation `d` of a bond of length `l0`.
    fn factor(&self, d: f64, l0: f64) -> (f64, f64, f64) {
        let h = self.switch_stretch * l0;
        let t = (d / h).tanh();
        let k = self.compression_ratio - 1.0;
        let sech2 = 1.0 - t * t;
        (
            1.0 + 0.5 * k * (1.0 - t),
            -0.5 * k * sech2 / h,
            k * t * sech2 / (h * h),
        )
    }
}

impl Part for AsymmetricBond {
    /// At δ = 0 exactly, W = 0 and ∇W = 0: the tangent is g(0) H, the mean
    /// of the tension and compression stiffness.
    fn small_strain_stiffness(&self, phys: &BondPhysics) -> (f64, f64) {
        let g = 0.5 * (1.0 + self.compression_ratio);
        (g * phys.kn, g * phys.ks)
    }

    fn apply(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        _state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        if self.compression_ratio == 1.0 {
            return base;
        }
        let l = kin.r.norm();
        let n = kin.r / l;
        let (g, g1, g2) = self.factor(l - phys.length0, phys.length0);
        let w = base.energy.unwrap_or(0.0);
        // ∇δ = (n, 0): δ depends on r only.
        let mut dd = Vector6::zeros();
        dd.fixed_rows_mut::<3>(0).copy_from(&n);
        let mut r = base;
        r.energy = Some(g * w);
        r.grad = g * base.grad + (w * g1) * dd;
        if with_tangent {
            let mut hd = Matrix6::zeros();
            hd.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&((Matrix3::identity() - n * n.transpose()) / l));
            r.hess = g * base.hess
                + g1 * (base.grad * dd.transpose() + dd * base.grad.transpose())
                + (w * g2) * dd * dd.transpose()
                + (w * g1) * hd;
        }
        r
    }
}
