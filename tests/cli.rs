//! The command line: the main job's output, and the bad-input table (each
//! case exits 2, names the field and its allowed range, and leaves no file).

use std::path::Path;
use std::process::Command;

fn rubberdem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn bad_input_is_refused_with_the_field_named_and_nothing_written() {
    let cases: &[(&str, &str)] = &[
        ("[specimen]\nradius_m = -1e-4\n", "specimen.radius_m"),
        ("[specimen]\nradius_m = 0.0\n", "specimen.radius_m"),
        ("[law]\nestar_pa = 0.0\n", "law.estar_pa"),
        ("[law]\nkn_over_ks = -2.0\n", "law.kn_over_ks"),
        ("[law]\nkn_over_ks = nan\n", "law.kn_over_ks"),
        ("[specimen]\noverlap = 0.3\n", "specimen.overlap"),
        ("[specimen]\noverlap = -0.01\n", "specimen.overlap"),
        ("[specimen]\nlength_m = 0.001\n", "specimen.length_m"),
        ("[specimen]\nwidth_m = 0.001\n", "specimen.width_m"),
        ("[test]\nstrain = 1.5\n", "test.strain"),
        ("[test]\nstrain = -0.6\n", "test.strain"),
        ("[specimen]\npacking = \"xyz\"\n", "packing"),
        ("[specimen]\nradius = 3e-4\n", "radius"),
        ("[law]\nname = \"hertz\"\n", "law.name"),
        (
            "[law]\nparameters = { alpha = 1.0 }\n",
            "law.parameters.alpha",
        ),
        ("[solver]\ntolerance = 2.0\n", "solver.tolerance"),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (k, (toml, field)) in cases.iter().enumerate() {
        let input = dir.path().join(format!("case{k}.toml"));
        std::fs::write(&input, toml).unwrap();
        let json = dir.path().join(format!("case{k}.json"));
        let csv = dir.path().join(format!("case{k}.csv"));
        let out = rubberdem(&[
            "run",
            input.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {toml:?}: {err}");
        assert!(
            err.contains(field),
            "case {toml:?} should name {field}: {err}"
        );
        assert!(
            !json.exists() && !csv.exists(),
            "case {toml:?} left an output file"
        );
    }
    // Every range error states the allowed range.
    std::fs::write(dir.path().join("r.toml"), "[specimen]\noverlap = 0.5\n").unwrap();
    let out = rubberdem(&["run", dir.path().join("r.toml").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("0.5") && err.contains("allowed: [0, 0.3)"),
        "{err}"
    );
    // A missing file.
    let out = rubberdem(&["run", "/nonexistent/experiment.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/experiment.toml"));
    // Periodic command flags.
    let out = rubberdem(&["periodic", "--packing", "xyz"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--packing"));
    let out = rubberdem(&["periodic", "--radius-m=-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("specimen.radius_m"));
    // The engine flags: a bad engine, ranks without LAMMPS, and what the
    // LAMMPS engine cannot do, each refused before any work.
    for (args, field) in [
        (vec!["run", "--engine", "pfc"], "--engine"),
        (vec!["run", "--ranks", "4"], "--ranks"),
        (vec!["run", "--engine", "lammps", "--ranks", "0"], "--ranks"),
        (
            vec!["run", "--engine", "lammps", "--solver", "explicit"],
            "--solver",
        ),
        (
            vec!["run", "--engine", "lammps", "--launcher", " "],
            "--launcher",
        ),
    ] {
        let out = rubberdem(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err}");
    }
    // Only the remaining files of the table exist: no stray temporaries.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| !n.ends_with(".toml"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn unstable_lattice_is_reported_not_computed() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("out.json");
    let out = rubberdem(&[
        "periodic",
        "--packing",
        "bcc",
        "--kn-over-ks",
        "inf",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unstable lattice") && err.contains("C11 = C12"),
        "{err}"
    );
    assert!(!json.exists());
    assert!(String::from_utf8_lossy(&out.stdout).is_empty());
}

#[test]
fn periodic_command_writes_the_exact_bcc_values() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bcc.json");
    let out = rubberdem(&[
        "periodic",
        "--packing",
        "bcc",
        "--kn-over-ks",
        "4.5",
        "--estar-pa",
        "20e6",
        "--radius-m",
        "3e-4",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let nu = v["poisson_ratio"].as_f64().unwrap();
    let e = v["young_modulus_pa"].as_f64().unwrap();
    // ν = (kn − ks)/(2kn + ks) = 0.35 and E = 6 kn ks/(a(2kn + ks)) ≈ 8.162 MPa.
    assert!((nu - 0.35).abs() < 1e-12);
    assert!((e - 8.1621e6).abs() < 1e2, "{e}");
    for key in [
        "poisson_ratio_y",
        "poisson_ratio_z",
        "particles",
        "bonds",
        "coordination",
        "specimen",
        "law",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
}

#[test]
fn run_writes_summary_and_load_path_for_a_small_specimen() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("small.toml");
    std::fs::write(&input, "[specimen]\nlength_m = 4e-3\nwidth_m = 4e-3\n[test]\nmeasurement_sphere_diameter_m = 2.4e-3\nunload = true\n").unwrap();
    let (json, csv) = (dir.path().join("s.json"), dir.path().join("s.csv"));
    let out = rubberdem(&[
        "run",
        input.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in [
        "young_modulus_pa",
        "poisson_ratio",
        "poisson_ratio_y",
        "poisson_ratio_z",
        "particles",
        "bonds",
        "coordination",
        "inputs",
        "conventions",
        "periodic",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    assert_eq!(v["inputs"]["specimen"]["length_m"].as_f64(), Some(4e-3));
    // Periodic block: the exact values.
    assert!((v["periodic"]["poisson_ratio"].as_f64().unwrap() - 0.35).abs() < 1e-12);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 1 + 4, "header + 2 loading + 2 unloading steps");
    assert!(rows[0].starts_with("step,unloading,strain,stress_sphere_pa"));
    assert!(Path::new(&json).exists());
}

#[test]
fn vtk_series_has_every_particle_and_bond() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("small.toml");
    std::fs::write(&input, "[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nmeasurement_sphere_diameter_m = 2e-3\nunload = true\n").unwrap();
    let vtk = dir.path().join("vtk");
    let json = dir.path().join("s.json");
    let out = rubberdem(&[
        "run",
        input.to_str().unwrap(),
        "--vtk",
        vtk.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let (n, b) = (
        v["particles"].as_u64().unwrap() as usize,
        v["bonds"].as_u64().unwrap() as usize,
    );
    let pvd = std::fs::read_to_string(vtk.join("steps.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4);
    let first = std::fs::read_to_string(vtk.join("step_0001.vtp")).unwrap();
    assert!(first.contains(&format!("NumberOfPoints=\"{n}\" NumberOfLines=\"{b}\"")));
    let conn = first
        .split("Name=\"connectivity\" format=\"ascii\">")
        .nth(1)
        .unwrap()
        .split("</DataArray>")
        .next()
        .unwrap();
    assert_eq!(conn.split_whitespace().count(), 2 * b);
    let pos = first
        .split("Name=\"position\" NumberOfComponents=\"3\" format=\"ascii\">")
        .nth(1)
        .unwrap()
        .split("</DataArray>")
        .next()
        .unwrap();
    assert_eq!(pos.split_whitespace().count(), 3 * n);
    // The unloaded last frame has zero displacement (a conservation check of
    // the writer's input, not of the writer).
    let last = std::fs::read_to_string(vtk.join("step_0004.vtp")).unwrap();
    let disp = last
        .split("Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">")
        .nth(1)
        .unwrap()
        .split("</DataArray>")
        .next()
        .unwrap();
    assert!(disp
        .split_whitespace()
        .all(|t| t.parse::<f64>().unwrap().abs() < 1e-12));
}

#[test]
fn validate_law_lists_runs_and_reports_json() {
    let out = rubberdem(&["validate-law", "--list"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("linear_contact"));
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("v.json");
    let out = rubberdem(&[
        "validate-law",
        "linear_contact",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["law"], "linear_contact");
    assert_eq!(v["passed"], true);
    let checks = v["checks"].as_array().unwrap();
    for name in [
        "balance",
        "objectivity",
        "energy_loop",
        "energy_gradient",
        "tangent",
        "patch",
        "dynamics_periods",
        "dynamics_energy",
        "solver_agreement",
    ] {
        let c = checks
            .iter()
            .find(|c| c["name"] == name)
            .unwrap_or_else(|| panic!("missing {name}"));
        assert!(c["value"].is_number() && c["tolerance"].is_number() && c["passed"] == true);
    }
    let out = rubberdem(&["validate-law", "no_such_law"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("law.name"));
}

#[test]
fn calibrate_prints_a_law_section_that_gives_the_target() {
    let out = rubberdem(&["calibrate", "--packing", "fcc", "--poisson-ratio", "0.495"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // The printed section is an experiment file's [law]: load it and run
    // the lattice's closed form (independent of the calibration's cell).
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("cal.toml");
    std::fs::write(&f, format!("[specimen]\npacking = \"fcc\"\n{text}")).unwrap();
    let exp = rubberdem::io::Experiment::load(&f).unwrap();
    let law = rubberdem::law::build(&exp.law).unwrap();
    let (c, _) =
        rubberdem::physics::LatticeBond::of(law.as_ref(), &exp.specimen).lattice(&exp.specimen);
    let u = c.uniaxial_x().unwrap();
    assert!(
        (u.young_modulus_pa / 20e6 - 1.0).abs() < 1e-6,
        "{}",
        u.young_modulus_pa
    );
    assert!(
        (u.poisson_ratio_1 - 0.495).abs() < 1e-6,
        "{}",
        u.poisson_ratio_1
    );
    // The volume-factor form's a_v [N] is calibrated for a radius: used on
    // spheres of that radius it gives the target too.
    let out = rubberdem(&["calibrate", "--form", "volume-factor", "--radius-m", "5e-4"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    std::fs::write(&f, format!("[specimen]\nradius_m = 5e-4\n{text}")).unwrap();
    let exp = rubberdem::io::Experiment::load(&f).unwrap();
    assert_eq!(exp.law.name, "volume_factor_bond");
    let law = rubberdem::law::build(&exp.law).unwrap();
    let (c, _) =
        rubberdem::physics::LatticeBond::of(law.as_ref(), &exp.specimen).lattice(&exp.specimen);
    let u = c.uniaxial_x().unwrap();
    assert!(
        (u.young_modulus_pa / 20e6 - 1.0).abs() < 1e-6,
        "{}",
        u.young_modulus_pa
    );
    assert!(
        (u.poisson_ratio_1 - 0.49).abs() < 1e-6,
        "{}",
        u.poisson_ratio_1
    );
    // ν = 0.5 is refused, naming the field and the range, nothing written.
    let json = dir.path().join("out.json");
    let bad = rubberdem(&[
        "calibrate",
        "--poisson-ratio",
        "0.5",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("target.poisson_ratio") && err.contains("[0, 0.5)"),
        "{err}"
    );
    assert!(!json.exists());
}
