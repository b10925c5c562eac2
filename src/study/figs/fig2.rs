//! Fig. 2: E and ν of BCC in tension to 15 %, loading and unloading.

use super::super::*;

/// Fig. 2: E and ν of BCC in tension to 15 %, loading and unloading.
/// Sliding grips: with clamped grips the static solver finds the specimen's
/// tangent indefinite beyond about 6.5 % (the clamped corners), which it
/// reports instead of following an unstable path.
pub fn fig2_strain(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (mut spec, lawp) = paper_specimen();
    spec.radius_m = opts.sweep_radius();
    let steps = if opts.full() { 15 } else { 10 };
    let test = TestParams {
        strain: 0.15,
        steps,
        unload: true,
        grips: GripMode::Sliding,
        ..TestParams::default()
    };
    let mut sweep = Sweep::new(
        FigureId::Fig2,
        "Fig. 2: E and nu of BCC in tension to 15 %, loading and unloading",
        "axial strain [%]",
        100.0,
        format!(
            "BCC, 10 mm cube, R = {} mm, E* 20 MPa, kn/ks 4.5, sliding grips, {steps} steps to 15 % and back; E = secant sphere stress / strain",
            1e3 * spec.radius_m
        ),
    );
    let law = law::build(&lawp)?;
    let s = Specimen::build(&spec)?;
    let run = uniaxial::run(&s, law.as_ref(), &test, &SolverOptions::default())?;
    progress.advance(1);
    let path = &run.result.path;
    let point = |p: &uniaxial::PathPoint| {
        let m = &p.measurement;
        Point::en(
            m.strain,
            m.stress_sphere_pa / m.strain,
            -0.5 * (m.lateral_strain_y + m.lateral_strain_z) / m.strain,
        )
    };
    let loading: Vec<Point> = path.iter().filter(|p| !p.unloading).map(point).collect();
    let unloading: Vec<Point> = path
        .iter()
        .filter(|p| p.unloading && p.measurement.strain.abs() > 1e-12)
        .map(point)
        .collect();
    let strains: Vec<f64> = loading.iter().map(|p| p.x).collect();
    let affine = |f: &dyn Fn(f64) -> Option<(f64, f64)>| -> Vec<Point> {
        strains
            .iter()
            .map(|&e| match f(e) {
                Some((ee, nu)) => Point::en(e, ee, nu),
                None => Point {
                    x: e,
                    ..Point::default()
                },
            })
            .collect()
    };
    let periodic = affine(&|e| periodic_affine(&spec, law.as_ref(), e).ok());
    let exact = affine(&|e| theory_affine(&spec, law.as_ref(), e));
    sweep.series.push(Series::new(
        "BCC finite, loading",
        SeriesKind::Finite,
        loading.clone(),
    ));
    sweep.series.push(Series::new(
        "BCC finite, unloading",
        SeriesKind::Finite,
        unloading.clone(),
    ));
    sweep
        .series
        .push(Series::new("BCC periodic", SeriesKind::Periodic, periodic));
    sweep
        .series
        .push(Series::new("BCC theory", SeriesKind::Theory, exact));
    lattice_checks(&mut sweep, "BCC");
    // Elastic: the unloading branch retraces the loading one and the
    // specimen returns to zero stress (no plastic strain).
    let last = path.last().expect("path");
    let peak = path
        .iter()
        .map(|p| p.measurement.stress_sphere_pa.abs())
        .fold(0.0, f64::max);
    sweep.checks.push(Check::against(
        "fig2: sphere stress after unloading to 0 / peak stress (no plastic strain)",
        last.measurement.stress_sphere_pa.abs() / peak,
        0.0,
        1e-8,
    ));
    let retrace = loading
        .iter()
        .filter_map(|l| {
            let u = unloading.iter().find(|u| (u.x - l.x).abs() < 1e-12)?;
            Some(((u.young_modulus_pa? - l.young_modulus_pa?) / l.young_modulus_pa?).abs())
        })
        .fold(0.0, f64::max);
    sweep.checks.push(Check::against(
        "fig2: unloading E = loading E at equal strain, max rel. diff",
        retrace,
        0.0,
        1e-8,
    ));
    // Why sliding grips: the clamped specimen (a small cube, cheap) loaded
    // in 0.5 % steps until the static solver refuses.
    let small = SpecimenParams {
        radius_m: 1e-3,
        ..spec.clone()
    };
    let cube = Specimen::build(&small)?;
    let clamped = TestParams {
        strain: 0.15,
        steps: 30,
        ..TestParams::default()
    };
    let mut last_ok = 0.0;
    let outcome = uniaxial::run_observed(
        &cube,
        law.as_ref(),
        &clamped,
        &SolverOptions::default(),
        &mut |v| {
            last_ok = v.point.measurement.strain;
        },
    );
    sweep.findings.push(match outcome {
        Ok(_) => "Clamped grips: the small cube (R = 1 mm) reaches 15 % too.".to_string(),
        Err(e) => format!(
            "Clamped grips: on a 10 mm cube of R = 1 mm loaded in 0.5 % steps, the static solver converges up to {:.1} % and then refuses: {e}. The sliding grips used here do not meet it.",
            100.0 * last_ok
        ),
    });
    let e0 = loading
        .first()
        .and_then(|p| p.young_modulus_pa)
        .unwrap_or(f64::NAN);
    let e1 = loading
        .last()
        .and_then(|p| p.young_modulus_pa)
        .unwrap_or(f64::NAN);
    let n0 = loading
        .first()
        .and_then(|p| p.poisson_ratio)
        .unwrap_or(f64::NAN);
    let n1 = loading
        .last()
        .and_then(|p| p.poisson_ratio)
        .unwrap_or(f64::NAN);
    sweep.findings.push(format!(
        "Finite specimen: secant E goes from {:.3} MPa at {:.1} % to {:.3} MPa at 15 % ({:+.1} %), nu from {:.4} to {:.4}; the unloading branch retraces loading (max difference {:.1e}), as the paper found (no plastic strain).",
        1e-6 * e0,
        100.0 * strains[0],
        1e-6 * e1,
        100.0 * (e1 / e0 - 1.0),
        n0,
        n1,
        retrace
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}
