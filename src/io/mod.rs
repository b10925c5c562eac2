//! Experiment files in, results out. Every output is written to a temporary
//! file in the target folder and renamed into place, so a failed or
//! interrupted run never leaves a half-written file.

pub mod finite;
pub mod outputs;
mod targets;
pub mod vtk;

pub use outputs::Outputs;

use crate::error::{Error, Result};
use crate::experiment::uniaxial::PathPoint;
use crate::experiment::TestParams;
use crate::law::LawParams;
use crate::solver::SolverOptions;
use crate::specimen::SpecimenParams;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// An experiment file: specimen, law, test, solver and output sections.
/// Every field has a default from the paper (Table 1, the 10 mm BCC cube,
/// 1 % tension), so an empty file is the paper's test.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Experiment {
    pub specimen: SpecimenParams,
    pub law: LawParams,
    pub test: TestParams,
    pub solver: SolverOptions,
    pub output: OutputParams,
}

/// Where results go (CLI flags override these).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// JSON summary path.
    pub json: Option<String>,
    /// CSV load-path path.
    pub csv: Option<String>,
}

impl Experiment {
    /// Parses an experiment from TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let exp: Experiment = toml::from_str(text).map_err(|e| Error::Parse {
            path: origin.to_string(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        exp.validate()?;
        Ok(exp)
    }

    /// Reads and validates an experiment file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::ReadFile {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    pub fn validate(&self) -> Result<()> {
        self.specimen.check_si()?;
        self.specimen.validate()?;
        self.law.check_si()?;
        self.law.validate()?;
        self.test.validate()?;
        // The measurement sphere lies inside the specimen: one wider than
        // the specimen's smaller side would hold the grips' particles too.
        let side = self.specimen.length_m.min(self.specimen.width_m);
        if self.test.measurement_sphere_diameter_m > side {
            return Err(Error::invalid(
                "test.measurement_sphere_diameter_m",
                crate::error::num(self.test.measurement_sphere_diameter_m),
                &format!(
                    "at most the specimen's smaller side, {} m (specimen.length_m and specimen.width_m) [m]",
                    crate::error::num(side)
                ),
            ));
        }
        self.solver.validate()
    }
}

/// Writes `bytes` to `path` atomically (temporary file + rename): a
/// one-file [`Outputs`] transaction.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut out = Outputs::new();
    out.file("output", path)?;
    out.stage(path, bytes)?;
    out.commit()
}

/// Serialises `value` as pretty JSON, refusing a non-finite number in it
/// (serde_json would write `null`): a NaN result is a failed run.
pub fn to_json<T: Serialize>(value: &T) -> Result<String> {
    check_finite(value)?;
    Ok(serde_json::to_string_pretty(value).expect("serialisable") + "\n")
}

/// Fails naming the first non-finite number in `value` (its path in the
/// document). Every command runs its result through this before printing.
pub fn check_finite<T: Serialize + ?Sized>(value: &T) -> Result<()> {
    match finite::first_non_finite(value) {
        None => Ok(()),
        Some((path, v)) => Err(Error::Solver(format!(
            "the result is not finite: `{path}` = {v} (the run diverged or a measurement had no particles; nothing was written)"
        ))),
    }
}

/// The load path as CSV, one row per converged step.
pub fn path_csv(path: &[PathPoint]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let header = [
        "step",
        "unloading",
        "strain",
        "stress_sphere_pa",
        "stress_sphere_uncorrected_pa",
        "stress_grip_pa",
        "stress_grip_occupied_pa",
        "grip_force_n",
        "lateral_strain_y",
        "lateral_strain_z",
        "sphere_strain_xx",
        "sphere_strain_yy",
        "sphere_strain_zz",
        "energy_j",
        "iterations",
        "unbalanced_ratio",
        "pinned_ratio",
    ];
    w.write_record(header).expect("in-memory write");
    for p in path {
        let m = &p.measurement;
        let row = [
            p.step.to_string(),
            p.unloading.to_string(),
            format!("{:e}", m.strain),
            format!("{:e}", m.stress_sphere_pa),
            format!("{:e}", m.stress_sphere_uncorrected_pa),
            format!("{:e}", m.stress_grip_pa),
            format!("{:e}", m.stress_grip_occupied_pa),
            format!("{:e}", m.grip_force_n),
            format!("{:e}", m.lateral_strain_y),
            format!("{:e}", m.lateral_strain_z),
            format!("{:e}", m.sphere_strain[0]),
            format!("{:e}", m.sphere_strain[1]),
            format!("{:e}", m.sphere_strain[2]),
            format!("{:e}", p.energy_j),
            p.iterations.to_string(),
            format!("{:e}", p.unbalanced_ratio),
            format!("{:e}", p.pinned_ratio),
        ];
        w.write_record(&row).expect("in-memory write");
    }
    String::from_utf8(w.into_inner().expect("flush")).expect("utf-8")
}
