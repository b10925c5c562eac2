//! Fig. 10 and Table 2: the tyre-shred tensile curve. The paper switched E*
//! during one run (Table 2) to follow a measured curve. The measured curve
//! is not published as data; `reference/tyre_shred_reconstructed.csv` is
//! rebuilt from Table 2 here: tangent modulus ∝ E* in each strain range (the
//! paper's linear E–E* relation), scaled so the first range has the tyre E
//! the paper states (≈ 20 MPa).
//!
//! The linear contact bond's energy is proportional to E* when kn/ks is
//! fixed, so the equilibrium configuration at any strain does not depend on
//! E*: one run at the first E* gives every switched curve exactly, by
//! rescaling its stresses. How the switch acts depends on the force update:
//! PFC's default (absolute normal force, incremental shear force) jumps the
//! normal forces by the E* ratio while the shear forces keep theirs, which
//! unbalances every particle; an incremental update only changes the slope.

use super::reference::{self, Table2Row};
use super::{Check, FigureId, Point, Series, SeriesKind, StudyOptions, Sweep};
use crate::error::Result;
use crate::experiment::uniaxial;
use crate::experiment::{GripMode, TestParams};
use crate::law::{self, BondLoad, LawParams};
use crate::progress::Progress;
use crate::solver::SolverOptions;
use crate::specimen::{Specimen, SpecimenParams};
use serde::Serialize;
use std::time::Instant;

/// E* of Table 2 at `strain`: the range that holds it; at a boundary the
/// range below, or with `after` the range above (what a switch moves to).
/// Strains past the table's end use its last range.
fn estar_at(table: &[Table2Row], strain: f64, after: bool) -> f64 {
    let tol = 1e-12;
    table
        .iter()
        .find(|r| {
            if after {
                strain < r.strain_to - tol
            } else {
                strain <= r.strain_to + tol
            }
        })
        .unwrap_or(&table[table.len() - 1])
        .estar_pa
}

/// The reconstructed tyre curve: (strain, stress \[Pa\], tangent modulus \[Pa\])
/// every 0.1 % strain over Table 2's range.
pub fn reconstructed_curve() -> Result<Vec<(f64, f64, f64)>> {
    let table = reference::table2()?;
    let tyre_e = reference::value("tyre_e")?;
    let scale = tyre_e / table[0].estar_pa;
    let end = table[table.len() - 1].strain_to;
    let n = (end / 0.001).round() as usize;
    let mut out = vec![(0.0, 0.0, scale * table[0].estar_pa)];
    let mut stress = 0.0;
    for k in 1..=n {
        let (e0, e1) = ((k - 1) as f64 * 0.001, k as f64 * 0.001);
        // Integrate the piecewise-constant tangent exactly across a boundary.
        let mut s = e0;
        for r in &table {
            let (a, b) = (r.strain_from.max(e0), r.strain_to.min(e1));
            if b > a {
                stress += scale * r.estar_pa * (b - a);
                s = b;
            }
        }
        debug_assert!((s - e1).abs() < 1e-12);
        out.push((e1, stress, scale * estar_at(&table, e1, false)));
    }
    Ok(out)
}

/// The CSV of `reference/tyre_shred_reconstructed.csv`.
pub fn reconstructed_csv() -> Result<String> {
    let table = reference::table2()?;
    let tyre_e = reference::value("tyre_e")?;
    let mut s = String::from(
        "# Reconstructed, not measured: the paper (Ren, Cheng & Xu, Fig. 10) publishes no data\n\
         # table for its 10 x 10 x 100 mm tyre-shred tensile test. This curve is rebuilt from\n\
         # Table 2 (reference/paper_table2.csv): in each strain range the tangent modulus is\n\
         # proportional to that range's E* (the paper's linear E-E* relation, Fig. 3), scaled so\n",
    );
    s += &format!(
        "# the first range has the tyre E the paper states ({} MPa = reference/paper_values.toml\n\
         # `tyre_e`): tangent = {:.6} x E*. Regenerate: cargo run --release --example\n\
         # write_tyre_reference\n\
         # (tests/report.rs checks this file equals a fresh computation).\n",
        1e-6 * tyre_e,
        tyre_e / table[0].estar_pa
    );
    s += "strain,stress_pa,tangent_modulus_pa\n";
    for (e, sig, t) in reconstructed_curve()? {
        s += &format!("{e:.4},{sig:.6e},{t:.6e}\n");
    }
    Ok(s)
}

/// What switching E* does at one boundary of Table 2.
#[derive(Debug, Clone, Serialize)]
pub struct Switch {
    pub strain: f64,
    pub estar_before_pa: f64,
    pub estar_after_pa: f64,
    /// Unbalanced-force ratio of the converged state before the switch.
    pub unbalanced_before: f64,
    /// The same right after the switch with PFC's default update (normal
    /// forces rescaled by the E* ratio, shear forces kept).
    pub unbalanced_after_absolute: f64,
    /// Sphere stress before and right after the switch (absolute update) \[Pa\].
    pub stress_before_pa: f64,
    pub stress_after_absolute_pa: f64,
}

/// Fig. 10 with its switch table.
#[derive(Debug, Clone, Serialize)]
pub struct TyreStudy {
    pub sweep: Sweep,
    pub switches: Vec<Switch>,
    /// E* per Table 2 range that our lattice needs for the reconstructed
    /// tangent (E_t = c E*, c measured on this specimen).
    pub refitted_estar_pa: Vec<f64>,
}

/// Bond loads with each bond's normal force scaled by `ratio` and its shear
/// force kept, as PFC's absolute normal update does when kn changes.
fn rescale_normal(
    loads: &[BondLoad],
    system: &crate::solver::System,
    state: &crate::solver::State,
    ratio: f64,
) -> Vec<BondLoad> {
    loads
        .iter()
        .enumerate()
        .map(|(b, l)| {
            let n = system.kinematics(state, b).r.normalize();
            let f_j = l.force_j();
            let normal = f_j.dot(&n) * n;
            let f = ratio * normal + (f_j - normal);
            // The normal force acts along the line of centres: no torque
            // about either centre, so the torques keep their values.
            BondLoad { force_i: -f, ..*l }
        })
        .collect()
}

pub fn fig10_tyre(opts: &StudyOptions, progress: &dyn Progress) -> Result<TyreStudy> {
    let start = Instant::now();
    let table = reference::table2()?;
    // R = 0.5 mm in both fidelities: at R = 0.3 mm (55k spheres) the static
    // solver meets a negative-stiffness mode of the sliding-grip strip before
    // 15 % and refuses, and the curve is the same to the E*-scaling anyway.
    let spec = SpecimenParams {
        radius_m: 5e-4,
        length_m: 0.1,
        width_m: 0.01,
        ..SpecimenParams::default()
    };
    let estar0 = table[0].estar_pa;
    let lawp = LawParams {
        estar_pa: estar0,
        kn_over_ks: table[0].kn_over_ks,
        ..LawParams::default()
    };
    let breakpoints: Vec<f64> = table[..table.len() - 1]
        .iter()
        .map(|r| r.strain_to)
        .collect();
    let test = TestParams {
        strain: table[table.len() - 1].strain_to,
        steps: if opts.full() { 15 } else { 10 },
        grips: GripMode::Sliding,
        breakpoints: breakpoints.clone(),
        ..TestParams::default()
    };
    let law = law::build(&lawp)?;
    let s = Specimen::build(&spec)?;
    let ell = s.radius();
    let mut switches = Vec::new();
    let run = uniaxial::run_observed(
        &s,
        law.as_ref(),
        &test,
        &SolverOptions::default(),
        &mut |v| {
            let e = v.point.measurement.strain;
            if let Some(&b) = breakpoints.iter().find(|&&b| (b - e).abs() < 1e-12) {
                let (before, after) = (estar_at(&table, b, false), estar_at(&table, b, true));
                let loads = v.system.bond_loads(v.state);
                let scaled = rescale_normal(&loads, v.system, v.state, after / before);
                let pl = v.system.particle_loads(&scaled);
                let sigma = v.point.measurement.stress_sphere_pa * before / estar0;
                switches.push(Switch {
                    strain: b,
                    estar_before_pa: before,
                    estar_after_pa: after,
                    unbalanced_before: v.point.unbalanced_ratio,
                    unbalanced_after_absolute: v
                        .system
                        .unbalanced_ratio(&pl, &scaled, v.fixed, ell),
                    stress_before_pa: sigma,
                    stress_after_absolute_pa: sigma * after / before,
                });
            }
        },
    )?;
    progress.advance(1);
    let path: Vec<(f64, f64, f64)> = std::iter::once((0.0, 0.0, 0.0))
        .chain(run.result.path.iter().map(|p| {
            let m = &p.measurement;
            (
                m.strain,
                m.stress_sphere_pa,
                -0.5 * (m.lateral_strain_y + m.lateral_strain_z) / m.strain,
            )
        }))
        .collect();
    let stress_point = |x: f64, sigma: f64, nu: Option<f64>| Point {
        x,
        stress_pa: Some(sigma),
        young_modulus_pa: (x > 0.0).then(|| sigma / x),
        poisson_ratio: nu,
        ..Point::default()
    };
    let single: Vec<Point> = path
        .iter()
        .map(|&(e, sig, nu)| stress_point(e, sig, (e > 0.0).then_some(nu)))
        .collect();
    // Absolute update: σ = (E*_k/E*_0) σ_0, two values at each boundary.
    let mut absolute = Vec::new();
    for &(e, sig, nu) in &path {
        let nu = (e > 0.0).then_some(nu);
        absolute.push(stress_point(
            e,
            sig * estar_at(&table, e, false) / estar0,
            nu,
        ));
        if breakpoints.iter().any(|&b| (b - e).abs() < 1e-12) {
            absolute.push(stress_point(
                e,
                sig * estar_at(&table, e, true) / estar0,
                nu,
            ));
        }
    }
    // Incremental update: each increment with the E* of its range.
    let mut incremental = vec![stress_point(0.0, 0.0, None)];
    let mut acc = 0.0;
    for w in path.windows(2) {
        let ((e0, s0, _), (e1, s1, nu)) = (w[0], w[1]);
        acc += (s1 - s0) * estar_at(&table, 0.5 * (e0 + e1), false) / estar0;
        incremental.push(stress_point(e1, acc, Some(nu)));
    }
    let curve = reconstructed_curve()?;
    let reference_points: Vec<Point> = curve
        .iter()
        .step_by(5)
        .map(|&(e, sig, _)| stress_point(e, sig, None))
        .collect();
    let mut sweep = Sweep::new(
        FigureId::Fig10,
        "Fig. 10 and Table 2: the tyre-shred tensile curve with E* switched during loading",
        "axial strain [%]",
        100.0,
        format!(
            "BCC, 10 x 10 x 100 mm, R = {} mm ({} spheres), {}, sliding grips, to 15 % in {} stations incl. Table 2's switch strains; one run at E* = {} MPa, rescaled per range (exact: the configuration does not depend on E*)",
            1e3 * spec.radius_m,
            s.len(),
            crate::law::params::kn_over_ks_label(table[0].kn_over_ks),
            run.result.path.len(),
            1e-6 * estar0
        ),
    );
    // ν does not depend on E*: only the unswitched series carries it.
    let no_nu = |v: Vec<Point>| -> Vec<Point> {
        v.into_iter()
            .map(|p| Point {
                poisson_ratio: None,
                ..p
            })
            .collect()
    };
    for (label, kind, points) in [
        (
            "reconstructed tyre curve (Table 2)",
            SeriesKind::Reference,
            reference_points,
        ),
        (
            "absolute switching (PFC default update)",
            SeriesKind::Finite,
            no_nu(absolute),
        ),
        (
            "incremental switching",
            SeriesKind::Finite,
            no_nu(incremental.clone()),
        ),
        (
            "single E* 33 MPa, no switching",
            SeriesKind::Finite,
            single.clone(),
        ),
    ] {
        sweep.series.push(Series::new(label, kind, points));
    }
    // Our lattice's E/E* on this specimen, from the first range.
    let first = path
        .iter()
        .find(|p| (p.0 - breakpoints[0]).abs() < 1e-12)
        .copied();
    let c = first.map_or(f64::NAN, |(e, sig, _)| sig / e / estar0);
    let tyre_e = reference::value("tyre_e")?;
    let refitted: Vec<f64> = table
        .iter()
        .map(|r| tyre_e / table[0].estar_pa * r.estar_pa / c)
        .collect();
    let inc_end = incremental
        .last()
        .and_then(|p| p.stress_pa)
        .unwrap_or(f64::NAN);
    let ref_end = curve.last().map_or(f64::NAN, |p| p.1);
    let worst = switches
        .iter()
        .map(|s| s.unbalanced_after_absolute)
        .fold(0.0, f64::max);
    sweep.findings.push(format!(
        "On this specimen E = {c:.4} E* (secant at {:.1} %), so Table 2's E* = {:.0} MPa gives E = {:.2} MPa, not the tyre's {:.0} MPa: with the switched inputs the incremental curve ends at {:.2} MPa against the reconstruction's {:.2} MPa ({:+.1} %). To follow the reconstructed curve our lattice needs E* = {} MPa per range.",
        100.0 * breakpoints[0],
        1e-6 * estar0,
        1e-6 * c * estar0,
        1e-6 * tyre_e,
        1e-6 * inc_end,
        1e-6 * ref_end,
        100.0 * (inc_end / ref_end - 1.0),
        refitted.iter().map(|e| format!("{:.1}", 1e-6 * e)).collect::<Vec<_>>().join(", "),
    ));
    sweep.findings.push(format!(
        "Switching E* with PFC's absolute normal-force update drops the stress by the E* ratio at each switch (a discontinuous curve) and unbalances the particles: right at the switch, before any relaxation, the unbalanced-force ratio goes from {:.0e} (converged) to {:.1e} at worst. PFC then cycles it down while loading continues; the paper reports the ratio's maximum over the run rising from below {:.0e} to below {:.0e}. An incremental update changes only the slope: continuous and balanced.",
        switches.iter().map(|s| s.unbalanced_before).fold(0.0, f64::max).max(1e-12),
        worst,
        reference::value("unbalanced_before_switching")?,
        reference::value("unbalanced_after_switching")?
    ));
    // Check the E*-scaling the whole figure rests on, on a small specimen.
    let small = SpecimenParams {
        radius_m: 1e-3,
        ..SpecimenParams::default()
    };
    let t = TestParams {
        strain: 0.05,
        steps: 2,
        grips: GripMode::Sliding,
        ..TestParams::default()
    };
    let sig = |estar: f64| -> Result<f64> {
        let l = LawParams {
            estar_pa: estar,
            ..lawp.clone()
        };
        Ok(super::finite(&small, &l, &t)?.summary.young_modulus_pa)
    };
    let (hi, lo) = (
        sig(table[0].estar_pa)?,
        sig(table[table.len() - 1].estar_pa)?,
    );
    sweep.checks.push(Check::against(
        "fig10: stress at E* 11 MPa / stress at E* 33 MPa = 11/33 (configuration independent of E*)",
        lo / hi,
        table[table.len() - 1].estar_pa / table[0].estar_pa,
        1e-7,
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(TyreStudy {
        sweep,
        switches,
        refitted_estar_pa: refitted,
    })
}
