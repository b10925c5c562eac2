//! `rubberdem report`: the paper's study reproduced and verified, as one
//! self-contained HTML page (SVG inline), the same as Markdown, and every
//! number as JSON. Each number is computed by the run that writes it; the
//! paper's come from `reference/`.

mod build;
mod format;
mod sections;
mod verification;

pub use build::build;
use format::*;
pub use sections::document;
use verification::verification;

use crate::crosscheck::{self, Row};
use crate::diagnose::{self, Diagnosis};
use crate::error::Result;
use crate::experiment::periodic::check_lattice_stable;
use crate::io::{self, Experiment};
use crate::law::{self, LawParams, PeerModel};
use crate::peers;
use crate::progress::Progress;
use crate::render::doc::{self, Block};
use crate::render::plot::{self, short, Quantity};
use crate::specimen::{Packing, SpecimenParams};
use crate::study::design::{self, Design, InverseRow};
use crate::study::tyre::{self, TyreStudy};
use crate::study::{
    self, reference, Check, Fidelity, FigureId, MidPlane, SeriesKind, StudyOptions, Sweep,
};
use crate::theory::{self, Directional};
use serde::Serialize;
use std::path::Path;
use std::time::{Duration, Instant};

/// Options of the report.
#[derive(Debug, Clone, Copy)]
pub struct ReportOptions {
    pub fidelity: Fidelity,
    /// Run the installed peers (LAMMPS, YADE) on the crosscheck cases.
    pub peers: bool,
    pub peer_timeout: Duration,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            fidelity: Fidelity::Quick,
            peers: true,
            peer_timeout: Duration::from_secs(600),
        }
    }
}

/// Directional elastic constants of one lattice, for the discrepancies.
#[derive(Debug, Clone, Serialize)]
pub struct AnisotropyRow {
    pub packing: Packing,
    pub kn_over_ks: f64,
    pub directional: std::result::Result<Directional, String>,
}

/// One crosscheck case run by the peers.
#[derive(Debug, Clone, Serialize)]
pub struct PeerCase {
    pub case: String,
    /// The crosscheck's tolerance on E and ν (relative).
    pub tolerance: f64,
    pub rows: Vec<Row>,
    pub passed: bool,
}

/// Wall time of a part of the report.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    pub part: String,
    pub seconds: f64,
}

/// Everything the report shows, as data (written as report.json).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub version: &'static str,
    pub fidelity: Fidelity,
    pub sweeps: Vec<Sweep>,
    pub midplane: Vec<MidPlane>,
    pub tyre: TyreStudy,
    /// `diagnose` on the reconstructed tyre curve: one law, one parameter set.
    pub tyre_diagnosis: Diagnosis,
    /// `diagnose` on a real rubber's measured curve (Kawabata et al. 1981).
    pub real_rubber_diagnosis: Diagnosis,
    pub inverse: Vec<InverseRow>,
    pub anisotropy: Vec<AnisotropyRow>,
    /// "Can a bonded lattice be rubber?"
    pub rubber: study::rubber::RubberLimit,
    /// ... and with a volumetric term it can.
    pub incompressible: study::incompressible::IncompressibleStudy,
    pub peer_cases: Vec<PeerCase>,
    pub checks: Vec<Check>,
    pub passed: bool,
    pub peers: Vec<(String, String)>,
    pub machine: String,
    pub timings: Vec<Timing>,
    pub wall_time_s: f64,
}

/// The report's files, named relative to its folder: `index.html`,
/// `report.md`, `report.json` and the SVG panels. Fails on a non-finite
/// number in the report's data.
pub fn files(r: &Report) -> Result<Vec<(String, String)>> {
    let json = io::to_json(r)?;
    let (title, blocks, panels) = document(r);
    let mut out: Vec<(String, String)> = panels
        .into_iter()
        .map(|(name, svg)| (format!("{name}.svg"), svg))
        .collect();
    out.push(("report.json".into(), json));
    out.push(("report.md".into(), doc::markdown(&title, &blocks)));
    out.push(("index.html".into(), doc::html(&title, &blocks)));
    Ok(out)
}

/// Writes the report's [`files`] into `dir`, all or nothing.
pub fn write(r: &Report, dir: &Path) -> Result<()> {
    let mut out = io::Outputs::new();
    out.dir("--out", dir)?;
    for (name, text) in files(r)? {
        out.stage(&dir.join(name), text.as_bytes())?;
    }
    out.commit()
}
