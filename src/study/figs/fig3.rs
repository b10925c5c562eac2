//! Fig. 3: E and ν vs E*.

use super::super::*;

/// Fig. 3: E and ν vs E* (BCC, kn/ks = 4.5).
pub fn fig3_estar(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let spec = with_specimen(&spec0, |s| s.radius_m = opts.sweep_radius());
    let xs = [0.5e6, 2e6, 5e6, 10e6, 15e6, 20e6, 28e6];
    let mut sweep = Sweep::new(
        FigureId::Fig3,
        "Fig. 3: E and nu vs particle effective modulus E* (BCC, kn/ks 4.5)",
        "E* [MPa]",
        1e-6,
        format!(
            "BCC, 10 mm cube, R = {} mm, clamped grips, 1 % tension",
            1e3 * spec.radius_m
        ),
    );
    let law = |x: f64| with_law(&law0, |l| l.estar_pa = x);
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (spec.clone(), law(x), paper_test(0.01))
        }));
    push_lattice(&mut sweep, "BCC", &xs, |x| (spec0.clone(), law(x)));
    let nu = reference::value("bcc_nu_estar")?;
    sweep
        .series
        .push(paper_marker("paper: BCC nu", &[(0.5e6, nu), (28e6, nu)]));
    // E ∝ E* exactly: the energy scales with kn, ks, so the equilibrium
    // configuration is independent of E*.
    let fin = sweep.series("BCC finite").expect("finite").clone();
    let ratios: Vec<f64> = fin
        .points
        .iter()
        .filter_map(|p| Some(p.young_modulus_pa? / p.x))
        .collect();
    if let (Some(&lo), Some(&hi)) = (
        ratios.iter().min_by(|a, b| a.total_cmp(b)),
        ratios.iter().max_by(|a, b| a.total_cmp(b)),
    ) {
        sweep.checks.push(Check::against(
            "fig3: finite E/E* constant over E* (E linear in E*), relative spread",
            hi / lo - 1.0,
            0.0,
            1e-6,
        ));
        let p = sweep.series("BCC periodic").expect("periodic").clone();
        sweep.findings.push(format!(
            "E = {:.4} E* on the finite specimen and {:.4} E* on the infinite lattice, linear as the paper found; nu = {:.4} (finite) and {:.4} (infinite) at every E*, not the paper's {nu}.",
            lo,
            p.points[0].young_modulus_pa.unwrap_or(f64::NAN) / xs[0],
            fin.points[0].poisson_ratio.unwrap_or(f64::NAN),
            p.points[0].poisson_ratio.unwrap_or(f64::NAN),
        ));
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}
