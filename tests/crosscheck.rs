//! `cargo test --features crosscheck`: the peers (LAMMPS with the BPM
//! package, YADE) run the same specimens and tests; their E and ν must
//! agree with rubberdem's within 1 %. A missing peer fails the test with
//! the command that installs it.
#![cfg(feature = "crosscheck")]

use rubberdem::crosscheck;
use rubberdem::io::Experiment;
use rubberdem::law::{self, LawParams};
use rubberdem::specimen::{Packing, SpecimenParams};
use rubberdem::validate::{validate_law, ValidateOptions};
use std::time::Duration;

mod common;

fn experiment(packing: Packing, kn_over_ks: f64, strain: f64) -> Experiment {
    let mut e = Experiment {
        specimen: common::cube_params(packing, 3e-3),
        ..Experiment::default()
    };
    e.law.kn_over_ks = kn_over_ks;
    e.test.strain = strain;
    e.test.steps = 1;
    e.test.measurement_sphere_diameter_m = 2e-3;
    e
}

/// Installs the peers on a fresh machine (once per process; the README's
/// test command does all its set-up), then insists they are there.
fn require_peers() {
    static PROVISIONED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    let done = PROVISIONED.get_or_init(|| {
        rubberdem::peers::provision::provision(&mut |m| eprintln!("{m}"))
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    if let Err(e) = done {
        panic!("the peers could not be installed: {e}");
    }
    assert!(
        rubberdem::peers::lammps_bpm().is_some(),
        "LAMMPS with the BPM package is missing: {}",
        rubberdem::peers::LAMMPS_BPM_INSTALL
    );
    assert!(
        rubberdem::peers::yade().is_some(),
        "YADE is missing: apt-get install -y yade"
    );
}

#[test]
fn peers_agree_with_rubberdem_on_every_case() {
    require_peers();
    let mut failures = Vec::new();
    for packing in [Packing::Bcc, Packing::Fcc, Packing::Hcp] {
        for ratio in [2.0, 4.5, 10.0] {
            // Small strain: the codes' finite-strain shear measures differ at
            // O(strain) (0.2 % at 1 % strain for LAMMPS), not their physics.
            for strain in [1e-3, -1e-3] {
                let t = crosscheck::run(
                    &experiment(packing, ratio, strain),
                    0.01,
                    Duration::from_secs(600),
                )
                .unwrap();
                // The periodic cell runs in LAMMPS too, beside the gripped cube.
                assert!(
                    t.rows.iter().any(|r| r.code.contains("(periodic)")),
                    "{:#?}",
                    t.rows
                );
                for r in t
                    .rows
                    .iter()
                    .filter(|r| r.status != "reference" && !r.status.starts_with("theory"))
                {
                    if !r.passed {
                        failures.push(format!(
                            "{} {}: {:?} {:?} {}",
                            r.code, r.case, r.rel_diff_e, r.rel_diff_nu, r.status
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `run --engine lammps --ranks 2`: LAMMPS under MPI runs the whole load
/// path of a small cube (two loading and two unloading states) and
/// rubberdem measures it: E and ν as the native static solver's within the
/// crosscheck tolerance, the same as the serial LAMMPS run, in the same
/// JSON and CSV as a native run.
#[test]
fn lammps_engine_under_mpi_gives_the_native_e_and_nu() {
    require_peers();
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("cube.toml");
    std::fs::write(
        &toml,
        "[specimen]\npacking = \"bcc\"\nlength_m = 0.004\nwidth_m = 0.004\n[test]\nstrain = 0.01\nsteps = 2\nunload = true\nmeasurement_sphere_diameter_m = 0.002\n",
    )
    .unwrap();
    let run = |name: &str, extra: &[&str]| -> serde_json::Value {
        let json = dir.path().join(format!("{name}.json"));
        let csv = dir.path().join(format!("{name}.csv"));
        let mut args = vec![
            "run",
            toml.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ];
        args.extend(extra);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rubberdem"))
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
        assert_eq!(rows, 1 + 4, "{name}: header and four states");
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let native = run("native", &[]);
    let serial = run("serial", &["--engine", "lammps"]);
    let mpi = run("mpi", &["--engine", "lammps", "--ranks", "2"]);
    assert!(mpi["specimen"]["engine"]
        .as_str()
        .unwrap()
        .contains("2 MPI ranks"));
    let f = |v: &serde_json::Value, key: &str| v["measurements"][key].as_f64().unwrap();
    for key in [
        "young_modulus_pa",
        "young_modulus_grip_occupied_pa",
        "poisson_ratio",
    ] {
        let (n, s, m) = (f(&native, key), f(&serial, key), f(&mpi, key));
        assert!(
            (m - n).abs() / n.abs() < 0.01,
            "{key}: native {n}, LAMMPS 2 ranks {m}"
        );
        assert!(
            (m - s).abs() / s.abs() < 1e-6,
            "{key}: serial {s}, 2 ranks {m}"
        );
    }
    // Unloaded back to zero, LAMMPS's grips carry no force: an elastic
    // specimen returns to its reference state.
    let path = mpi["specimen"]["path"].as_array().unwrap();
    let peak = path[1]["grip_force_n"].as_f64().unwrap();
    let end = path[3]["grip_force_n"].as_f64().unwrap();
    assert!(end.abs() < 1e-5 * peak.abs(), "{end} vs {peak}");
}

#[test]
fn peers_build_the_same_bonds_and_stiffnesses() {
    require_peers();
    let law = law::build(&LawParams::default()).unwrap();
    let mut o = ValidateOptions::default();
    o.solver_agreement = false;
    let r = validate_law(law.as_ref(), &o);
    for name in ["peer_lammps_bpm_rotational", "peer_yade_cohfrictmat"] {
        let c = r.check(name).unwrap();
        assert!(
            c.passed && !c.note.starts_with("skipped"),
            "{name}: {}",
            c.note
        );
    }
}

#[test]
fn central_bonds_match_debian_lammps_and_bcc_is_refused() {
    require_peers();
    assert!(
        rubberdem::peers::lammps_central().is_some(),
        "Debian LAMMPS is missing: apt-get install -y lammps"
    );
    for packing in [Packing::Fcc, Packing::Hcp] {
        for strain in [1e-3, -1e-3] {
            let t = crosscheck::run(
                &experiment(packing, f64::INFINITY, strain),
                0.01,
                Duration::from_secs(600),
            )
            .unwrap();
            let central = t
                .rows
                .iter()
                .find(|r| r.code.starts_with("LAMMPS harmonic"))
                .expect("central row");
            assert!(central.passed, "{packing} {strain}: {central:?}");
            assert!(t.passed, "{:#?}", t.rows);
        }
    }
    // BCC with central bonds is a mechanism (C11 = C12): refused, not computed.
    let err = crosscheck::run(
        &experiment(Packing::Bcc, f64::INFINITY, 1e-3),
        0.01,
        Duration::from_secs(600),
    )
    .unwrap_err();
    assert!(err.to_string().contains("unstable lattice"), "{err}");
    // The peer shows it too: Debian LAMMPS's periodic BCC and SC cells with
    // harmonic bonds have a strain that costs no energy (BCC a normal one,
    // SC a shear), FCC and HCP none — as rubberdem's periodic cell says.
    for (packing, mode) in [
        (Packing::Bcc, Some("normal strain")),
        (Packing::Sc, Some("shear strain")),
        (Packing::Fcc, None),
        (Packing::Hcp, None),
    ] {
        let sp = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let law = law::build(&LawParams {
            kn_over_ks: f64::INFINITY,
            ..LawParams::default()
        })
        .unwrap();
        let (peer, _) = crosscheck::lammps_periodic(
            &sp,
            law.as_ref(),
            crosscheck::peer_cells(&sp),
            crosscheck::PERIODIC_STRAIN,
            &rubberdem::peers::lammps_central().expect("checked above"),
            rubberdem::law::PeerModel::LammpsHarmonic,
            Duration::from_secs(600),
        )
        .unwrap();
        let ours = rubberdem::experiment::periodic::run(&sp, law.as_ref(), 2);
        match mode {
            Some(m) => {
                let z = peer.zero_mode.as_deref().unwrap_or("");
                assert!(z.contains(m), "{packing}: {peer:?}");
                assert!(ours.unwrap_err().to_string().contains("unstable lattice"));
            }
            None => {
                let o = ours.unwrap();
                assert!(peer.zero_mode.is_none(), "{packing}: {peer:?}");
                assert!((peer.young_modulus_pa / o.young_modulus_pa - 1.0).abs() < 0.01);
                assert!((peer.poisson_ratio / o.poisson_ratio - 1.0).abs() < 0.01);
            }
        }
    }
}

/// LAMMPS 22Jul2025's multibody volume term (bpm/spring `volume/factor`)
/// against our `volume_factor_bond` with ks = 0, on the stable central
/// lattices, with a_v lowering the deviatoric stiffness (ν up) — and the
/// surface effects of the gripped cube included (the stars of surface
/// particles are incomplete in both codes alike).
#[test]
fn lammps_volume_factor_matches_volume_factor_bond() {
    require_peers();
    for packing in [Packing::Fcc, Packing::Hcp] {
        for (av_over_kn_l0, strain) in [(-0.5, 1e-3), (-0.5, -1e-3), (0.5, 1e-3)] {
            let mut e = experiment(packing, f64::INFINITY, strain);
            e.law.name = "volume_factor_bond".into();
            let l = law::build(&e.law).unwrap();
            let kn = l
                .physics(e.specimen.grown_radius(), 2.0 * e.specimen.radius_m)
                .kn;
            e.law.parameters.insert(
                "volume_factor_n".into(),
                av_over_kn_l0 * kn * 2.0 * e.specimen.radius_m,
            );
            let t = crosscheck::run(&e, 0.01, Duration::from_secs(600)).unwrap();
            // The gripped cube and the periodic cell, both in LAMMPS.
            let rows: Vec<_> = t
                .rows
                .iter()
                .filter(|r| r.code.contains("volume/factor"))
                .collect();
            assert_eq!(rows.len(), 2, "{:#?}", t.rows);
            for row in &rows {
                assert!(
                    row.passed,
                    "{packing} a_v/(kn L0) {av_over_kn_l0} strain {strain}: {row:?}"
                );
            }
            let row = rows
                .iter()
                .find(|r| !r.code.contains("periodic"))
                .expect("the gripped row");
            // The term is really on: ν differs from the plain central lattice's.
            let plain = rubberdem::experiment::periodic::run(
                &e.specimen,
                law::build(&LawParams {
                    kn_over_ks: f64::INFINITY,
                    ..LawParams::default()
                })
                .unwrap()
                .as_ref(),
                2,
            )
            .unwrap();
            assert!((row.poisson_ratio.unwrap() - plain.poisson_ratio).abs() > 0.02);
        }
    }
}
