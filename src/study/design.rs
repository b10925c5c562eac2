//! Fig. 11: the design chart and its inverse. Forward: ν along \[100\] as a
//! function of kn/ks (E* does not enter: both stiffnesses scale with it), and
//! E vs strain for several E*. Inverse: the E* and kn/ks that give a target
//! E and ν, on the infinite lattice (ν(kn/ks) is monotone: bisection; then E
//! is linear in E*) and refined on a finite specimen (secant on kn/ks with
//! finite runs, then the same exact E* scaling).

use super::{
    finite, periodic_affine, theory_affine, theory_point, FigureId, Point, Series, SeriesKind,
    StudyOptions, Sweep,
};
use crate::error::{Error, Result};
use crate::experiment::TestParams;
use crate::law::{self, LawParams};
use crate::progress::Progress;
use crate::specimen::{Packing, SpecimenParams};
use serde::Serialize;
use std::time::Instant;

/// kn/ks range the inverse searches (kn ≥ ks, as PFC users set it).
pub const RATIO_RANGE: (f64, f64) = (1.0, 1e6);

/// A design: inputs and the E, ν they give.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Design {
    pub packing: Packing,
    pub estar_pa: f64,
    pub kn_over_ks: f64,
    pub young_modulus_pa: f64,
    pub poisson_ratio: f64,
    /// Finite runs the refinement took (0 for the infinite lattice).
    pub finite_runs: usize,
}

fn lattice(specimen: &SpecimenParams, estar: f64, ratio: f64) -> Result<(f64, f64)> {
    let law = LawParams {
        estar_pa: estar,
        kn_over_ks: ratio,
        ..LawParams::default()
    };
    let p = theory_point(ratio, specimen, &law);
    match (p.young_modulus_pa, p.poisson_ratio) {
        (Some(e), Some(nu)) => Ok((e, nu)),
        _ => Err(Error::UnstableLattice(p.note.unwrap_or_default())),
    }
}

/// E* and kn/ks of the infinite lattice of `specimen`'s packing (and
/// overlap) that give E = `young_modulus_pa` and ν = `poisson_ratio` along
/// \[100\]. Refuses a target outside what the packing can reach, naming it.
pub fn inverse_periodic(
    specimen: &SpecimenParams,
    young_modulus_pa: f64,
    poisson_ratio: f64,
) -> Result<Design> {
    if !(young_modulus_pa.is_finite() && young_modulus_pa > 0.0) {
        return Err(Error::invalid(
            "target young_modulus_pa",
            young_modulus_pa,
            "a finite number > 0 [Pa]",
        ));
    }
    let probe = 1e6;
    let nu = |ratio: f64| lattice(specimen, probe, ratio).map(|v| v.1);
    // A ν that is zero to rounding prints as 0, not −0.0000.
    let clean = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
    let (lo, hi) = (clean(nu(RATIO_RANGE.0)?), clean(nu(RATIO_RANGE.1)?));
    if !(poisson_ratio > lo.min(hi) && poisson_ratio < lo.max(hi)) {
        return Err(Error::invalid(
            "target poisson_ratio",
            poisson_ratio,
            &format!(
                "({lo:.4}, {hi:.4}) for {} with kn/ks in [{}, {:e}]: nu along [100] tends to {hi:.4} only as ks -> 0, where E -> 0, so it is never reached at finite E",
                specimen.packing, RATIO_RANGE.0, RATIO_RANGE.1
            ),
        ));
    }
    let increasing = hi > lo;
    let (mut a, mut b) = (RATIO_RANGE.0.ln(), RATIO_RANGE.1.ln());
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (nu(m.exp())? < poisson_ratio) == increasing {
            a = m;
        } else {
            b = m;
        }
        if b - a < 1e-14 {
            break;
        }
    }
    let ratio = (0.5 * (a + b)).exp();
    let (e_probe, _) = lattice(specimen, probe, ratio)?;
    let estar = probe * young_modulus_pa / e_probe;
    let (e, nu) = lattice(specimen, estar, ratio)?;
    Ok(Design {
        packing: specimen.packing,
        estar_pa: estar,
        kn_over_ks: ratio,
        young_modulus_pa: e,
        poisson_ratio: nu,
        finite_runs: 0,
    })
}

/// [`inverse_periodic`] refined on the finite specimen `specimen` under
/// `test` (E by the paper's sphere measurement, ν by eq. 2), to |Δν| ≤ 1e-4.
pub fn inverse_finite(
    specimen: &SpecimenParams,
    test: &TestParams,
    young_modulus_pa: f64,
    poisson_ratio: f64,
) -> Result<Design> {
    let start = inverse_periodic(specimen, young_modulus_pa, poisson_ratio)?;
    let mut runs = 0;
    let mut run = |ratio: f64| -> Result<(f64, f64)> {
        runs += 1;
        let law = LawParams {
            estar_pa: start.estar_pa,
            kn_over_ks: ratio,
            ..LawParams::default()
        };
        let s = finite(specimen, &law, test)?.summary;
        Ok((s.young_modulus_pa, s.poisson_ratio))
    };
    // Secant in log(kn/ks) on the finite ν, from the lattice's answer.
    let mut x0 = start.kn_over_ks.ln();
    let mut f0 = run(x0.exp())?.1 - poisson_ratio;
    let mut x1 = x0 + 0.05;
    let mut last = run(x1.exp())?;
    let mut f1 = last.1 - poisson_ratio;
    for _ in 0..12 {
        if f1.abs() <= 1e-4 {
            break;
        }
        let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        let x2 = x2.clamp(RATIO_RANGE.0.ln(), RATIO_RANGE.1.ln());
        (x0, f0) = (x1, f1);
        x1 = x2;
        last = run(x1.exp())?;
        f1 = last.1 - poisson_ratio;
    }
    if f1.abs() > 1e-4 {
        return Err(Error::Solver(format!(
            "the finite specimen does not reach nu = {poisson_ratio} (closest {:.4})",
            last.1
        )));
    }
    // E is exactly linear in E* at fixed kn/ks.
    let estar = start.estar_pa * young_modulus_pa / last.0;
    Ok(Design {
        packing: specimen.packing,
        estar_pa: estar,
        kn_over_ks: x1.exp(),
        young_modulus_pa,
        poisson_ratio: last.1,
        finite_runs: runs,
    })
}

/// Fig. 11(a): ν vs kn/ks for the three packings (periodic and theory).
pub fn fig11a_chart(opts: &StudyOptions) -> Result<Sweep> {
    let start = Instant::now();
    let n = if opts.fidelity == super::Fidelity::Full {
        41
    } else {
        21
    };
    let xs: Vec<f64> = (0..n)
        .map(|k| 10f64.powf(2.0 * k as f64 / (n - 1) as f64))
        .collect();
    let mut sweep = Sweep::new(
        FigureId::Fig11a,
        "Fig. 11(a): design chart, nu along [100] vs kn/ks (any E*)",
        "kn/ks [-]",
        1.0,
        "infinite lattices (periodic cell and exact theory), no overlap; E* does not change nu"
            .into(),
    );
    sweep.log_x = true;
    for packing in super::PACKINGS {
        let spec = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let name = super::upper(packing);
        let law = |x: f64| LawParams {
            kn_over_ks: x,
            ..LawParams::default()
        };
        super::push_lattice(&mut sweep, &name, &xs, |x| (spec.clone(), law(x)));
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}

/// Fig. 11(b): secant E vs tensile strain for several E* (BCC, kn/ks 4.5),
/// on the infinite lattice at finite strain.
pub fn fig11b_chart(_opts: &StudyOptions) -> Result<Sweep> {
    let start = Instant::now();
    let strains: Vec<f64> = (1..=15).map(|k| 0.01 * k as f64).collect();
    let mut sweep = Sweep::new(
        FigureId::Fig11b,
        "Fig. 11(b): design chart, secant E vs tensile strain for several E* (BCC, kn/ks 4.5)",
        "axial strain [%]",
        100.0,
        "infinite BCC lattice stretched affinely with zero lateral stress (periodic cell and Cauchy-Born theory)".into(),
    );
    let spec = SpecimenParams::default();
    for estar in [5e6, 10e6, 20e6, 33e6] {
        let law = law::build(&LawParams {
            estar_pa: estar,
            ..LawParams::default()
        })?;
        let at = |f: &dyn Fn(f64) -> Option<(f64, f64)>| -> Vec<Point> {
            strains
                .iter()
                .filter_map(|&e| f(e).map(|(ee, nu)| Point::en(e, ee, nu)))
                .collect()
        };
        // One word per E*: one colour each in the plot.
        let name = format!("E*={:.0}MPa", 1e-6 * estar);
        sweep.series.push(Series::new(
            format!("{name} periodic"),
            SeriesKind::Periodic,
            at(&|e| periodic_affine(&spec, law.as_ref(), e).ok()),
        ));
        sweep.series.push(Series::new(
            format!("{name} theory"),
            SeriesKind::Theory,
            at(&|e| theory_affine(&spec, law.as_ref(), e)),
        ));
        super::lattice_checks(&mut sweep, &name);
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}

/// One inverse-design target and what came of it.
#[derive(Debug, Clone, Serialize)]
pub struct InverseRow {
    pub packing: Packing,
    pub target_young_modulus_pa: f64,
    pub target_poisson_ratio: f64,
    pub periodic: std::result::Result<Design, String>,
    /// The finite refinement, where it was run.
    pub finite: Option<std::result::Result<Design, String>>,
}

/// The inverse chart for the paper's target (20 MPa, 0.5) and nearby ones;
/// the BCC 0.45 target is refined on the finite sweep specimen.
pub fn inverse_table(opts: &StudyOptions, progress: &dyn Progress) -> Vec<InverseRow> {
    let targets = [
        (Packing::Bcc, 20e6, 0.5),
        (Packing::Bcc, 20e6, 0.49),
        (Packing::Bcc, 20e6, 0.45),
        (Packing::Bcc, 20e6, 0.35),
        (Packing::Fcc, 20e6, 0.30),
        (Packing::Hcp, 20e6, 0.30),
    ];
    targets
        .iter()
        .map(|&(packing, e, nu)| {
            let spec = SpecimenParams {
                packing,
                ..SpecimenParams::default()
            };
            let periodic = inverse_periodic(&spec, e, nu).map_err(|x| x.to_string());
            let finite = (packing == Packing::Bcc && nu == 0.45).then(|| {
                let fspec = SpecimenParams {
                    radius_m: opts.sweep_radius(),
                    ..spec.clone()
                };
                let r = inverse_finite(&fspec, &super::paper_test(0.01), e, nu)
                    .map_err(|x| x.to_string());
                progress.advance(1);
                r
            });
            InverseRow {
                packing,
                target_young_modulus_pa: e,
                target_poisson_ratio: nu,
                periodic,
                finite,
            }
        })
        .collect()
}
