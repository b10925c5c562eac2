//! Sweep results as data: what a study produces and what `render`,
//! `report` and `diagnose` read (figures, series, points, checks), below
//! the study that makes them, so that drawing or diagnosing depends on data,
//! not on how the study ran.

use serde::Serialize;

pub use crate::verdict::Check;

/// Where a series comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeriesKind {
    /// rubberdem's periodic cell (infinite lattice).
    Periodic,
    /// Exact lattice theory (closed forms, condensation, Cauchy–Born).
    Theory,
    /// rubberdem's finite gripped specimen.
    Finite,
    /// A value the paper states (reference/).
    Paper,
    /// A reconstruction from the paper's data (reference/).
    Reference,
    /// A user's measured data (diagnosis).
    Measured,
    /// LAMMPS, run from rubberdem's generated input.
    Lammps,
    /// YADE, run from rubberdem's generated script.
    Yade,
}

/// One point of a series; a quantity is None where the series has none
/// (e.g. a lattice that is a mechanism, then `note` says so).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Point {
    pub x: f64,
    pub young_modulus_pa: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub coordination: Option<f64>,
    pub stress_pa: Option<f64>,
    /// A peer's E and ν relative to rubberdem's (the crosscheck picture).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub difference_e: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub difference_nu: Option<f64>,
    pub note: Option<String>,
}

impl Point {
    /// A point with E and ν.
    pub fn en(x: f64, e: f64, nu: f64) -> Point {
        Point {
            x,
            young_modulus_pa: Some(e),
            poisson_ratio: Some(nu),
            ..Point::default()
        }
    }
    /// A point whose run failed, saying why.
    pub fn failed(x: f64, e: &crate::Error) -> Point {
        Point {
            x,
            note: Some(e.to_string()),
            ..Point::default()
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Series {
    pub label: String,
    pub kind: SeriesKind,
    pub points: Vec<Point>,
}

impl Series {
    pub fn new(label: impl Into<String>, kind: SeriesKind, points: Vec<Point>) -> Series {
        Series {
            label: label.into(),
            kind,
            points,
        }
    }
}

/// Which figure a sweep is: the paper's Figs. 2–11 and the report's own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum FigureId {
    #[serde(rename = "fig2")]
    Fig2,
    #[serde(rename = "fig3")]
    Fig3,
    #[serde(rename = "fig4")]
    Fig4,
    #[serde(rename = "fig5")]
    Fig5,
    #[serde(rename = "fig6")]
    Fig6,
    #[serde(rename = "fig8")]
    Fig8,
    #[serde(rename = "fig9")]
    Fig9,
    #[serde(rename = "fig10")]
    Fig10,
    #[serde(rename = "fig11a")]
    Fig11a,
    #[serde(rename = "fig11b")]
    Fig11b,
    /// Directional E and ν of every packing (can a bonded lattice be rubber?).
    #[serde(rename = "rubber")]
    Rubber,
    /// The volumetric extension's calibration.
    #[serde(rename = "incompressible")]
    Incompressible,
    /// `diagnose` on measured data of a real rubber (reference/).
    #[serde(rename = "kawabata1981")]
    RealRubber,
    /// The crosscheck: each peer's E and ν against rubberdem's, per case.
    #[serde(rename = "crosscheck")]
    Crosscheck,
    /// The crosscheck's gripped load path in every code.
    #[serde(rename = "crosscheck_path")]
    CrosscheckPath,
    /// `rubberdem diagnose`: the fits and their residuals.
    #[serde(rename = "fit")]
    DiagnoseFit,
    #[serde(rename = "residuals")]
    DiagnoseResiduals,
}

impl FigureId {
    /// The id in file names, anchors and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            FigureId::Fig2 => "fig2",
            FigureId::Fig3 => "fig3",
            FigureId::Fig4 => "fig4",
            FigureId::Fig5 => "fig5",
            FigureId::Fig6 => "fig6",
            FigureId::Fig8 => "fig8",
            FigureId::Fig9 => "fig9",
            FigureId::Fig10 => "fig10",
            FigureId::Fig11a => "fig11a",
            FigureId::Fig11b => "fig11b",
            FigureId::Rubber => "rubber",
            FigureId::Incompressible => "incompressible",
            FigureId::RealRubber => "kawabata1981",
            FigureId::Crosscheck => "crosscheck",
            FigureId::CrosscheckPath => "crosscheck_path",
            FigureId::DiagnoseFit => "fit",
            FigureId::DiagnoseResiduals => "residuals",
        }
    }

    /// Fig. 11's two panels (the design chart and its inverse).
    pub fn is_fig11(self) -> bool {
        matches!(self, FigureId::Fig11a | FigureId::Fig11b)
    }
}

impl std::fmt::Display for FigureId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A figure of the paper, reproduced.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    pub id: FigureId,
    pub title: String,
    pub x_label: String,
    /// Factor from x to the plotted unit (100 for %, 1e-6 for MPa).
    pub x_display: f64,
    pub log_x: bool,
    /// What was run: specimen, law, test.
    pub setup: String,
    pub series: Vec<Series>,
    /// The paper's stated x positions (thresholds), drawn as vertical lines.
    pub markers_x: Vec<(f64, String)>,
    /// Names of the x values 1, 2, … when x is a category (a case), not a
    /// quantity: the axis then shows these at the integers and nothing
    /// between them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub x_categories: Vec<String>,
    pub checks: Vec<Check>,
    /// Findings in words, each computed from the series.
    pub findings: Vec<String>,
    pub wall_time_s: f64,
}

impl Sweep {
    pub fn new(id: FigureId, title: &str, x_label: &str, x_display: f64, setup: String) -> Sweep {
        Sweep {
            id,
            title: title.into(),
            x_label: x_label.into(),
            x_display,
            log_x: false,
            setup,
            series: Vec::new(),
            markers_x: Vec::new(),
            x_categories: Vec::new(),
            checks: Vec::new(),
            findings: Vec::new(),
            wall_time_s: 0.0,
        }
    }

    /// The series with this label.
    pub fn series(&self, label: &str) -> Option<&Series> {
        self.series.iter().find(|s| s.label == label)
    }
}

/// Displacements of the particles in the mid-plane z = D0/2 (Fig. 7):
/// (x, y, u_x, u_y) \[m\].
#[derive(Debug, Clone, Serialize)]
pub struct MidPlane {
    pub strain: f64,
    pub points: Vec<[f64; 4]>,
}
