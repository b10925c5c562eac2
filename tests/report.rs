//! The study and its report: every sweep's periodic cell against exact
//! theory, coordination numbers against a brute-force count, the inverse
//! design round trip, Table 2's reconstruction, determinism, and the
//! report itself built with no peer installed and parsed.

use nalgebra::Vector3;
use rubberdem::experiment::TestParams;
use rubberdem::law::LawParams;
use rubberdem::specimen::{Packing, Specimen, SpecimenParams};
use rubberdem::study::{self, design, reference, tyre, Fidelity, StudyOptions};
use std::process::Command;

fn quiet() -> rubberdem::progress::Silent {
    rubberdem::progress::Silent
}

/// Pairs closer than the bond cutoff, by checking every pair (minimum
/// image when `periodic`).
fn brute_force_coordination(s: &Specimen) -> f64 {
    let cut = s.params.cutoff();
    let n = s.len();
    let mut pairs = 0usize;
    for i in 0..n {
        for j in i + 1..n {
            let mut d: Vector3<f64> = s.positions[j] - s.positions[i];
            if let Some(b) = s.periodic {
                for a in 0..3 {
                    d[a] -= b[a] * (d[a] / b[a]).round();
                }
            }
            if d.norm() <= cut {
                pairs += 1;
            }
        }
    }
    2.0 * pairs as f64 / n as f64
}

#[test]
fn overlap_sweep_coordination_equals_a_brute_force_count() {
    let sweep = study::fig5_overlap(&StudyOptions::default(), &quiet()).unwrap();
    for packing in [Packing::Bcc, Packing::Fcc, Packing::Hcp] {
        let name = packing.name().to_uppercase();
        let per = sweep.series(&format!("{name} periodic")).unwrap();
        for p in &per.points {
            let params = SpecimenParams {
                packing,
                overlap: p.x,
                ..SpecimenParams::default()
            };
            let cell = Specimen::build_periodic(&params, study::periodic_cells(&params)).unwrap();
            assert_eq!(
                p.coordination,
                Some(brute_force_coordination(&cell)),
                "{name} overlap {}",
                p.x
            );
        }
        let fin = sweep.series(&format!("{name} finite")).unwrap();
        for p in fin.points.iter().step_by(2) {
            let params = SpecimenParams {
                packing,
                overlap: p.x,
                radius_m: StudyOptions::default().sweep_radius(),
                ..SpecimenParams::default()
            };
            let s = Specimen::build(&params).unwrap();
            assert_eq!(
                p.coordination,
                Some(brute_force_coordination(&s)),
                "{name} finite overlap {}",
                p.x
            );
        }
    }
    // The jump of BCC: 8 below 1 - (sqrt(3)/2)(1 + tol), 14 above.
    let per = sweep.series("BCC periodic").unwrap();
    let jump = 1.0 - 3f64.sqrt() / 2.0 * (1.0 + 1e-6);
    for p in &per.points {
        let expected = if p.x >= jump { 14.0 } else { 8.0 };
        assert_eq!(p.coordination, Some(expected), "overlap {}", p.x);
    }
}

#[test]
fn every_sweep_periodic_cell_equals_exact_theory_at_every_point() {
    let opts = StudyOptions::default();
    let bar = quiet();
    let sweeps = vec![
        study::fig3_estar(&opts, &bar).unwrap(),
        study::fig4_kn_over_ks(&opts, &bar).unwrap(),
        study::fig5_overlap(&opts, &bar).unwrap(),
        study::fig2_strain(&opts, &bar).unwrap(),
        design::fig11a_chart(&opts).unwrap(),
        design::fig11b_chart(&opts).unwrap(),
    ];
    let mut pairs = 0;
    for s in &sweeps {
        for per in s
            .series
            .iter()
            .filter(|x| x.kind == study::SeriesKind::Periodic)
        {
            let g = per.label.trim_end_matches(" periodic");
            let th = s
                .series(&format!("{g} theory"))
                .expect("theory beside periodic");
            assert_eq!(per.points.len(), th.points.len());
            for (p, t) in per.points.iter().zip(&th.points) {
                assert_eq!(p.x, t.x);
                match (
                    p.young_modulus_pa,
                    t.young_modulus_pa,
                    p.poisson_ratio,
                    t.poisson_ratio,
                ) {
                    (Some(pe), Some(te), Some(pn), Some(tn)) => {
                        assert!(
                            (pe - te).abs() <= 1e-9 * te.abs(),
                            "{} {g} x {}: E {pe} vs {te}",
                            s.id,
                            p.x
                        );
                        assert!(
                            (pn - tn).abs() <= 1e-9,
                            "{} {g} x {}: nu {pn} vs {tn}",
                            s.id,
                            p.x
                        );
                        pairs += 1;
                    }
                    other => panic!("{} {g} x {}: missing values {other:?}", s.id, p.x),
                }
            }
        }
    }
    assert!(pairs > 200, "{pairs} points compared");
}

#[test]
fn fig4_refuses_the_central_bcc_lattice_instead_of_giving_numbers() {
    let s = study::fig4_kn_over_ks(&StudyOptions::default(), &quiet()).unwrap();
    let central = s
        .findings
        .iter()
        .find(|f| f.starts_with("BCC, central limit"))
        .unwrap();
    assert!(central.contains("unstable"), "{central}");
    let fcc = s
        .findings
        .iter()
        .find(|f| f.starts_with("FCC, central limit"))
        .unwrap();
    assert!(fcc.contains("nu = 0.3333"), "{fcc}");
}

#[test]
fn inverse_design_round_trips_on_the_lattice_and_the_finite_specimen() {
    // Infinite lattice: (E, nu) -> (E*, kn/ks) -> periodic run -> (E, nu).
    for (packing, nu) in [
        (Packing::Bcc, 0.45),
        (Packing::Bcc, 0.2),
        (Packing::Fcc, 0.3),
        (Packing::Hcp, 0.2),
    ] {
        let spec = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let d = design::inverse_periodic(&spec, 20e6, nu).unwrap();
        let p = study::periodic_point(
            0.0,
            &spec,
            &LawParams {
                estar_pa: d.estar_pa,
                kn_over_ks: d.kn_over_ks,
                ..LawParams::default()
            },
        );
        assert!(
            (p.young_modulus_pa.unwrap() / 20e6 - 1.0).abs() < 1e-6,
            "{packing} {d:?}"
        );
        assert!(
            (p.poisson_ratio.unwrap() - nu).abs() < 1e-6,
            "{packing} {d:?}"
        );
        if packing == Packing::Bcc {
            // Closed form of BCC along [100]: nu = (rho - 1)/(2 rho + 1).
            assert!((d.kn_over_ks - (1.0 + nu) / (1.0 - 2.0 * nu)).abs() < 1e-8 * d.kn_over_ks);
        }
    }
    // nu = 0.5 needs ks = 0, where E = 0: refused, naming the target.
    let e = design::inverse_periodic(&SpecimenParams::default(), 20e6, 0.5).unwrap_err();
    assert!(e.to_string().contains("target poisson_ratio"), "{e}");
    // Finite: refined on a small cube, then run forward independently.
    let spec = SpecimenParams {
        radius_m: 1e-3,
        ..SpecimenParams::default()
    };
    let test = TestParams {
        strain: 0.01,
        steps: 1,
        measurement_sphere_diameter_m: 4e-3,
        ..TestParams::default()
    };
    let d = design::inverse_finite(&spec, &test, 20e6, 0.4).unwrap();
    let law = LawParams {
        estar_pa: d.estar_pa,
        kn_over_ks: d.kn_over_ks,
        ..LawParams::default()
    };
    let f = study::finite(&spec, &law, &test).unwrap().summary;
    assert!((f.young_modulus_pa / 20e6 - 1.0).abs() < 0.01, "{f:?}");
    assert!((f.poisson_ratio / 0.4 - 1.0).abs() < 0.01, "{f:?}");
}

#[test]
fn table2_reconstruction_matches_its_file_and_its_integral() {
    let committed = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference/tyre_shred_reconstructed.csv"
    ))
    .unwrap();
    assert_eq!(
        committed,
        tyre::reconstructed_csv().unwrap(),
        "regenerate: cargo run --release --example write_tyre_reference"
    );
    // The stress at 15 % is the integral of the piecewise tangent, by hand:
    // (20/33)(33 x 2.2 + 23 x 2.3 + 18 x 3.5 + 11 x 7.0) % MPa.
    let end = tyre::reconstructed_curve()
        .unwrap()
        .last()
        .copied()
        .unwrap();
    let by_hand = 20.0 / 33.0 * (33.0 * 0.022 + 23.0 * 0.023 + 18.0 * 0.035 + 11.0 * 0.07) * 1e6;
    assert!(
        (end.1 - by_hand).abs() < 1e-6 * by_hand,
        "{end:?} vs {by_hand}"
    );
    assert_eq!(reference::table2().unwrap().len(), 4);
}

#[test]
fn paper_values_each_name_their_source() {
    let v = reference::values().unwrap();
    assert!(v.len() >= 12);
    for x in &v {
        assert!(!x.source.is_empty() && x.value.is_finite(), "{x:?}");
    }
    assert_eq!(reference::value("bcc_overlap_transition").unwrap(), 0.0587);
}

#[test]
fn sweeps_are_deterministic_for_any_thread_count() {
    let run = |threads| {
        rubberdem::solver::with_threads(threads, || {
            let s = study::fig3_estar(&StudyOptions::default(), &quiet()).unwrap();
            serde_json::to_string(&s.series).unwrap()
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn tyre_switching_rescales_stress_by_the_estar_ratio() {
    let t = tyre::fig10_tyre(
        &StudyOptions {
            fidelity: Fidelity::Quick,
        },
        &quiet(),
    )
    .unwrap();
    assert_eq!(t.switches.len(), 3);
    for s in &t.switches {
        // Absolute update: the stress jumps by exactly the E* ratio.
        let ratio = s.stress_after_absolute_pa / s.stress_before_pa;
        assert!((ratio - s.estar_after_pa / s.estar_before_pa).abs() < 1e-12);
        // Converged before, unbalanced after: the normal and shear forces
        // no longer balance on any particle.
        assert!(s.unbalanced_before < 1e-9, "{s:?}");
        assert!(
            s.unbalanced_after_absolute > 1e3 * s.unbalanced_before,
            "{s:?}"
        );
    }
    assert!(
        t.sweep.checks.iter().all(|c| c.passed),
        "{:?}",
        t.sweep.checks
    );
}

/// The CLI report with no peer reachable: every figure and table present,
/// the HTML parses, peers say "not installed".
#[test]
fn report_builds_without_peers_and_its_html_parses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let status = Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args(["report", "--out"])
        .arg(&out)
        .env_clear()
        .env("PATH", dir.path())
        .env("HOME", dir.path())
        .status()
        .unwrap();
    assert!(status.success());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let doc = roxmltree::Document::parse_with_options(
        &html,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .expect("index.html is well-formed");
    let ids: Vec<&str> = doc
        .descendants()
        .filter_map(|n| n.attribute("id"))
        .collect();
    for fig in [
        "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11a", "fig11b",
    ] {
        assert!(
            ids.contains(&format!("figure-{fig}").as_str()),
            "figure {fig} missing"
        );
        let figure = doc
            .descendants()
            .find(|n| n.attribute("id") == Some(&format!("figure-{fig}")))
            .unwrap();
        let svgs = figure
            .descendants()
            .filter(|n| n.tag_name().name() == "svg")
            .count();
        assert!(svgs >= 1, "figure {fig} has no plot");
    }
    for table in [
        "summary",
        "verification",
        "table-glance",
        "table-crosscheck",
        "table-fig4",
        "table-fig10",
        "table-inverse",
        "table-anisotropy",
        "table-rubber",
        "table-versions",
        "table-timings",
    ] {
        assert!(ids.contains(&table), "table {table} missing");
    }
    assert!(ids.contains(&"discrepancies"));
    // Findings first, figures next, the verification tables last (grouped,
    // each folded unless a check in it failed).
    let at = |needle: &str| {
        html.find(needle)
            .unwrap_or_else(|| panic!("{needle} missing"))
    };
    assert!(at("id=\"summary\"") < at("id=\"figure-fig2\""));
    assert!(at("id=\"figure-fig11b\"") < at("id=\"verification\""));
    let groups = ids
        .iter()
        .filter(|i| i.starts_with("table-verification-"))
        .count();
    assert!(groups >= 3, "verification groups: {groups}");
    assert!(
        !html.contains("<details class=\"failed\""),
        "no check failed, none open"
    );
    assert!(
        html.contains("not installed"),
        "peer rows must say not installed"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Discrepancies") && md.contains("![fig4_nu](fig4_nu.svg)"));
    // No text prints a non-finite number, not even an input's: the central
    // limit kn/ks = inf is written as ks = 0.
    for (name, text) in [("index.html", &html), ("report.md", &md)] {
        let bytes = text.as_bytes();
        let word = |at: usize, len: usize| {
            let letter = |i: Option<&u8>| i.is_some_and(|c| c.is_ascii_alphabetic());
            !letter(at.checked_sub(1).and_then(|i| bytes.get(i))) && !letter(bytes.get(at + len))
        };
        for token in ["inf", "NaN"] {
            let found = text
                .match_indices(token)
                .find(|(at, _)| word(*at, token.len()));
            assert!(
                found.is_none(),
                "{name} prints {token}: {:?}",
                found
                    .and_then(|(at, _)| text.get(at.saturating_sub(60)..(at + 20).min(text.len())))
            );
        }
    }
    assert!(out.join("fig4_nu.svg").is_file());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["passed"], true);
    let rows: Vec<&serde_json::Value> = json["peer_cases"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|c| c["rows"].as_array().unwrap())
        .collect();
    assert!(rows.iter().any(|r| r["code"] == "LAMMPS bpm/rotational"
        && r["status"].as_str().unwrap().starts_with("not installed")));
    assert!(rows.iter().any(|r| r["code"] == "YADE CohFrictMat"
        && r["status"].as_str().unwrap().starts_with("not installed")));
}

/// The directional constants against the cubic compliance in closed form:
/// along [111], S'11 = S11 − 2J/3 and S'12 = S12 + J/3 with
/// J = S11 − S12 − S44/2; along [110], S'11 = S11 − J/2, to [001]
/// S'12 = S12, to [1-10] S'12 = S12 + J/2.
#[test]
fn directional_poisson_ratios_match_the_cubic_closed_forms() {
    use rubberdem::theory;
    for ratio in [1.0, 2.0, 4.5, 10.0, 100.0] {
        let spec = SpecimenParams::default();
        let r = spec.grown_radius();
        let law = rubberdem::law::build(&LawParams {
            kn_over_ks: ratio,
            ..LawParams::default()
        })
        .unwrap();
        let (kn, ks) = law.small_strain_stiffness(&law.physics(r, 2.0 * spec.radius_m));
        let (c11, c12, c44) = theory::cubic_closed_form(
            Packing::Bcc,
            kn,
            ks,
            Packing::Bcc.lattice_constant(spec.radius_m),
        )
        .unwrap();
        let s = theory::cubic_matrix(c11, c12, c44).compliance().unwrap();
        let (s11, s12, s44) = (s[(0, 0)], s[(0, 1)], s[(3, 3)]);
        let j = s11 - s12 - 0.5 * s44;
        let d = study::rubber::directional(Packing::Bcc, ratio).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.abs().max(1e-3);
        assert!(
            close(
                d.along_111.poisson_ratio_1,
                -(s12 + j / 3.0) / (s11 - 2.0 * j / 3.0)
            ),
            "{ratio}"
        );
        assert!(
            close(d.along_110.poisson_ratio_1, -s12 / (s11 - j / 2.0)),
            "{ratio}"
        );
        assert!(
            close(
                d.along_110.poisson_ratio_2,
                -(s12 + j / 2.0) / (s11 - j / 2.0)
            ),
            "{ratio}"
        );
        assert!(close(d.zener_ratio, 2.0 * c44 / (c11 - c12)), "{ratio}");
        // BCC along [100]: nu = (kn - ks)/(2 kn + ks).
        assert!(
            close(
                d.along_100.poisson_ratio_1,
                (ratio - 1.0) / (2.0 * ratio + 1.0)
            ),
            "{ratio}"
        );
    }
    let limit = study::rubber::study().unwrap();
    assert!(
        limit.sweep.checks.iter().all(|c| c.passed),
        "{:?}",
        limit.sweep.checks
    );
    // No packing keeps nu >= 0.49 in every direction.
    assert!(
        limit.best.iter().all(|b| b.min_poisson_ratio < 0.25),
        "{:?}",
        limit.best
    );
}
