//! The document: its sections in reading order (`document`), the discrepancies
//! with the paper and the volumetric extension.

use super::*;

pub(super) fn incompressible_section(r: &Report, panels: &mut Vec<(String, String)>) -> Vec<Block> {
    let s = &r.incompressible.sweep;
    let mut b = vec![heading(
        3,
        "The volumetric extension: nu -> 0.5 in every direction at E = 20 MPa",
        "incompressible",
    )];
    b.push(Block::Paragraph(format!(
        "Two star (multibody) terms on the particles' bond stars, each a bond law of its own (one file each): `volumetric_bond`, an energy K Omega (ln J)^2 / 2 per particle with J the ratio of its star volume sum(L^3) now to its reference (hyperelastic, symmetric tangent); and `volume_factor_bond`, LAMMPS bpm/spring's `volume/factor` force a_v (L/L0 - ((Vi + Vj)/(V0i + V0j))^(1/3)) (Clemmer, Monti & Lechman 2024), a force law without an energy. With kn = ks every packing is isotropic with nu = 0; the energy form adds exactly K to the bulk modulus and nothing to the shear moduli, so nu is set anywhere in [0, 0.5) while staying isotropic. The LAMMPS form acts on the deviatoric bond strain only: a_v = -(kn - ks) L0 makes the lattice isotropic while kn carries the volume. Setup: {} ({:.1} s).",
        s.setup, s.wall_time_s
    )));
    b.push(figure(s, panels));
    b.push(Block::List(s.findings.clone()));
    b.push(Block::Table {
        id: "table-incompressible".into(),
        caption: "Calibrated to E = 20 MPa and the target nu on the periodic cell (each row's law then run on the cell): both forms, every packing".into(),
        header: ["packing", "law", "target nu", "E* [MPa]", "kn/ks", "volumetric parameter", "nu [100]", "nu [110] to [001] / [1-10]", "nu [111]", "E [111] [MPa]", "Zener", "K/G"]
            .iter()
            .map(|x| x.to_string())
            .collect(),
        rows: r
            .incompressible
            .calibrations
            .iter()
            .map(|c| {
                let d = &c.directional;
                let param = c
                    .law
                    .parameters
                    .iter()
                    .map(|(k, v)| format!("{k} = {v:.4e}"))
                    .collect::<Vec<_>>()
                    .join(", ");
                vec![
                    c.packing.name().to_uppercase(),
                    c.form.law_name().to_string(),
                    format!("{}", c.target_poisson_ratio),
                    format!("{:.4}", 1e-6 * c.law.estar_pa),
                    format!("{:.4}", c.law.kn_over_ks),
                    param,
                    f4(d.along_100.poisson_ratio_1),
                    format!("{} / {}", f4(d.along_110.poisson_ratio_1), f4(d.along_110.poisson_ratio_2)),
                    f4(d.along_111.poisson_ratio_1),
                    format!("{:.4}", 1e-6 * d.along_111.young_modulus_pa),
                    format!("{:.6}", d.zener_ratio),
                    format!("{:.2}", d.bulk_over_shear),
                ]
            })
            .collect(),
    });
    b.push(Block::Paragraph("Verified: the periodic stiffness of both forms equals their closed forms (C += lambda_v delta_ij delta_kl plus the LAMMPS form's extra normal stiffness a_v/L0) on SC, BCC, FCC and HCP to 1e-9 (tests/volumetric.rs, validate-law's patch test); `volumetric_bond` passes the whole validate-law suite at the calibrated parameters, including the cluster checks a multibody term needs (balance, objectivity, energy gradient, assembled tangent vs finite differences, zero work around a closed loop); `volume_factor_bond` passes balance, objectivity and the tangent but does work around a closed loop of a cluster with surfaces (no energy: the static solver uses its symmetric tangent); explicit dynamics equals statics; LAMMPS 22Jul2025 `bond_style bpm/spring volume/factor yes` runs the same gripped FCC cube as `volume_factor_bond` with ks = 0 (crosscheck table above).".into()));
    b
}

/// The diagnosis of a real rubber's measured curve: the one data set here
/// that no model made, neither the paper's nor rubberdem's.
pub(super) fn real_rubber_section(r: &Report, panels: &mut Vec<(String, String)>) -> Vec<Block> {
    let d = &r.real_rubber_diagnosis;
    let s = crate::diagnose::report::fit_sweep(
        d,
        FigureId::RealRubber,
        "Real rubber: Kawabata et al. (1981), isoprene vulcanizate in uniaxial tension, diagnosed",
    );
    let lateral = d
        .anisotropy
        .as_ref()
        .map(|a| {
            format!(
                " To match the lateral strain at all, the linear lattice needs kn/ks = {:.3} (Zener ratio {:.2}, nu[111] = {:.3}): a rubber's nu of about 0.5 is out of an isotropic bonded lattice's reach (see \"Can a bonded lattice be rubber?\").",
                a.baseline_kn_over_ks, a.baseline_zener, a.baseline_nu_111
            )
        })
        .unwrap_or_default();
    vec![
        heading(2, &s.title, s.id.as_str()),
        Block::Paragraph(format!(
            "Measured data, not made by any model here: the {} uniaxial states of Kawabata et al. (Macromolecules 14, 1981, 154-162) up to 30 % strain, nominal stress and lateral strain as tabulated (reference/kawabata1981_uniaxial.csv cites the source). `rubberdem diagnose` fits the paper's BCC specimen with the linear contact bond (the baseline) and every candidate extension, as it does for a user's file.",
            d.points
        )),
        figure(&s, panels),
        Block::List(vec![
            format!(
                "Named cause: {} (held-out RMSE {:.4} -> {:.4} MPa, gain {:.2}). Ranking: {}.",
                d.cause.name(),
                1e-6 * d.baseline_rmse_pa,
                1e-6 * d.extended_rmse_pa,
                d.gain,
                d.confidence
            ),
            format!("Model-free features of the data: {}.", d.features.describe()),
            format!(
                "What this protocol cannot tell: {}.{lateral}",
                if d.not_identifiable.is_empty() {
                    "nothing".to_string()
                } else {
                    d.not_identifiable
                        .iter()
                        .map(|u| u.cause.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            ),
        ]),
    ]
}

/// The three or four findings that matter, each with the section that
/// shows it.
fn findings(r: &Report) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let exact = periodic_value(r, FigureId::Fig4, "BCC theory", 4.5).and_then(|p| p.poisson_ratio);
    if let (Ok(paper), Some(exact)) = (reference::value("bcc_nu_estar"), exact) {
        out.push((
            format!("The paper's BCC nu = {paper} (stated for E* 0.5-28 MPa) is not the lattice's: exact theory gives nu = {exact:.4} along [100] at kn/ks 4.5, and E* cannot change nu. Where the two differ and why:"),
            "discrepancies".to_string(),
        ));
    }
    let peer_rows: Vec<&crate::crosscheck::Row> = r
        .peer_cases
        .iter()
        .flat_map(|c| &c.rows)
        .filter(|row| row.status == "ok")
        .collect();
    if peer_rows.is_empty() {
        out.push((
            "LAMMPS and YADE were not run in this report (the crosscheck table says why)."
                .to_string(),
            "crosscheck".to_string(),
        ));
    } else {
        let worst = |f: fn(&crate::crosscheck::Row) -> Option<f64>| {
            peer_rows
                .iter()
                .filter_map(|row| f(row))
                .fold(0.0f64, |a, v| a.max(v.abs()))
        };
        out.push((
            format!(
                "LAMMPS and YADE, run from rubberdem's generated inputs, agree with rubberdem within {:.3} % in E and {:.3} % in nu over {} runs of {} cases.",
                100.0 * worst(|row| row.rel_diff_e),
                100.0 * worst(|row| row.rel_diff_nu),
                peer_rows.len(),
                r.peer_cases.len()
            ),
            "crosscheck".to_string(),
        ));
    }
    let d = &r.tyre_diagnosis;
    out.push((
        format!(
            "The tyre curve (Fig. 10, reconstructed from Table 2's four switched inputs) is one law: `diagnose` names {} (held-out RMSE gain {:.2} over the linear bond).",
            d.cause.name(),
            d.gain
        ),
        FigureId::Fig10.as_str().to_string(),
    ));
    let d = &r.real_rubber_diagnosis;
    out.push((
        format!(
            "Real rubber (Kawabata et al. 1981, measured): `diagnose` names {}, held-out RMSE {:.4} -> {:.4} MPa (gain {:.2}); the rubber's nu near 0.5 is out of the bonded lattice's reach without the volumetric extension.",
            d.cause.name(),
            1e-6 * d.baseline_rmse_pa,
            1e-6 * d.extended_rmse_pa,
            d.gain
        ),
        FigureId::RealRubber.as_str().to_string(),
    ));
    out
}

pub(super) fn periodic_value(
    report: &Report,
    id: FigureId,
    label: &str,
    x: f64,
) -> Option<study::Point> {
    report
        .sweeps
        .iter()
        .find(|s| s.id == id)?
        .series(label)?
        .points
        .iter()
        .find(|p| (p.x - x).abs() < 1e-12)
        .cloned()
}

pub(super) fn discrepancies(r: &Report) -> Vec<Block> {
    let mut items = Vec::new();
    let bcc = periodic_value(r, FigureId::Fig4, "BCC theory", 4.5);
    let fcc = periodic_value(r, FigureId::Fig4, "FCC theory", 4.5);
    let hcp = periodic_value(r, FigureId::Fig4, "HCP theory", 4.5);
    let bcc100 = periodic_value(r, FigureId::Fig4, "BCC theory", 100.0);
    let paper = |id: &str| reference::value(id).unwrap_or(f64::NAN);
    let peer_nu: Vec<String> = r
        .peer_cases
        .iter()
        .flat_map(|c| c.rows.iter())
        .filter(|row| row.status == "ok" || row.status == "reference")
        .map(|row| {
            format!(
                "{} {:.4} ({})",
                row.code,
                row.poisson_ratio.unwrap_or(f64::NAN),
                row.case
            )
        })
        .collect();
    let central = |p: Packing| {
        r.sweeps
            .iter()
            .find(|s| s.id == FigureId::Fig4)
            .and_then(|s| {
                s.findings
                    .iter()
                    .find(|f| f.starts_with(&p.name().to_uppercase()))
                    .cloned()
            })
            .unwrap_or_default()
    };
    let an = |p: Packing, ratio: f64| {
        r.anisotropy
            .iter()
            .find(|a| a.packing == p && a.kn_over_ks == ratio)
            .and_then(|a| a.directional.clone().ok())
    };
    if let (Some(b), Some(d)) = (&bcc, an(Packing::Bcc, 4.5)) {
        items.push(format!(
            "BCC Poisson's ratio. Paper: {} at kn/ks 4.5 for every E* (Figs. 3, 4, 6). Exact theory: {:.4} along [100] (= (kn/ks - 1)/(2 kn/ks + 1)); our periodic cell and finite specimens agree, and so do the peers where run: {}. Cause: with shear springs BCC's nu along [100] reaches 0.5 only as ks -> 0 ({:.4} at kn/ks 100, where E has fallen to {:.3} MPa), and there the lattice is nearly a mechanism: at kn/ks 4.5 already, nu along [111] is {:.4} and under [110] loading the two lateral ratios are {:.4} (to [001]) and {:.4} (to [1-10]), Zener ratio {:.2}. The paper's value is the central-force limit of BCC (ks = 0, a mechanism with C11 = C12), as if its shear springs carried no load.",
            paper("bcc_nu_estar"),
            b.poisson_ratio.unwrap_or(f64::NAN),
            if peer_nu.is_empty() { "no peer installed".to_string() } else { peer_nu.join("; ") },
            bcc100.as_ref().and_then(|p| p.poisson_ratio).unwrap_or(f64::NAN),
            1e-6 * bcc100.as_ref().and_then(|p| p.young_modulus_pa).unwrap_or(f64::NAN),
            d.along_111.poisson_ratio_1,
            d.along_110.poisson_ratio_1,
            d.along_110.poisson_ratio_2,
            d.zener_ratio,
        ));
    }
    if let (Some(f), Some(h)) = (&fcc, &hcp) {
        let hd = an(Packing::Hcp, 4.5);
        items.push(format!(
            "FCC and HCP Poisson's ratios. Paper: {} and {}. Exact theory at kn/ks 4.5: FCC {:.4}; HCP {:.4} (the mean of {:.4} to y, in the basal plane, and {:.4} to z, the c axis). The paper's FCC value equals FCC's central-force limit 1/3 ({}), the same signature as BCC's 0.5: the paper's numbers match lattices whose shear springs carry no load, not the Table 1 inputs. HCP's central limit is 1/3 and 1/6 (mean 1/4); the paper's 0.19 matches neither, and it does not say along which axis it loaded HCP.",
            paper("fcc_nu"),
            paper("hcp_nu"),
            f.poisson_ratio.unwrap_or(f64::NAN),
            h.poisson_ratio.unwrap_or(f64::NAN),
            hd.as_ref().map_or(f64::NAN, |d| d.along_100.poisson_ratio_1),
            hd.as_ref().map_or(f64::NAN, |d| d.along_100.poisson_ratio_2),
            central(Packing::Fcc),
        ));
    }
    if let Some(s) = r.sweeps.iter().find(|s| s.id == FigureId::Fig5) {
        items.extend(s.findings.iter().cloned());
    }
    if let Some(s) = r.sweeps.iter().find(|s| s.id == FigureId::Fig8) {
        items.push(format!(
            "Particle size (Fig. 8). Paper: E and nu steady above D0/R = {}. Ours: {}",
            paper("d0_over_r_threshold"),
            s.findings.join(" ")
        ));
    }
    if let Some(s) = r.sweeps.iter().find(|s| s.id == FigureId::Fig9) {
        items.push(format!(
            "Aspect ratio (Fig. 9). Paper: the effect is minimal. Ours: {}",
            s.findings.join(" ")
        ));
    }
    items.push(format!(
        "Tyre calibration (Fig. 10, Table 2). {}",
        r.tyre.sweep.findings.join(" ")
    ));
    {
        // Count the sites of the paper's cube for both readings of "0.3 mm".
        use crate::specimen::lattice::fill_box;
        let size = nalgebra::Vector3::new(0.01, 0.01, 0.01);
        let (radius, diameter) = (
            fill_box(Packing::Bcc, 3e-4, size).len(),
            fill_box(Packing::Bcc, 1.5e-4, size).len(),
        );
        items.push(format!(
            "Particle size in the text. The paper writes 'diameter 0.3 mm' and 5,488 spheres. BCC sites whose spheres fit the 10 mm cube: {radius} with radius 0.3 mm, {diameter} with diameter 0.3 mm. We use R = 0.3 mm."
        ));
    }
    if let Some(f) = r
        .sweeps
        .iter()
        .find(|s| s.id == FigureId::Fig2)
        .and_then(|s| s.findings.iter().find(|f| f.starts_with("Clamped grips")))
    {
        items.push(format!(
            "Large strain with clamped grips (the paper does not say how its end balls were held). {f} The infinite lattice stays stable to 15 %. Figs. 2 and 10 therefore use laterally sliding grips."
        ));
    }
    let mut blocks = vec![
        heading(2, "Discrepancies: where the paper differs from exact theory and the peers", "discrepancies"),
        Block::Paragraph("Each item: the paper's value, ours, the evidence, and the named cause. Every number here was computed by this run.".into()),
        Block::List(items),
    ];
    let mut rows = Vec::new();
    for a in &r.anisotropy {
        let ratio = if a.kn_over_ks.is_infinite() {
            "∞ (ks = 0)".into()
        } else {
            short(a.kn_over_ks)
        };
        match &a.directional {
            Ok(d) => rows.push(vec![
                a.packing.name().to_uppercase(),
                ratio,
                format!("{:.4}", 1e-6 * d.along_100.young_modulus_pa),
                format!("{:.4}", d.along_100.poisson_ratio_1),
                format!(
                    "{:.4} / {:.4}",
                    d.along_110.poisson_ratio_1, d.along_110.poisson_ratio_2
                ),
                format!("{:.4}", 1e-6 * d.along_111.young_modulus_pa),
                format!("{:.4}", d.along_111.poisson_ratio_1),
                format!("{:.3}", d.zener_ratio),
                format!("{:.3}", d.bulk_over_shear),
            ]),
            Err(e) => rows.push(vec![
                a.packing.name().to_uppercase(),
                ratio,
                format!("unstable: {e}"),
            ]),
        }
    }
    blocks.push(Block::Table {
        id: "table-anisotropy".into(),
        caption: "Anisotropy of the infinite lattices (exact theory): E and nu by direction, Zener ratio 2C44/(C11-C12), Voigt K/G".into(),
        header: ["packing", "kn/ks", "E [100] MPa", "nu [100]", "nu [110] to [001] / [1-10]", "E [111] MPa", "nu [111]", "Zener", "K/G"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows,
    });
    blocks
}

/// The report's blocks and its SVG panels (name, svg).
pub fn document(r: &Report) -> (String, Vec<Block>, Vec<(String, String)>) {
    let title = "rubberdem: the rubber-tyre DEM study of Ren, Cheng & Xu, reproduced and verified"
        .to_string();
    let mut panels = Vec::new();
    let mut b = Vec::new();
    b.push(Block::Paragraph(format!(
        "rubberdem {} ({:?} run). The paper models rubber tyre strips in PFC3D as regular sphere packings joined by linear contact bonds and measures E and nu in uniaxial tension. Every figure below is run three ways: rubberdem's periodic cell (the infinite lattice, blue rings), exact lattice theory (black lines) and rubberdem's finite gripped specimen measured as PFC does (6 mm measurement sphere, eq. 2; vermillion dots); LAMMPS and YADE run the crosscheck cases; the paper's stated values are purple rings.",
        r.version, r.fidelity,
    )));
    b.push(heading(2, "Summary", "summary"));
    let failures: Vec<&str> = r
        .checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name.as_str())
        .collect();
    let mut verdict = vec![if failures.is_empty() {
        format!("Verdict: all {} verification checks pass.", r.checks.len())
    } else {
        format!(
            "Verdict: {} of {} verification checks FAIL: {}.",
            failures.len(),
            r.checks.len(),
            failures.join("; ")
        )
    }];
    verdict.push(format!(
        "Peers: {}.",
        r.peers
            .iter()
            .map(|(name, status)| format!("{name} {status}"))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    b.push(Block::List(verdict));
    b.push(Block::Links(findings(r)));
    // At a glance: the Table 1 point by every source.
    let paper = |id: &str| reference::value(id).map(short).unwrap_or_default();
    let f6 = r.sweeps.iter().find(|s| s.id == FigureId::Fig6);
    let cube = f6
        .and_then(|s| s.series("BCC finite, paper's cube"))
        .and_then(|s| s.points.iter().find(|p| p.x > 0.0).cloned());
    let bcc_t = periodic_value(r, FigureId::Fig4, "BCC theory", 4.5);
    let bcc_p = periodic_value(r, FigureId::Fig4, "BCC periodic", 4.5);
    let mut glance = vec![vec![
        "paper (text)".into(),
        "-".into(),
        paper("bcc_nu_estar"),
        "Ren, Cheng & Xu: nu = 0.5 at E* 0.5-28 MPa".into(),
    ]];
    glance.push(vec![
        "exact lattice theory".into(),
        mpa(bcc_t.as_ref().and_then(|p| p.young_modulus_pa)),
        num(bcc_t.as_ref().and_then(|p| p.poisson_ratio)),
        "infinite lattice, [100]".into(),
    ]);
    glance.push(vec![
        "rubberdem periodic cell".into(),
        mpa(bcc_p.as_ref().and_then(|p| p.young_modulus_pa)),
        num(bcc_p.as_ref().and_then(|p| p.poisson_ratio)),
        "the law's own tangent, internal relaxation".into(),
    ]);
    glance.push(vec![
        "rubberdem finite (paper's cube)".into(),
        mpa(cube.as_ref().and_then(|p| p.young_modulus_pa)),
        num(cube.as_ref().and_then(|p| p.poisson_ratio)),
        "5,488 spheres, clamped, 1 %, sphere stress".into(),
    ]);
    if r.peer_cases.is_empty() {
        glance.push(vec![
            "LAMMPS, YADE".into(),
            "-".into(),
            "-".into(),
            "not run (--no-peers)".into(),
        ]);
    }
    for c in &r.peer_cases {
        for row in &c.rows {
            if row.code.starts_with("exact") {
                continue;
            }
            glance.push(vec![
                row.code.clone(),
                mpa(row.young_modulus_pa),
                num(row.poisson_ratio),
                format!("{}: {}", row.case, row.status),
            ]);
        }
    }
    b.push(Block::Table {
        id: "table-glance".into(),
        caption: "At a glance: BCC, Table 1 (E* 20 MPa, kn/ks 4.5), by every source".into(),
        header: vec![
            "source".into(),
            "E [MPa]".into(),
            "nu".into(),
            "what".into(),
        ],
        rows: glance,
    });
    b.push(Block::Paragraph("The finite specimens' E differs from the infinite lattice's by design: the paper's E is the sphere stress over the grip strain of a clamped cube, which the grips stiffen (Figs. 8, 9). The crosscheck rows compare the same 3 mm specimen in every code, measured with identical definitions (grip reaction / occupied area, eq. 2); the periodic rows run the infinite lattice in each peer (four box strains relaxed at fixed box, virial stress, E and nu from the inverted normal block) against rubberdem's periodic cell.".into()));
    for s in r.sweeps.iter().filter(|s| !s.id.is_fig11()) {
        b.extend(sweep_blocks(s, &mut panels));
        if s.id == FigureId::Fig6 {
            b.push(heading(
                2,
                "Fig. 7: particle displacements at 1 % strain",
                "fig7",
            ));
            let mut fig = Vec::new();
            for f in &r.midplane {
                if let Some(svg) = plot::midplane(f, 20.0) {
                    let name = format!(
                        "fig7_{}",
                        if f.strain > 0.0 {
                            "tension"
                        } else {
                            "compression"
                        }
                    );
                    panels.push((name.clone(), svg.clone()));
                    fig.push((name, svg));
                }
            }
            b.push(Block::Figure {
                id: "figure-fig7".into(),
                caption: "Fig. 7: the paper's cube, mid-plane particles (grey) and their displacements x20 (blue): necking in tension, bulging in compression".into(),
                panels: fig,
            });
        }
    }
    // Fig. 10, with the diagnosed one-law fit drawn in.
    let mut ts = r.tyre.sweep.clone();
    let d = &r.tyre_diagnosis;
    if let Some(f) = d.fits.iter().find(|f| f.cause == d.cause) {
        let curve = tyre::reconstructed_curve().unwrap_or_default();
        let points = curve
            .iter()
            .skip(1)
            .zip(&f.predicted)
            .step_by(5)
            .map(|(c, p)| study::Point {
                x: c.0,
                stress_pa: Some(p.0),
                young_modulus_pa: Some(p.0 / c.0),
                ..study::Point::default()
            })
            .collect();
        ts.series.push(study::Series::new(
            format!("one law: {} (diagnosed)", f.law),
            SeriesKind::Finite,
            points,
        ));
    }
    let ts = &ts;
    b.push(heading(2, &ts.title, ts.id.as_str()));
    b.push(Block::Paragraph(format!(
        "Setup: {}. Run time {:.1} s.",
        ts.setup, ts.wall_time_s
    )));
    b.push(figure(ts, &mut panels));
    let mut findings = ts.findings.clone();
    findings.push(format!(
        "One law instead of four switched inputs: `rubberdem diagnose` on the reconstructed curve names {} (gain {:.2} in held-out RMSE over the linear bond). {}",
        d.cause.name(),
        d.gain,
        d.summary
    ));
    b.push(Block::List(findings));
    b.push(Block::Table {
        id: "table-fig10".into(),
        caption: "fig10: what each switch of E* does (PFC absolute normal-force update)".into(),
        header: [
            "strain [%]",
            "E* before -> after [MPa]",
            "stress before [MPa]",
            "stress after [MPa]",
            "unbalanced ratio before",
            "unbalanced ratio after",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: r
            .tyre
            .switches
            .iter()
            .map(|s| {
                vec![
                    short(100.0 * s.strain),
                    format!(
                        "{} -> {}",
                        short(1e-6 * s.estar_before_pa),
                        short(1e-6 * s.estar_after_pa)
                    ),
                    format!("{:.4}", 1e-6 * s.stress_before_pa),
                    format!("{:.4}", 1e-6 * s.stress_after_absolute_pa),
                    format!("{:.1e}", s.unbalanced_before),
                    format!("{:.1e}", s.unbalanced_after_absolute),
                ]
            })
            .collect(),
    });
    b.extend(real_rubber_section(r, &mut panels));
    // Fig. 11.
    b.push(heading(2, "Fig. 11: design chart and its inverse", "fig11"));
    for s in r.sweeps.iter().filter(|s| s.id.is_fig11()) {
        b.push(Block::Paragraph(format!(
            "{} ({}; {:.1} s).",
            s.title, s.setup, s.wall_time_s
        )));
        b.push(figure(s, &mut panels));
        b.push(lattice_table(s));
    }
    b.push(Block::Table {
        id: "table-inverse".into(),
        caption: "Inverse design: the E* and kn/ks that give a target E and nu along [100]".into(),
        header: [
            "packing",
            "target E [MPa]",
            "target nu",
            "infinite lattice",
            "finite specimen (refined)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: r
            .inverse
            .iter()
            .map(|i| {
                vec![
                    i.packing.name().to_uppercase(),
                    short(1e-6 * i.target_young_modulus_pa),
                    short(i.target_poisson_ratio),
                    match &i.periodic {
                        Ok(d) => design_text(d),
                        Err(e) => format!("unreachable: {e}"),
                    },
                    match &i.finite {
                        None => "-".into(),
                        Some(Ok(d)) => {
                            format!("{} ({} finite runs)", design_text(d), d.finite_runs)
                        }
                        Some(Err(e)) => format!("failed: {e}"),
                    },
                ]
            })
            .collect(),
    });
    // Can a bonded lattice be rubber?
    let rs = &r.rubber.sweep;
    b.push(heading(2, "Can a bonded lattice be rubber?", "rubber"));
    b.push(Block::Paragraph(format!(
        "The paper's central claim is that BCC packing 'could achieve a Poisson's ratio of 0.5 representing no volume change'. Rubber's defining property is nu -> 0.5 in every direction at finite E. Setup: {} ({:.1} s).",
        rs.setup, rs.wall_time_s
    )));
    b.push(figure(rs, &mut panels));
    b.push(Block::List(rs.findings.clone()));
    b.push(Block::Table {
        id: "table-rubber".into(),
        caption: "Each packing's best case: the kn/ks (1 to 1000) where the smallest directional nu is largest, and the near-central limit".into(),
        header: ["packing", "kn/ks", "smallest nu (all directions)", "nu [100]", "nu [110] to [001] / [1-10]", "nu [111]", "Zener", "K/G", "nu [100] at kn/ks 1000", "E [100] at 1000 [MPa]"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: r
            .rubber
            .best
            .iter()
            .map(|c| {
                let d = &c.directional;
                vec![
                    c.packing.name().to_uppercase(),
                    short(c.kn_over_ks),
                    f4(c.min_poisson_ratio),
                    f4(d.along_100.poisson_ratio_1),
                    format!("{} / {}", f4(d.along_110.poisson_ratio_1), f4(d.along_110.poisson_ratio_2)),
                    f4(d.along_111.poisson_ratio_1),
                    format!("{:.3}", d.zener_ratio),
                    format!("{:.3}", d.bulk_over_shear),
                    f4(c.nu_100_at_1000),
                    format!("{:.4}", 1e-6 * c.e_100_at_1000_pa),
                ]
            })
            .collect(),
    });
    b.extend(incompressible_section(r, &mut panels));
    b.extend(discrepancies(r));
    b.extend(verification(r, &mut panels));
    b.push(heading(2, "Versions, machine and run time", "versions"));
    let mut rows = vec![vec!["rubberdem".to_string(), r.version.to_string()]];
    rows.extend(r.peers.iter().map(|(a, b)| vec![a.clone(), b.clone()]));
    rows.push(vec!["machine".into(), r.machine.clone()]);
    b.push(Block::Table {
        id: "table-versions".into(),
        caption: "Codes and machine".into(),
        header: vec!["what".into(), "version / status".into()],
        rows,
    });
    let mut rows: Vec<Vec<String>> = r
        .timings
        .iter()
        .map(|t| vec![t.part.clone(), format!("{:.1}", t.seconds)])
        .collect();
    rows.push(vec!["total".into(), format!("{:.1}", r.wall_time_s)]);
    b.push(Block::Table {
        id: "table-timings".into(),
        caption: "Wall time of each part [s]".into(),
        header: vec!["part".into(), "seconds".into()],
        rows,
    });
    (title, b, panels)
}
