//! The bond-law section of an experiment file: the name of the law, the
//! fields every law shares (E*, kn/ks, friction) and the law's own
//! parameters, with their checks and the deformability method (eq. 1).

use super::contract::ParamSpec;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// kn/ks as a label, `kn/ks 4.5`, or `ks = 0` for central bonds (the
/// input `inf`): a label echoes the input, and no text prints `inf`.
pub fn kn_over_ks_label(kn_over_ks: f64) -> String {
    if kn_over_ks.is_finite() {
        format!("kn/ks {kn_over_ks}")
    } else {
        "ks = 0".into()
    }
}

/// The bond-law section of an experiment file. Defaults are Table 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LawParams {
    /// Registered law name (`rubberdem validate-law --list`).
    pub name: String,
    /// Particle effective modulus E* \[Pa\]; kn = π R E*/2 (eq. 1).
    pub estar_pa: f64,
    /// Normal-to-shear stiffness ratio kn/ks [-]; `inf` means ks = 0
    /// (central bonds). Not YADE's `poisson`, which is ks/kn.
    pub kn_over_ks: f64,
    /// Inter-particle friction μ [-] (Table 1: 0.2). Echoed only: with
    /// unbreakable bonds no contact ever slides.
    pub friction: f64,
    /// Extra parameters of a particular law, by name (SI units, named in the
    /// law's documentation). Unknown names are refused by the law.
    pub parameters: BTreeMap<String, f64>,
}

impl Default for LawParams {
    fn default() -> Self {
        LawParams {
            name: super::linear_contact::NAME.to_string(),
            estar_pa: 20e6,
            kn_over_ks: 4.5,
            friction: 0.2,
            parameters: BTreeMap::new(),
        }
    }
}

impl LawParams {
    /// Checks the fields every law shares.
    pub fn validate(&self) -> Result<()> {
        // Any consistent unit system here (see `check_si` for SI inputs).
        crate::error::check_range("law.estar_pa", self.estar_pa, 1e-30, 1e30, "Pa")?;
        if self.kn_over_ks != f64::INFINITY
            && !(self.kn_over_ks.is_finite() && (1e-2..=1e6).contains(&self.kn_over_ks))
        {
            return Err(Error::invalid(
                "law.kn_over_ks",
                crate::error::num(self.kn_over_ks),
                "a number from 1e-2 to 1e6, or inf for ks = 0",
            ));
        }
        crate::error::check_range("law.friction", self.friction, 0.0, 10.0, "")?;
        Ok(())
    }

    /// The physical range of SI inputs (experiment files, CLI flags): E*
    /// from 1 kPa (a soft gel) to 1 TPa (diamond).
    pub fn check_si(&self) -> Result<()> {
        crate::error::check_range("law.estar_pa", self.estar_pa, 1e3, 1e12, "Pa")
    }

    /// kn and ks of a bond between spheres of radius `radius`: the
    /// deformability method of PFC, E* = 2 kn/(π R) (eq. 1).
    pub fn stiffness(&self, radius: f64) -> (f64, f64) {
        let kn = std::f64::consts::PI * radius * self.estar_pa / 2.0;
        (kn, kn / self.kn_over_ks)
    }

    /// Refuses law-specific parameters the law does not declare.
    pub fn check_parameters(&self, declared: &[ParamSpec]) -> Result<()> {
        for (k, v) in &self.parameters {
            if !declared.iter().any(|p| p.name == k) {
                let names: Vec<&str> = declared.iter().map(|p| p.name).collect();
                return Err(Error::invalid(
                    &format!("law.parameters.{k}"),
                    crate::error::num(*v),
                    &format!("a parameter of law `{}`: one of {names:?}", self.name),
                ));
            }
        }
        Ok(())
    }

    /// The value of the declared parameter `spec` (its default if unset),
    /// refused unless the law accepts it, naming the field and the range.
    pub fn value(&self, spec: &ParamSpec) -> Result<f64> {
        self.parameter(spec.name, spec.default, spec.valid, spec.allowed)
    }

    /// The law parameter `name` (or `default`), refused unless `valid`,
    /// naming the field and the `allowed` range.
    fn parameter(
        &self,
        name: &str,
        default: f64,
        valid: fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64> {
        let v = self.parameters.get(name).copied().unwrap_or(default);
        // Whatever the law allows, a finite value stays within ±1e12 and
        // is 0 or at least 1e-12 in magnitude (no overflow, no denormals
        // in the forces it makes); +inf only where the law gives it a
        // meaning (`valid` accepts it).
        let tame = v.is_infinite() || v == 0.0 || (1e-12..=1e12).contains(&v.abs());
        if tame && valid(v) {
            Ok(v)
        } else {
            Err(Error::invalid(
                &format!("law.parameters.{name}"),
                crate::error::num(v),
                &format!("{allowed}; finite values 0 or of magnitude 1e-12 to 1e12"),
            ))
        }
    }
}
