//! Figs. 6 and 7: tension vs compression.

use super::super::*;

/// Fig. 6 and 7: tension vs compression on the paper's cube and a strain
/// sweep of both signs, with the mid-plane displacement field.
pub fn fig6_tension_compression(
    opts: &StudyOptions,
    progress: &dyn Progress,
) -> Result<(Sweep, Vec<MidPlane>)> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let fspec = with_specimen(&spec0, |s| s.radius_m = opts.sweep_radius());
    let xs = [
        -0.05, -0.02, -0.01, -0.005, -0.001, 0.001, 0.005, 0.01, 0.02, 0.05,
    ];
    let mut sweep = Sweep::new(
        FigureId::Fig6,
        "Fig. 6: tension vs compression (BCC)",
        "axial strain [%] (negative = compression)",
        100.0,
        format!(
            "BCC, E* 20 MPa, kn/ks 4.5, clamped grips; the paper's cube (R = 0.3 mm) at +-1 %, and a 10 mm cube of R = {} mm from -5 % to +5 %",
            1e3 * fspec.radius_m
        ),
    );
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (fspec.clone(), law0.clone(), paper_test(x))
        }));
    let law = law::build(&law0)?;
    let s = Specimen::build(&spec0)?;
    let runs: Vec<Result<(Point, MidPlane, f64)>> = [-0.01, 0.01]
        .par_iter()
        .map(|&strain| {
            let run = uniaxial::run(
                &s,
                law.as_ref(),
                &paper_test(strain),
                &SolverOptions::default(),
            )?;
            progress.advance(1);
            // The lattice layer nearest the mid-plane z = D0/2.
            let zmid = 0.5
                * (s.positions
                    .iter()
                    .map(|p| p.z)
                    .fold(f64::INFINITY, f64::min)
                    + s.positions
                        .iter()
                        .map(|p| p.z)
                        .fold(f64::NEG_INFINITY, f64::max));
            let zc = s
                .positions
                .iter()
                .map(|p| p.z)
                .min_by(|a, b| (a - zmid).abs().total_cmp(&(b - zmid).abs()))
                .unwrap_or(zmid);
            let points = s
                .positions
                .iter()
                .zip(&run.state.u)
                .filter(|(p, _)| (p.z - zc).abs() < 0.25 * spec0.radius_m)
                .map(|(p, u)| [p.x, p.y, u.x, u.y])
                .collect();
            let sm = run.result.summary;
            Ok((
                Point {
                    coordination: Some(s.coordination()),
                    ..Point::en(strain, sm.young_modulus_pa, sm.poisson_ratio)
                },
                MidPlane { strain, points },
                0.5 * (sm.poisson_ratio_sphere_y + sm.poisson_ratio_sphere_z),
            ))
        })
        .collect();
    let mut paper_cube = Vec::new();
    let mut fields = Vec::new();
    let mut nu_sphere = Vec::new();
    for r in runs {
        let (p, f, n) = r?;
        paper_cube.push(p);
        fields.push(f);
        nu_sphere.push(n);
    }
    sweep.series.push(Series::new(
        "BCC finite, paper's cube",
        SeriesKind::Finite,
        paper_cube.clone(),
    ));
    let affine = |f: &dyn Fn(f64) -> Option<(f64, f64)>| -> Vec<Point> {
        xs.iter()
            .filter_map(|&e| f(e).map(|(ee, nu)| Point::en(e, ee, nu)))
            .collect()
    };
    sweep.series.push(Series::new(
        "BCC periodic",
        SeriesKind::Periodic,
        affine(&|e| periodic_affine(&spec0, law.as_ref(), e).ok()),
    ));
    sweep.series.push(Series::new(
        "BCC theory",
        SeriesKind::Theory,
        affine(&|e| theory_affine(&spec0, law.as_ref(), e)),
    ));
    lattice_checks(&mut sweep, "BCC");
    let nu = reference::value("bcc_nu_tension_compression")?;
    sweep
        .series
        .push(paper_marker("paper: BCC nu", &[(-0.01, nu), (0.01, nu)]));
    let (c, t) = (&paper_cube[0], &paper_cube[1]);
    sweep.findings.push(format!(
        "Paper's cube at 1 %: E = {:.3} MPa in compression and {:.3} MPa in tension ({:+.2} %), nu = {:.4} and {:.4}. E is lower in compression and higher in tension, the paper's trend; the cause is geometric (bonds rotate towards the load axis in tension), which the infinite lattice shows too, not a change of void fraction.",
        1e-6 * c.young_modulus_pa.unwrap_or(f64::NAN),
        1e-6 * t.young_modulus_pa.unwrap_or(f64::NAN),
        100.0 * (t.young_modulus_pa.unwrap_or(f64::NAN) / c.young_modulus_pa.unwrap_or(f64::NAN) - 1.0),
        c.poisson_ratio.unwrap_or(f64::NAN),
        t.poisson_ratio.unwrap_or(f64::NAN),
    ));
    sweep.findings.push(format!(
        "nu by eq. 2 is not symmetric: {:.4} in compression against {:.4} in tension on the paper's cube, and the step is already there at 0.1 % (see the table), while the strain fitted inside the measurement sphere gives {:.4} and {:.4}. The interior responds symmetrically; the mid-slab width of eq. 2 is set by its outermost particles, and under compression their low-stiffness surface modes (zero-energy counter-rotations in the bulk lattice) are softened by the compressive prestress instead of stiffened. The paper's 'nu = 0.5 under both' is not what either measurement gives.",
        c.poisson_ratio.unwrap_or(f64::NAN),
        t.poisson_ratio.unwrap_or(f64::NAN),
        nu_sphere[0],
        nu_sphere[1],
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok((sweep, fields))
}
