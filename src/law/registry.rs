//! The laws the crate ships, by name, and building one from its section
//! of an experiment file.

use super::contract::{BondLaw, LawEntry};
use super::params::LawParams;
use super::{
    asymmetric_bond, bilinear_normal, cubic_normal, linear_contact, maxwell_bond, mullins_bond,
    plastic_bond, softening_bond, volume_factor_bond, volumetric_bond,
};
use crate::error::{Error, Result};

/// Every law the crate ships. Adding a law: one file, one line here.
pub const REGISTRY: &[LawEntry] = &[
    linear_contact::ENTRY,
    cubic_normal::ENTRY,
    softening_bond::ENTRY,
    bilinear_normal::ENTRY,
    asymmetric_bond::ENTRY,
    maxwell_bond::ENTRY,
    mullins_bond::ENTRY,
    plastic_bond::ENTRY,
    volumetric_bond::ENTRY,
    volume_factor_bond::ENTRY,
];

/// Builds the law named in `params`, after checking the shared fields.
pub fn build(params: &LawParams) -> Result<Box<dyn BondLaw>> {
    params.validate()?;
    let entry = REGISTRY
        .iter()
        .find(|e| e.name == params.name)
        .ok_or_else(|| {
            let names: Vec<&str> = REGISTRY.iter().map(|e| e.name).collect();
            Error::invalid("law.name", &params.name, &format!("one of {names:?}"))
        })?;
    params.check_parameters(entry.parameters)?;
    (entry.build)(params)
}
