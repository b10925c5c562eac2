//! Fig. 5: E, ν and coordination vs overlap.

use super::super::*;

/// Fig. 5: E, ν and coordination vs overlap for the three packings.
pub fn fig5_overlap(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let fine: Vec<f64> = (0..=15).map(|k| 0.01 * k as f64).collect();
    let coarse: Vec<f64> = if opts.full() {
        vec![0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.13, 0.14, 0.15]
    } else {
        vec![0.0, 0.05, 0.10, 0.13, 0.14, 0.15]
    };
    let mut sweep = Sweep::new(
        FigureId::Fig5,
        "Fig. 5: E, nu and coordination number vs overlap (eq. 3)",
        "overlap [%]",
        100.0,
        format!(
            "10 mm cubes, R = {} mm before growth, clamped grips, 1 % tension, E* 20 MPa, kn/ks 4.5; radii grow, centres stay; the paper's range 0-10 % extended to 15 %",
            1e3 * opts.sweep_radius()
        ),
    );
    for packing in PACKINGS {
        let spec = with_specimen(&spec0, |s| s.packing = packing);
        let at = |x: f64| with_specimen(&spec, |s| s.overlap = x);
        let name = upper(packing);
        sweep.series.push(finite_series(
            &format!("{name} finite"),
            &coarse,
            progress,
            |x| {
                (
                    with_specimen(&at(x), |s| s.radius_m = opts.sweep_radius()),
                    law0.clone(),
                    paper_test(0.01),
                )
            },
        ));
        push_lattice(&mut sweep, &name, &fine, |x| (at(x), law0.clone()));
    }
    let found = bcc_transition_overlap()?;
    // Bonded from δ ≤ 2R'(1 + tol): the jump sits at 1 − (√3/2)(1 + tol).
    let exact = 1.0 - 3f64.sqrt() / 2.0 * (1.0 + spec0.bond_tolerance);
    let paper = reference::value("bcc_overlap_transition")?;
    sweep.checks.push(Check::against(
        "fig5: BCC coordination jump found by bisection = 1 - (sqrt(3)/2)(1 + bond tolerance)",
        found,
        exact,
        1e-7,
    ));
    sweep.markers_x.push((
        paper,
        format!("paper: BCC transition {:.2} %", 100.0 * paper),
    ));
    sweep
        .markers_x
        .push((found, format!("ours: {:.2} %", 100.0 * found)));
    let nu_before = reference::value("bcc_nu_before_transition")?;
    let nu_after = reference::value("bcc_nu_after_transition")?;
    sweep.series.push(paper_marker(
        "paper: BCC nu",
        &[
            (0.0, nu_before),
            (paper, nu_before),
            (paper, nu_after),
            (0.10, nu_after),
        ],
    ));
    sweep.series.push(paper_marker(
        "paper: FCC nu",
        &[
            (0.0, reference::value("fcc_nu")?),
            (0.10, reference::value("fcc_nu")?),
        ],
    ));
    sweep.series.push(paper_marker(
        "paper: HCP nu",
        &[
            (0.0, reference::value("hcp_nu")?),
            (0.10, reference::value("hcp_nu")?),
        ],
    ));
    // The second-shell gap at the paper's transition, in diameters: what a
    // proximity tolerance would have to be to bond it there.
    let gap = (2.0 / 3f64.sqrt()) * (1.0 - paper) - 1.0;
    let bcc = sweep.series("BCC periodic").expect("periodic");
    let before = bcc
        .points
        .iter()
        .rfind(|p| p.x < found)
        .cloned()
        .unwrap_or_default();
    let after = bcc
        .points
        .iter()
        .find(|p| p.x > found)
        .cloned()
        .unwrap_or_default();
    sweep.findings.push(format!(
        "BCC's coordination jumps from {:.0} to {:.0} at overlap {:.4} % (bisection; exactly 1 - sqrt(3)/2 = {:.4} %, where the second-shell neighbours at a = 4R/sqrt(3) touch), not at the paper's {:.2} %. At {:.2} % the second-shell gap is still {:.1} % of a diameter: bonding there needs a contact-detection tolerance of that size. Across the jump BCC's nu falls from {:.3} to {:.3} and E rises from {:.2} to {:.2} MPa (periodic), the paper's trend from 0.5 to 0.2.",
        before.coordination.unwrap_or(f64::NAN),
        after.coordination.unwrap_or(f64::NAN),
        100.0 * found,
        100.0 * exact,
        100.0 * paper,
        100.0 * paper,
        100.0 * gap,
        before.poisson_ratio.unwrap_or(f64::NAN),
        after.poisson_ratio.unwrap_or(f64::NAN),
        1e-6 * before.young_modulus_pa.unwrap_or(f64::NAN),
        1e-6 * after.young_modulus_pa.unwrap_or(f64::NAN),
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}
