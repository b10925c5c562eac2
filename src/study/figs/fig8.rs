//! Fig. 8: E and ν vs D0/R.

use super::super::*;

/// Fig. 8: E and ν vs D0/R (BCC, D0 = L0 = 10 mm).
pub fn fig8_particle_size(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let radii: Vec<f64> = if opts.full() {
        vec![1e-3, 7e-4, 5e-4, 4e-4, 3.5e-4, 3e-4, 2.5e-4, 2e-4]
    } else {
        vec![1e-3, 7e-4, 5e-4, 4e-4, 3e-4]
    };
    let xs: Vec<f64> = radii.iter().map(|r| spec0.width_m / r).collect();
    let mut sweep = Sweep::new(
        FigureId::Fig8,
        "Fig. 8: E and nu vs D0/R (BCC)",
        "D0/R [-]",
        1.0,
        "BCC, 10 mm cube, R from D0/R, E* 20 MPa, kn/ks 4.5, clamped grips, 1 % tension".into(),
    );
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (
                with_specimen(&spec0, |s| s.radius_m = s.width_m / x),
                law0.clone(),
                paper_test(0.01),
            )
        }));
    let ends = [xs[0], xs[xs.len() - 1]];
    push_lattice(&mut sweep, "BCC", &ends, |_| (spec0.clone(), law0.clone()));
    let threshold = reference::value("d0_over_r_threshold")?;
    sweep
        .markers_x
        .push((threshold, format!("paper: steady above D0/R = {threshold}")));
    let fin = sweep.series("BCC finite").expect("finite");
    let es: Vec<String> = fin
        .points
        .iter()
        .map(|p| {
            format!(
                "{:.1}: {:.3}",
                p.x,
                1e-6 * p.young_modulus_pa.unwrap_or(f64::NAN)
            )
        })
        .collect();
    sweep.findings.push(format!(
        "Finite E [MPa] by D0/R: {}. The clamped cube's sphere E stays above the infinite lattice's {:.3} MPa at every size: the grips restrain the lateral contraction over a length comparable with the 6 mm sphere, a boundary effect that does not vanish as R -> 0 at aspect ratio 1.",
        es.join(", "),
        1e-6 * sweep.series("BCC periodic").and_then(|p| p.points[0].young_modulus_pa).unwrap_or(f64::NAN)
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}
