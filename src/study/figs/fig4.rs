//! Fig. 4: E and ν vs kn/ks for BCC, FCC and HCP.

use super::super::*;

pub(crate) const PACKINGS: [Packing; 3] = [Packing::Bcc, Packing::Fcc, Packing::Hcp];

pub(crate) fn upper(p: Packing) -> String {
    p.name().to_uppercase()
}

/// Fig. 4: E and ν vs kn/ks for BCC, FCC and HCP (E* = 20 MPa), with the
/// central limit kn/ks = ∞ (written "ks = 0") in the findings.
pub fn fig4_kn_over_ks(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let xs: Vec<f64> = if opts.full() {
        vec![1.0, 1.5, 2.0, 3.0, 4.5, 7.0, 10.0, 20.0, 50.0, 100.0]
    } else {
        vec![1.0, 2.0, 4.5, 10.0, 20.0, 50.0, 100.0]
    };
    let mut sweep = Sweep::new(
        FigureId::Fig4,
        "Fig. 4: E and nu vs kn/ks for BCC, FCC and HCP (E* 20 MPa)",
        "kn/ks [-]",
        1.0,
        format!(
            "10 mm cubes, R = {} mm, clamped grips, 1 % tension; periodic cells and exact theory of each packing",
            1e3 * opts.sweep_radius()
        ),
    );
    sweep.log_x = true;
    for packing in PACKINGS {
        let spec = with_specimen(&spec0, |s| s.packing = packing);
        let fspec = with_specimen(&spec, |s| s.radius_m = opts.sweep_radius());
        let law = |x: f64| with_law(&law0, |l| l.kn_over_ks = x);
        let name = upper(packing);
        sweep.series.push(finite_series(
            &format!("{name} finite"),
            &xs,
            progress,
            |x| (fspec.clone(), law(x), paper_test(0.01)),
        ));
        push_lattice(&mut sweep, &name, &xs, |x| (spec.clone(), law(x)));
        let central = theory_point(f64::INFINITY, &spec, &law(f64::INFINITY));
        sweep
            .findings
            .push(match (central.young_modulus_pa, central.poisson_ratio) {
                (Some(e), Some(nu)) => format!(
                    "{name}, central limit ks = 0: E = {:.3} MPa, nu = {nu:.4} (exact theory).",
                    1e-6 * e
                ),
                _ => format!(
                    "{name}, central limit ks = 0: no E or nu: {}",
                    central.note.unwrap_or_default()
                ),
            });
    }
    let bcc = reference::value("bcc_nu_estar")?;
    let fcc = reference::value("fcc_nu")?;
    let hcp = reference::value("hcp_nu")?;
    sweep
        .series
        .push(paper_marker("paper: BCC nu", &[(4.5, bcc)]));
    sweep
        .series
        .push(paper_marker("paper: FCC nu", &[(4.5, fcc)]));
    sweep
        .series
        .push(paper_marker("paper: HCP nu", &[(4.5, hcp)]));
    if let Some(p) = sweep.series("BCC theory") {
        let at = |x: f64| {
            p.points
                .iter()
                .find(|q| q.x == x)
                .and_then(|q| q.poisson_ratio)
                .unwrap_or(f64::NAN)
        };
        sweep.findings.push(format!(
            "BCC nu along [100] rises with kn/ks as (kn/ks - 1)/(2 kn/ks + 1): {:.3} at 4.5, {:.3} at 100, and reaches 0.5 only as ks -> 0, where E -> 0.",
            at(4.5),
            at(100.0)
        ));
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}

/// The overlap at which BCC's coordination jumps (second shell bonded),
/// found by bisection on the periodic specimen builder.
pub fn bcc_transition_overlap() -> Result<f64> {
    let coordination = |o: f64| -> Result<f64> {
        let s = SpecimenParams {
            overlap: o,
            ..SpecimenParams::default()
        };
        Ok(Specimen::build_periodic(&s, 3)?.coordination())
    };
    let (mut lo, mut hi) = (0.0, 0.2);
    if coordination(hi)? <= 8.0 {
        return Err(Error::Solver(
            "BCC coordination never jumps below overlap 0.2".into(),
        ));
    }
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if coordination(mid)? > 8.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}
