//! Fig. 9: E and ν vs aspect ratio L0/D0.

use super::super::*;

/// Fig. 9: E and ν vs aspect ratio L0/D0 (BCC, D0 = 10 mm).
pub fn fig9_aspect_ratio(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let xs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let mut sweep = Sweep::new(
        FigureId::Fig9,
        "Fig. 9: E and nu vs aspect ratio L0/D0 (BCC)",
        "L0/D0 [-]",
        1.0,
        format!(
            "BCC, D0 = 10 mm, R = {} mm, E* 20 MPa, kn/ks 4.5, clamped grips, 1 % tension, 6 mm sphere at the centre",
            1e3 * opts.sweep_radius()
        ),
    );
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (
                with_specimen(&spec0, |s| {
                    s.radius_m = opts.sweep_radius();
                    s.length_m = x * s.width_m;
                }),
                law0.clone(),
                paper_test(0.01),
            )
        }));
    let ends = [1.0, 6.0];
    push_lattice(&mut sweep, "BCC", &ends, |_| (spec0.clone(), law0.clone()));
    let fin = sweep.series("BCC finite").expect("finite").clone();
    let per = sweep.series("BCC periodic").expect("periodic").points[0].clone();
    let (first, last) = (&fin.points[0], &fin.points[fin.points.len() - 1]);
    if let (Some(e6), Some(ep), Some(n6), Some(np)) = (
        last.young_modulus_pa,
        per.young_modulus_pa,
        last.poisson_ratio,
        per.poisson_ratio,
    ) {
        // A long specimen's centre is in uniaxial stress: its sphere
        // measurement approaches the infinite lattice, up to the free
        // surfaces a 10 mm width still has (D0/R = 20 in the quick run).
        sweep.checks.push(Check::against(
            "fig9: finite E at L0/D0 = 6 -> infinite lattice E (surface effect <= 5 %)",
            e6,
            ep,
            0.05,
        ));
        sweep.checks.push(Check::against(
            "fig9: finite nu at L0/D0 = 6 -> infinite lattice nu (surface effect <= 5 %)",
            n6,
            np,
            0.05,
        ));
    }
    sweep.findings.push(format!(
        "E falls from {:.3} MPa at L0/D0 = 1 to {:.3} MPa at 6 (infinite lattice {:.3}); nu rises from {:.4} to {:.4} ({:.4}): the aspect-ratio effect is the grip constraint fading from the measurement sphere, larger than the paper's 'minimal' at aspect 1.",
        1e-6 * first.young_modulus_pa.unwrap_or(f64::NAN),
        1e-6 * last.young_modulus_pa.unwrap_or(f64::NAN),
        1e-6 * per.young_modulus_pa.unwrap_or(f64::NAN),
        first.poisson_ratio.unwrap_or(f64::NAN),
        last.poisson_ratio.unwrap_or(f64::NAN),
        per.poisson_ratio.unwrap_or(f64::NAN),
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}
