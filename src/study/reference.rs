//! The paper's published values, embedded from `reference/` (each file
//! names its source). The report plots them as markers and compares; they
//! are data, not targets.

use crate::error::{Error, Result};
use serde::Deserialize;

const VALUES: &str = include_str!("../../reference/paper_values.toml");
const TABLE2: &str = include_str!("../../reference/paper_table2.csv");
/// Measured uniaxial tension of a real rubber (Kawabata et al. 1981), in
/// `diagnose`'s CSV format; the file's header cites the source.
pub const KAWABATA1981_UNIAXIAL: &str = include_str!("../../reference/kawabata1981_uniaxial.csv");

/// One value the paper states in its text.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperValue {
    pub id: String,
    pub quantity: String,
    pub value: f64,
    pub x_from: Option<f64>,
    pub x_to: Option<f64>,
    pub source: String,
}

#[derive(Deserialize)]
struct Values {
    value: Vec<PaperValue>,
}

/// Every value of `reference/paper_values.toml`.
pub fn values() -> Result<Vec<PaperValue>> {
    toml::from_str::<Values>(VALUES)
        .map(|v| v.value)
        .map_err(|e| Error::Solver(format!("reference/paper_values.toml: {e}")))
}

/// The value with this id.
pub fn value(id: &str) -> Result<f64> {
    values()?
        .into_iter()
        .find(|v| v.id == id)
        .map(|v| v.value)
        .ok_or_else(|| Error::Solver(format!("reference/paper_values.toml has no value `{id}`")))
}

/// One row of Table 2: E* and kn/ks over a strain range.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Table2Row {
    pub estar_pa: f64,
    pub kn_over_ks: f64,
    pub strain_from: f64,
    pub strain_to: f64,
}

/// Table 2 of the paper, in strain order.
pub fn table2() -> Result<Vec<Table2Row>> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(TABLE2.as_bytes());
    reader
        .deserialize()
        .collect::<std::result::Result<Vec<Table2Row>, _>>()
        .map_err(|e| Error::Solver(format!("reference/paper_table2.csv: {e}")))
}
