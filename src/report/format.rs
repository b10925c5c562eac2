//! Small formatters and the per-sweep blocks (tables, figures) the sections use.

use super::*;

pub(super) fn mpa(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.4}", 1e-6 * v))
}

pub(super) fn num(v: Option<f64>) -> String {
    // No "-0.0000" for a ν that is zero to rounding.
    v.map_or("-".into(), |v| {
        format!("{:.4}", if v.abs() < 5e-5 { 0.0 } else { v })
    })
}

/// Four decimals, with no "-0.0000" for a value that is zero to rounding.
pub(super) fn f4(v: f64) -> String {
    num(Some(v))
}

pub(super) fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

pub(super) fn pass(p: bool) -> String {
    if p { "pass" } else { "FAIL" }.into()
}

pub(super) fn heading(level: u8, text: &str, id: &str) -> Block {
    Block::Heading {
        level,
        text: text.into(),
        id: id.into(),
    }
}

/// The table under a figure: each finite series point beside the periodic
/// and theory values of the same packing at the same x.
pub(super) fn sweep_table(s: &Sweep) -> Block {
    let mut rows = Vec::new();
    let has_coord = s
        .series
        .iter()
        .any(|x| x.points.iter().any(|p| p.coordination.is_some()));
    for fin in s.series.iter().filter(|x| x.kind == SeriesKind::Finite) {
        let g = fin.label.split(' ').next().unwrap_or("");
        let per = s.series(&format!("{g} periodic"));
        let th = s.series(&format!("{g} theory"));
        for p in &fin.points {
            let at = |ser: Option<&study::Series>| {
                ser.and_then(|ser| {
                    ser.points
                        .iter()
                        .find(|q| (q.x - p.x).abs() <= 1e-12 * p.x.abs().max(1.0))
                        .cloned()
                })
            };
            let (pp, tp) = (at(per), at(th));
            let mut row = vec![
                fin.label.clone(),
                short(p.x * s.x_display),
                mpa(p.young_modulus_pa),
                num(p.poisson_ratio),
                mpa(pp.as_ref().and_then(|q| q.young_modulus_pa)),
                num(pp.as_ref().and_then(|q| q.poisson_ratio)),
                mpa(tp.as_ref().and_then(|q| q.young_modulus_pa)),
                num(tp.as_ref().and_then(|q| q.poisson_ratio)),
            ];
            if has_coord {
                row.push(p.coordination.map_or("-".into(), |c| format!("{c:.3}")));
            }
            row.push(p.note.clone().unwrap_or_default());
            rows.push(row);
        }
    }
    let mut header: Vec<String> = [
        "series",
        s.x_label.as_str(),
        "E finite [MPa]",
        "nu finite",
        "E periodic [MPa]",
        "nu periodic",
        "E theory [MPa]",
        "nu theory",
    ]
    .iter()
    .map(|h| h.to_string())
    .collect();
    if has_coord {
        header.push("coordination (finite)".into());
    }
    header.push("note".into());
    Block::Table {
        id: format!("table-{}", s.id),
        caption: format!("{}: finite specimen beside the infinite lattice", s.id),
        header,
        rows,
    }
}

/// A lattice-only sweep's table (no finite series): periodic and theory.
pub(super) fn lattice_table(s: &Sweep) -> Block {
    let mut rows = Vec::new();
    for per in s.series.iter().filter(|x| x.kind == SeriesKind::Periodic) {
        let g = per.label.trim_end_matches(" periodic");
        let th = s.series(&format!("{g} theory"));
        for (k, p) in per
            .points
            .iter()
            .enumerate()
            .step_by(per.points.len().div_ceil(6).max(1))
        {
            let t = th.and_then(|t| t.points.get(k));
            rows.push(vec![
                g.to_string(),
                short(p.x * s.x_display),
                mpa(p.young_modulus_pa),
                num(p.poisson_ratio),
                mpa(t.and_then(|q| q.young_modulus_pa)),
                num(t.and_then(|q| q.poisson_ratio)),
            ]);
        }
    }
    Block::Table {
        id: format!("table-{}", s.id),
        caption: format!(
            "{}: periodic cell beside exact theory (every few points)",
            s.id
        ),
        header: vec![
            "series".into(),
            s.x_label.clone(),
            "E periodic [MPa]".into(),
            "nu periodic".into(),
            "E theory [MPa]".into(),
            "nu theory".into(),
        ],
        rows,
    }
}

/// What a reader should compare in a figure: the caption's second half.
pub(super) fn what_to_look_at(id: FigureId) -> &'static str {
    match id {
        FigureId::Fig2 => "whether the finite specimen's dots sit on the periodic cell's rings and the theory line (sliding grips: the cube behaves as the infinite lattice), and whether unloading retraces loading",
        FigureId::Fig3 => "E rising in proportion to E* while nu stays flat: E* scales the stiffness, not nu; the paper's stated nu against the flat line",
        FigureId::Fig4 => "nu of each packing against kn/ks (one marker shape per packing), and the paper's stated values (purple rings) against the lines",
        FigureId::Fig5 => "the jump of E, nu and the coordination number at the overlap where new contacts bond, against the paper's stated threshold (dashed line)",
        FigureId::Fig6 => "tension (right) against compression (left) for the same cube: symmetric at small strain, and the clamped cube's E above the infinite lattice's",
        FigureId::Fig8 => "how little the clamped cube's E changes with D0/R (more, smaller particles) and how far it stays above the periodic cell's: the grips, not the particle count, set that gap; the paper's D0/R threshold is the dashed line",
        FigureId::Fig9 => "the clamped grips' stiffening fading as the specimen gets longer",
        FigureId::Fig10 => "the one diagnosed law against the reconstructed curve (grey), which the paper produced by switching E* and kn/ks four times",
        FigureId::Fig11a | FigureId::Fig11b => "nu set by kn/ks alone (any E*), so a target nu fixes kn/ks and a target E then fixes E*",
        FigureId::Rubber => "how far each packing's nu falls from 0.5 along [110] and [111] when it is near 0.5 along [100]",
        FigureId::Incompressible => "nu approaching 0.5 with the volumetric term while E stays at its target",
        FigureId::RealRubber => "the measured points (dark) bending away from the paper's linear bond, the extended law following them, and the measured nu near 0.5 against the lattice's",
        FigureId::Crosscheck => "every peer marker inside the black tolerance band around rubberdem's value (0 %)",
        FigureId::CrosscheckPath => "the LAMMPS and YADE markers on rubberdem's line at every load step, not only at the target strain where E is read",
        FigureId::DiagnoseFit | FigureId::DiagnoseResiduals => "the residuals of the extended law against the baseline's",
    }
}

pub(super) fn figure(s: &Sweep, panels: &mut Vec<(String, String)>) -> Block {
    let mut fig = Vec::new();
    // Coordination only where it changes along x (the overlap sweep's jump).
    let varies = s.series.iter().any(|x| {
        let c: Vec<f64> = x.points.iter().filter_map(|p| p.coordination).collect();
        let lo = c.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = c.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        hi - lo > 1.0
    });
    let mut quantities = vec![
        Quantity::Stress,
        Quantity::YoungModulus,
        Quantity::PoissonRatio,
    ];
    if varies {
        quantities.push(Quantity::Coordination);
    }
    for q in quantities {
        if let Some(svg) = plot::panel(s, q) {
            let name = format!("{}_{}", s.id, q.name());
            panels.push((name.clone(), svg.clone()));
            fig.push((name, svg));
        }
    }
    Block::Figure {
        id: format!("figure-{}", s.id),
        caption: format!("{}. What to look at: {}.", s.title, what_to_look_at(s.id)),
        panels: fig,
    }
}

pub(super) fn sweep_blocks(s: &Sweep, panels: &mut Vec<(String, String)>) -> Vec<Block> {
    let mut b = vec![
        heading(2, &s.title, s.id.as_str()),
        Block::Paragraph(format!(
            "Setup: {}. Run time {:.1} s.",
            s.setup, s.wall_time_s
        )),
        figure(s, panels),
    ];
    if !s.findings.is_empty() {
        b.push(Block::List(s.findings.clone()));
    }
    if s.series.iter().any(|x| x.kind == SeriesKind::Finite) {
        b.push(sweep_table(s));
    } else {
        b.push(lattice_table(s));
    }
    b
}

pub(super) fn design_text(d: &Design) -> String {
    format!(
        "E* {:.4} MPa, kn/ks {:.4} -> E {:.4} MPa, nu {:.4}",
        1e-6 * d.estar_pa,
        d.kn_over_ks,
        1e-6 * d.young_modulus_pa,
        d.poisson_ratio
    )
}
