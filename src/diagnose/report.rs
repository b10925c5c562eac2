//! The diagnosis as a folder a person reads: `index.html` and `summary.md`
//! (the same content), the plots as SVG, the fits as a table.

use super::data::Dataset;
use super::{Diagnosis, Fit};
use crate::error::Result;
use crate::io;
use crate::render::doc::{self, Block};
use crate::render::plot::{self, Quantity};
use crate::sweep::{FigureId, Point, Series, SeriesKind, Sweep};
use std::path::Path;

fn stress_series(label: &str, kind: SeriesKind, data: &Dataset, values: &[f64]) -> Series {
    Series::new(
        label,
        kind,
        data.rows()
            .zip(values)
            .map(|(r, v)| Point {
                x: r.strain,
                stress_pa: Some(*v),
                ..Point::default()
            })
            .collect(),
    )
}

/// The data and the models as a figure: measured stress (and ν where the
/// data have lateral strain) beside the baseline and the named extension,
/// with the secant modulus stress/strain so a softening or stiffening
/// shows as a slope. Shared by `diagnose --report` and `rubberdem report`.
pub fn fit_sweep(d: &Diagnosis, id: FigureId, title: &str) -> Sweep {
    let mut fit = Sweep::new(id, title, "axial strain [%]", 100.0, String::new());
    let series =
        |label: &str, kind: SeriesKind, values: &mut dyn Iterator<Item = (f64, Option<f64>)>| {
            Series::new(
                label,
                kind,
                d.data
                    .rows()
                    .zip(values)
                    .map(|(r, (stress, lateral))| Point {
                        x: r.strain,
                        stress_pa: Some(stress),
                        // Secant modulus and eq. 2's ratio; undefined at zero strain.
                        young_modulus_pa: (r.strain != 0.0).then(|| stress / r.strain),
                        poisson_ratio: lateral.filter(|_| r.strain != 0.0).map(|l| -l / r.strain),
                        ..Point::default()
                    })
                    .collect(),
            )
        };
    let has_lateral = d.data.rows().any(|r| r.lateral_strain.is_some());
    let model = |f: &Fit| -> Vec<(f64, Option<f64>)> {
        f.predicted
            .iter()
            .map(|p| (p.0, has_lateral.then_some(p.1)))
            .collect()
    };
    fit.series.push(series(
        "measured",
        SeriesKind::Measured,
        &mut d.data.rows().map(|r| (r.stress_pa, r.lateral_strain)),
    ));
    fit.series.push(series(
        "baseline (paper's model)",
        SeriesKind::Finite,
        &mut model(&d.baseline).into_iter(),
    ));
    if let Some(chosen) = d
        .fits
        .iter()
        .find(|f| f.cause == d.cause && f.cause != super::Cause::None)
    {
        fit.series.push(series(
            &format!("extended: {}", chosen.law),
            SeriesKind::Finite,
            &mut model(chosen).into_iter(),
        ));
    }
    fit
}

/// The readable folder's files, named relative to it: `index.html`,
/// `summary.md` and the SVG panels.
pub fn files(d: &Diagnosis) -> Vec<(String, String)> {
    let data = &d.data;
    let measured: Vec<f64> = data.rows().map(|r| r.stress_pa).collect();
    let chosen = d
        .fits
        .iter()
        .find(|f| f.cause == d.cause)
        .unwrap_or(&d.baseline);
    let fit = fit_sweep(d, FigureId::DiagnoseFit, "measured data and the models");
    let residual = |f: &Fit| -> Vec<f64> {
        measured
            .iter()
            .zip(&f.predicted)
            .map(|(m, p)| m - p.0)
            .collect()
    };
    let mut res = Sweep::new(
        FigureId::DiagnoseResiduals,
        "residual (measured - model)",
        "axial strain [%]",
        100.0,
        String::new(),
    );
    res.series.push(stress_series(
        "baseline residual",
        SeriesKind::Measured,
        data,
        &residual(&d.baseline),
    ));
    if d.cause != super::Cause::None {
        res.series.push(stress_series(
            &format!("{} residual", chosen.law),
            SeriesKind::Finite,
            data,
            &residual(chosen),
        ));
    }
    let mut panels = Vec::new();
    for s in [&fit, &res] {
        if let Some(svg) = plot::panel(s, Quantity::Stress) {
            panels.push((format!("{}_stress", s.id), svg));
        }
    }
    let st = &d.statistics;
    let opt = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:+.2}"));
    let blocks = vec![
        Block::Paragraph(d.summary.clone()),
        Block::Paragraph(format!("Ranking: {}.", d.confidence)),
        Block::Figure {
            id: "figure-fit".into(),
            caption: "Measured stress, the paper's model and the extended model; below, their residuals".into(),
            panels: panels.clone(),
        },
        Block::Table {
            id: "table-fits".into(),
            caption: "Every candidate: held-out RMSE (5-fold), gain over the baseline, AIC difference, fitted parameters".into(),
            header: ["cause", "law", "held-out RMSE [MPa]", "gain", "delta AIC", "parameters"].iter().map(|s| s.to_string()).collect(),
            rows: d
                .fits
                .iter()
                .map(|f| {
                    vec![
                        f.cause.name().into(),
                        f.law.into(),
                        format!("{:.4}", 1e-6 * f.heldout_rmse_pa),
                        format!("{:.3}", f.gain),
                        format!("{:.1}", f.aic - d.baseline.aic),
                        f.parameters.iter().map(|(k, v)| format!("{k} {v:.4e}")).collect::<Vec<_>>().join("; "),
                    ]
                })
                .collect(),
        },
        Block::Table {
            id: "table-statistics".into(),
            caption: "What the baseline misses: residual statistics (differences in noise levels)".into(),
            header: vec!["statistic".into(), "value".into()],
            rows: vec![
                vec!["noise of the stress [MPa]".into(), format!("{:.4}", 1e-6 * st.noise_pa)],
                vec!["baseline RMSE / noise".into(), format!("{:.2}", st.rmse_over_noise)],
                vec!["runs test z (|z| > 3: structure)".into(), format!("{:+.2}", st.runs_z)],
                vec!["correlation of residual with strain^2".into(), format!("{:+.3}", st.corr_strain_squared)],
                vec!["loading - unloading".into(), opt(st.loading_minus_unloading)],
                vec!["tension - compression".into(), opt(st.tension_minus_compression)],
                vec!["fast - slow".into(), opt(st.fast_minus_slow)],
                vec!["stress at the end / range".into(), format!("{:+.4}", st.stress_at_end_over_range)],
                vec!["lateral RMSE / noise".into(), opt(st.lateral_rmse_over_noise)],
            ],
        },
        Block::Table {
            id: "table-finite".into(),
            caption: "The baseline on the finite specimen (sliding grips, grip stress / occupied area) beside the periodic cell".into(),
            header: vec!["strain [%]".into(), "finite [MPa]".into(), "periodic [MPa]".into()],
            rows: d
                .finite_confirmation
                .iter()
                .map(|(e, f, p)| vec![format!("{:.3}", 100.0 * e), format!("{:.4}", 1e-6 * f), format!("{:.4}", 1e-6 * p)])
                .collect(),
        },
    ];
    let title = format!("rubberdem diagnosis: {}", d.cause.name());
    let mut out: Vec<(String, String)> = panels
        .into_iter()
        .map(|(name, svg)| (format!("{name}.svg"), svg))
        .collect();
    out.push(("summary.md".into(), doc::markdown(&title, &blocks)));
    out.push(("index.html".into(), doc::html(&title, &blocks)));
    out
}

/// Writes the [`files`] into `dir`, all or nothing.
pub fn write(d: &Diagnosis, dir: &Path) -> Result<()> {
    let mut out = io::Outputs::new();
    out.dir("--report", dir)?;
    for (name, text) in files(d) {
        out.stage(&dir.join(name), text.as_bytes())?;
    }
    out.commit()
}
