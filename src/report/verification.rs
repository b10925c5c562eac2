//! The verification at the end of the report: every check grouped by
//! kind (folded unless one failed) and the crosscheck, as a table and as a
//! picture.

use super::*;
use crate::sweep::{Point, Series};

/// The kind of a check, from its name: the report's checks are named by
/// what they verify ("BCC kn/ks 2: periodic cell E = closed form", "fig4:
/// ...", "inverse design ...", "incompressible: ...").
fn check_group(name: &str) -> &'static str {
    let first = name.split([' ', ':']).next().unwrap_or("");
    match first {
        "SC" | "BCC" | "FCC" | "HCP" => {
            "closed forms: periodic cell vs the lattice's closed-form E and nu"
        }
        f if f.starts_with("fig") => {
            "figures: periodic cell vs exact theory, finite specimen invariants"
        }
        "inverse" => "inverse design: the designed E* and kn/ks run forward again",
        "incompressible" => "volumetric extension: calibration and closed forms",
        "rubber" => "rubber limit: directional E and nu of every packing",
        "explicit" => "explicit dynamics vs the static solver",
        f if ["lammps", "yade"]
            .iter()
            .any(|p| f.to_ascii_lowercase().starts_with(p)) =>
        {
            "crosscheck: LAMMPS and YADE vs rubberdem"
        }
        _ => "other checks",
    }
}

/// The series kind of a crosscheck row's code: LAMMPS or YADE (any of
/// their models), None for rubberdem and theory.
fn peer_kind(code: &str) -> Option<SeriesKind> {
    let lower = code.to_ascii_lowercase();
    if lower.starts_with("lammps") {
        Some(SeriesKind::Lammps)
    } else if lower.starts_with("yade") {
        Some(SeriesKind::Yade)
    } else {
        None
    }
}

/// The crosscheck as a picture: every peer's E and ν against rubberdem's
/// on each case, inside the tolerance band. None without peer results.
fn crosscheck_figure(r: &Report, panels: &mut Vec<(String, String)>) -> Option<Block> {
    let mut s = Sweep::new(
        FigureId::Crosscheck,
        "Crosscheck: each peer's E and nu against rubberdem's on the same specimen",
        "crosscheck case",
        1.0,
        String::new(),
    );
    let mut cases = Vec::new();
    for (k, c) in r.peer_cases.iter().enumerate() {
        let x = (k + 1) as f64;
        cases.push(format!("{} = {}", k + 1, c.case));
        for row in c.rows.iter().filter(|row| row.status == "ok") {
            let Some(kind) = peer_kind(&row.code) else {
                continue;
            };
            let point = Point {
                x,
                difference_e: row.rel_diff_e,
                difference_nu: row.rel_diff_nu,
                ..Point::default()
            };
            match s.series.iter_mut().find(|q| q.label == row.code) {
                Some(q) => q.points.push(point),
                None => s
                    .series
                    .push(Series::new(row.code.clone(), kind, vec![point])),
            }
        }
        for (label, sign) in [("tolerance +", 1.0), ("tolerance -", -1.0)] {
            let point = Point {
                x,
                difference_e: Some(sign * c.tolerance),
                difference_nu: Some(sign * c.tolerance),
                ..Point::default()
            };
            match s.series.iter_mut().find(|q| q.label == label) {
                Some(q) => q.points.push(point),
                None => s
                    .series
                    .push(Series::new(label, SeriesKind::Theory, vec![point])),
            }
        }
    }
    s.x_categories = (1..=r.peer_cases.len()).map(|k| k.to_string()).collect();
    let mut fig = Vec::new();
    for q in [Quantity::DifferenceE, Quantity::DifferenceNu] {
        if s.series.iter().any(|x| x.kind != SeriesKind::Theory) {
            if let Some(svg) = plot::panel(&s, q) {
                let name = format!("{}_{}", s.id, q.name());
                panels.push((name.clone(), svg.clone()));
                fig.push((name, svg));
            }
        }
    }
    (!fig.is_empty()).then(|| Block::Figure {
        id: "figure-crosscheck".into(),
        caption: format!(
            "{}. What to look at: every LAMMPS and YADE marker inside the black band (the crosscheck tolerance around rubberdem's value, 0 %). Cases: {}.",
            s.title,
            cases.join("; ")
        ),
        panels: fig,
    })
}

/// The gripped load path of the first crosscheck case that has one in more
/// than one code: grip stress vs strain from each code's relaxed states
/// (rubberdem's static solution, LAMMPS's and YADE's relaxed states).
fn crosscheck_path_figure(r: &Report, panels: &mut Vec<(String, String)>) -> Option<Block> {
    let case = r.peer_cases.iter().find(|c| {
        c.rows
            .iter()
            .filter(|row| row.path.len() > 1 && row.status != "reference")
            .count()
            > 0
    })?;
    let mut s = Sweep::new(
        FigureId::CrosscheckPath,
        "Crosscheck: the gripped test's load path in every code",
        "axial strain [%]",
        100.0,
        String::new(),
    );
    for row in case.rows.iter().filter(|row| !row.path.is_empty()) {
        // Every code starts from the bonded reference at rest: the origin
        // begins rubberdem's line.
        let origin = (row.status == "reference").then_some([0.0, 0.0]);
        let kind = peer_kind(&row.code).unwrap_or(SeriesKind::Finite);
        let points = origin
            .iter()
            .chain(&row.path)
            .map(|&[strain, stress]| Point {
                x: strain,
                stress_pa: Some(stress),
                ..Point::default()
            })
            .collect();
        s.series.push(Series::new(row.code.clone(), kind, points));
    }
    let svg = plot::panel(&s, Quantity::Stress)?;
    let name = format!("{}_{}", s.id, Quantity::Stress.name());
    panels.push((name.clone(), svg.clone()));
    Some(Block::Figure {
        id: "figure-crosscheck-path".into(),
        caption: format!(
            "{}: {} (grip reaction over the occupied cross-section vs the grips' strain, each relaxed state). What to look at: {}.",
            s.title,
            case.case,
            super::format::what_to_look_at(FigureId::CrosscheckPath)
        ),
        panels: vec![(name, svg)],
    })
}

/// The verification at the end: every check grouped by kind, then the
/// crosscheck table.
pub(super) fn verification(r: &Report, panels: &mut Vec<(String, String)>) -> Vec<Block> {
    let mut b = vec![heading(2, "Verification", "verification")];
    b.push(Block::Paragraph("Every check of the report: its value, the independent reference it is compared with (a closed form, exact theory, another code), their relative difference and the tolerance, grouped by kind. A group with a failure is open and highlighted; the others are folded.".into()));
    let header: Vec<String> = [
        "check",
        "value",
        "reference",
        "rel. diff",
        "tolerance",
        "result",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut groups: Vec<(&'static str, Vec<&Check>)> = Vec::new();
    for c in &r.checks {
        let g = check_group(&c.name);
        match groups.iter_mut().find(|(name, _)| *name == g) {
            Some((_, v)) => v.push(c),
            None => groups.push((g, vec![c])),
        }
    }
    for (g, checks) in groups {
        let failed = checks.iter().filter(|c| !c.passed).count();
        b.push(Block::Details {
            summary: format!(
                "{g}: {} of {} pass{}",
                checks.len() - failed,
                checks.len(),
                if failed > 0 { " — FAILED" } else { "" }
            ),
            open: failed > 0,
            blocks: vec![Block::Table {
                id: format!("table-verification-{}", g.split(' ').next().unwrap_or(g)),
                caption: g.to_string(),
                header: header.clone(),
                rows: checks
                    .iter()
                    .map(|c| {
                        vec![
                            c.name.clone(),
                            sci(c.value),
                            c.reference.map_or("-".to_string(), sci),
                            format!("{:.2e}", c.deviation),
                            format!("{:.0e}", c.tolerance),
                            pass(c.passed),
                        ]
                    })
                    .collect(),
            }],
        });
    }
    b.push(heading(3, "Crosscheck with LAMMPS and YADE", "crosscheck"));
    b.extend(crosscheck_figure(r, panels));
    b.extend(crosscheck_path_figure(r, panels));
    let mut rows = Vec::new();
    for c in &r.peer_cases {
        for row in &c.rows {
            rows.push(vec![
                row.code.clone(),
                row.version.clone(),
                row.case.clone(),
                mpa(row.young_modulus_pa),
                num(row.poisson_ratio),
                row.rel_diff_e
                    .map_or("-".into(), |v| format!("{:+.3} %", 100.0 * v)),
                row.rel_diff_nu
                    .map_or("-".into(), |v| format!("{:+.3} %", 100.0 * v)),
                row.status.clone(),
            ]);
        }
    }
    if rows.is_empty() {
        rows.push(vec![
            "LAMMPS, YADE".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "not run".into(),
        ]);
    }
    b.push(Block::Table {
        id: "table-crosscheck".into(),
        caption: "The same specimen run by each code, measured by rubberdem's definitions".into(),
        header: [
            "code",
            "version",
            "case",
            "E [MPa]",
            "nu",
            "rel. diff E",
            "rel. diff nu",
            "status",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    });
    b
}
