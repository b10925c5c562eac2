//! Reliability, as a new user meets it: a table of bad and edge inputs
//! across every command. Each case asserts its exit code, that the message
//! names the field (or the file and row), and that the case's working
//! folder holds nothing afterwards but what the case put there: no output,
//! no temporary file. The classes: non-finite results, tiny strains,
//! meaningless data, overflow and underflow, outputs that cannot all be
//! written, unbounded work, memory, exit codes and flags.

use std::path::{Path, PathBuf};
use std::process::Command;

/// One case: files to create (name, bytes), the arguments (`{d}` is the
/// case's folder), the exit code and the words the message must contain.
struct Case {
    files: &'static [(&'static str, &'static [u8])],
    args: &'static [&'static str],
    code: i32,
    names: &'static [&'static str],
}

const fn case(
    files: &'static [(&'static str, &'static [u8])],
    args: &'static [&'static str],
    code: i32,
    names: &'static [&'static str],
) -> Case {
    Case {
        files,
        args,
        code,
        names,
    }
}

const GOOD_CSV: &[u8] = b"strain,stress_pa\n0.001,8000\n0.002,16100\n0.003,24000\n0.004,32200\n0.005,40000\n0.006,48100\n";

/// Rows of a ramp to 5 % strain in a fixed shuffled order (a permutation
/// by a multiplier coprime to the row count): no load path.
fn shuffled() -> &'static [u8] {
    let n = 61;
    let mut text = String::from("strain,stress_pa\n");
    for k in 0..n {
        let i = (k * 23) % n;
        let e = 0.05 * i as f64 / (n - 1) as f64;
        text += &format!("{e},{}\n", 3e6 * e);
    }
    Box::leak(text.into_bytes().into_boxed_slice())
}

fn toml(body: &'static str) -> &'static [(&'static str, &'static [u8])] {
    // Leaked once per case: the table is built once per test run.
    Box::leak(Box::new([("e.toml", body.as_bytes())]))
}

fn cases() -> Vec<Case> {
    let run = &[
        "run",
        "{d}/e.toml",
        "--json",
        "{d}/out.json",
        "--csv",
        "{d}/out.csv",
    ][..];
    let mut v = vec![
        // Overflow, underflow, denormals: physical ranges, named.
        case(toml("[law]\nestar_pa = 1.7e308\n"), run, 2, &["law.estar_pa", "1e12"]),
        case(toml("[law]\nestar_pa = 1e-300\n"), run, 2, &["law.estar_pa"]),
        case(toml("[law]\nestar_pa = inf\n"), run, 2, &["law.estar_pa"]),
        case(toml("[law]\nkn_over_ks = 1e-320\n"), run, 2, &["law.kn_over_ks", "1e-2"]),
        case(toml("[law]\nkn_over_ks = 1e300\n"), run, 2, &["law.kn_over_ks"]),
        case(toml("[law]\nfriction = 1e300\n"), run, 2, &["law.friction"]),
        case(toml("[specimen]\nradius_m = 1e300\nlength_m = 1e301\nwidth_m = 1e301\n"), run, 2, &["specimen.radius_m", "1e0"]),
        case(toml("[specimen]\nradius_m = 1e-300\nlength_m = 1e-299\nwidth_m = 1e-299\n"), run, 2, &["specimen.radius_m"]),
        case(toml("[specimen]\nradius_m = 1e-7\nlength_m = 4e-6\nwidth_m = 4e-6\n"), run, 2, &["specimen.radius_m"]),
        case(toml("[specimen]\ndensity_kg_m3 = 1e300\n"), run, 2, &["specimen.density_kg_m3"]),
        case(toml("[specimen]\ndensity_kg_m3 = 0.0\n"), run, 2, &["specimen.density_kg_m3"]),
        case(toml("[specimen]\nlength_m = inf\n"), run, 2, &["specimen.length_m"]),
        case(toml("[specimen]\nbond_tolerance = 0.5\n"), run, 2, &["specimen.bond_tolerance"]),
        case(toml("[law]\nname = \"volumetric_bond\"\nparameters = { bulk_modulus_pa = 1e300 }\n"), run, 2, &["law.parameters.bulk_modulus_pa"]),
        case(toml("[law]\nname = \"cubic_normal\"\nparameters = { alpha = 1e-320 }\n"), run, 2, &["law.parameters.alpha"]),
        case(toml("[law]\nname = \"maxwell_bond\"\nparameters = { relaxation_time_s = 1e-310 }\n"), run, 2, &["law.parameters.relaxation_time_s"]),
        case(toml("[law]\nname = \"mullins_bond\"\nparameters = { damage = 1.0 }\n"), run, 2, &["law.parameters.damage"]),
        case(toml("[law]\nname = \"plastic_bond\"\nparameters = { hardening = -1.0 }\n"), run, 2, &["law.parameters.hardening"]),
        // Tiny and huge strains.
        case(toml("[test]\nstrain = 1e-12\n"), run, 2, &["test.strain", "1e-9"]),
        case(toml("[test]\nstrain = 1e-20\n"), run, 2, &["test.strain"]),
        case(toml("[test]\nstrain = 1e-300\n"), run, 2, &["test.strain"]),
        case(toml("[test]\nstrain = 0.0\n"), run, 2, &["test.strain"]),
        case(toml("[test]\nstrain = -0.5\n"), run, 2, &["test.strain"]),
        case(toml("[test]\nstrain = nan\n"), run, 2, &["test.strain"]),
        case(toml("[test]\nsteps = 0\n"), run, 2, &["test.steps"]),
        case(toml("[test]\nmeasurement_sphere_diameter_m = 0.0\n"), run, 2, &["test.measurement_sphere_diameter_m"]),
        case(toml("[test]\nstrain_rate_per_s = 1e300\n"), run, 2, &["test.strain_rate_per_s"]),
        case(toml("[test]\nbreakpoints = [0.02]\n"), run, 2, &["test.breakpoints[0]"]),
        // Solver fields.
        case(toml("[solver]\ntolerance = 0.0\n"), run, 2, &["solver.tolerance"]),
        case(toml("[solver]\nmax_iterations = 0\n"), run, 2, &["solver.max_iterations"]),
        case(toml("[solver]\nfloppy_shift = 1.0\n"), run, 2, &["solver.floppy_shift"]),
        case(toml("[solver]\nmethod = \"implicit\"\n"), run, 2, &["method"]),
        case(toml("[solver.dynamics]\nmax_steps = 0\n"), run, 2, &["solver.dynamics.max_steps"]),
        case(toml("[solver.dynamics]\nsafety_factor = 1.5\n"), run, 2, &["solver.dynamics.safety_factor"]),
        case(toml("[solver.dynamics]\ntime_step_s = -1.0\n"), run, 2, &["solver.dynamics.time_step_s"]),
        case(toml("[solver.dynamics]\ntolerance = 1e-300\n"), run, 2, &["solver.dynamics.tolerance"]),
        case(toml("[solver.dynamics]\nbond_damping = 1.0\n"), run, 2, &["solver.dynamics.bond_damping"]),
        case(toml("[solver.dynamics]\ndensity_scaling = 0.5\n"), run, 2, &["solver.dynamics.density_scaling"]),
        case(toml("[solver.dynamics]\ngrip_velocity_m_per_s = 0.0\n"), run, 2, &["solver.dynamics.grip_velocity_m_per_s"]),
        case(toml("[solver.dynamics]\ndamping = \"fluid\"\n"), run, 2, &["damping"]),
        // Memory: refused before anything is built, never an abort.
        case(toml("[specimen]\nlength_m = 0.3\nwidth_m = 0.3\n"), run, 2, &["particles", "GiB", "available"]),
        case(toml("[specimen]\nlength_m = 0.3\nwidth_m = 0.3\n[solver]\nmethod = \"explicit\"\n"), run, 2, &["particles", "GiB"]),
        // Outputs that cannot all be written: checked before the work.
        case(toml(""), &["run", "{d}/e.toml", "--json", "{d}/out.json", "--csv", "/proc/none/o.csv"], 2, &["--csv", "/proc/none"]),
        case(toml(""), &["run", "{d}/e.toml", "--json", "{d}/out.json", "--vtk", "/proc/none"], 2, &["--vtk"]),
        case(toml(""), &["run", "{d}/e.toml", "--json", "{d}"], 2, &["--json", "folder"]),
        case(toml(""), &["run", "{d}/e.toml", "--json", "{d}/o.json", "--csv", "{d}/o.json"], 2, &["--csv"]),
        case(toml("[output]\ncsv = \"/proc/none/o.csv\"\n"), &["run", "{d}/e.toml", "--json", "{d}/out.json"], 2, &["output.csv"]),
        case(toml(""), &["generate", "{d}/e.toml", "--lammps-dir", "{d}/l", "--yade-dir", "/proc/none"], 2, &["--yade-dir"]),
        case(toml(""), &["generate", "{d}/e.toml", "--lammps-dir", "{d}/e.toml", "--yade-dir", "{d}/y"], 2, &["--lammps-dir", "file"]),
        case(&[("data.csv", GOOD_CSV)], &["diagnose", "{d}/data.csv", "--json", "{d}/out.json", "--report", "/proc/none"], 2, &["--report"]),
        case(&[("x.txt", b"x")], &["report", "--no-peers", "--out", "{d}/x.txt"], 2, &["--out", "file"]),
        case(&[], &["periodic", "--json", "/proc/none/p.json"], 2, &["--json"]),
        case(&[], &["calibrate", "--json", "/proc/none/c.json"], 2, &["--json"]),
        case(&[], &["validate-law", "linear_contact", "--json", "/proc/none/v.json"], 2, &["--json"]),
        case(toml(""), &["crosscheck", "{d}/e.toml", "--json", "/proc/none/c.json"], 2, &["--json"]),
        // Flags: ranges named, negative numbers parsed for the range check.
        case(&[], &["bench", "--cells", "0", "--single"], 2, &["--cells", "2 to 200"]),
        case(&[], &["bench", "--cells", "14,500"], 2, &["--cells"]),
        case(&[], &["bench", "--cells", "6", "--dynamics-steps", "0"], 2, &["--dynamics-steps"]),
        case(&[], &["periodic", "--estar-pa", "-20e6"], 2, &["--estar-pa", "1e3"]),
        case(&[], &["periodic", "--estar-pa", "1.7e308"], 2, &["--estar-pa"]),
        case(&[], &["periodic", "--kn-over-ks", "-1"], 2, &["--kn-over-ks"]),
        case(&[], &["periodic", "--radius-m", "1e300"], 2, &["--radius-m"]),
        case(&[], &["periodic", "--overlap", "0.5"], 2, &["--overlap"]),
        case(&[], &["periodic", "--packing", "bct"], 2, &["--packing"]),
        case(&[], &["periodic", "--cells", "6000"], 2, &["--cells", "1..=8"]),
        case(&[], &["calibrate", "--poisson-ratio", "0.5"], 2, &["poisson"]),
        case(&[], &["calibrate", "--young-modulus-pa", "-5"], 2, &["--young-modulus-pa"]),
        case(&[], &["calibrate", "--radius-m", "1e-300"], 2, &["--radius-m"]),
        case(&[], &["calibrate", "--form", "spring"], 2, &["--form"]),
        case(toml(""), &["crosscheck", "{d}/e.toml", "--tolerance", "-0.01"], 2, &["--tolerance"]),
        case(toml(""), &["crosscheck", "{d}/e.toml", "--timeout-s", "0"], 2, &["--timeout-s"]),
        case(toml("[test]\ngrips = \"sliding\"\n"), &["crosscheck", "{d}/e.toml"], 2, &["test.grips"]),
        case(toml(""), &["run", "{d}/e.toml", "--solver", "implicit"], 2, &["--solver"]),
        case(&[], &["validate-law", "hertz"], 2, &["hertz"]),
        case(&[], &["validate-law"], 2, &["NAME"]),
        case(&[], &["run", "{d}/missing.toml"], 2, &["missing.toml"]),
        case(&[], &["run", "{d}"], 2, &["cannot read"]),
        case(toml("[specimen\n"), run, 2, &["e.toml"]),
        case(toml("[specimen]\nradius = 3e-4\n"), run, 2, &["radius"]),
        // Diagnose: file faults are input faults (exit 2, file and row).
        case(&[], &["diagnose", "{d}/missing.csv"], 2, &["missing.csv"]),
        case(&[], &["diagnose", "{d}"], 2, &["folder"]),
        case(&[("d.csv", b"# r\xe9sum\xe9\nstrain,stress_pa\n0.001,1\n")], &["diagnose", "{d}/d.csv"], 2, &["d.csv", "row 1", "UTF-8"]),
        case(&[("d.csv", b"strain,stress_pa\n0.001,1e3\n0.002,x\n")], &["diagnose", "{d}/d.csv"], 2, &["row 3", "stress_pa"]),
        case(&[("d.csv", b"strain,force\n0.001,1\n")], &["diagnose", "{d}/d.csv"], 2, &["header"]),
        case(&[("d.csv", b"strain,stress_pa\n0,0\n0,1e3\n0,2e3\n0,3e3\n0,4e3\n0,5e3\n")], &["diagnose", "{d}/d.csv"], 2, &["column strain", "strain range"]),
        case(&[("d.csv", b"strain,stress_pa\n1e-300,1\n2e-300,2\n3e-300,3\n4e-300,4\n5e-300,5\n")], &["diagnose", "{d}/d.csv"], 2, &["strain range"]),
        case(&[("d.csv", b"strain,stress_pa\n0.001,1e300\n0.002,2e300\n0.003,3e300\n0.004,4e300\n0.005,5e300\n")], &["diagnose", "{d}/d.csv"], 2, &["row 2", "stress_pa", "1e10"]),
        case(&[("d.csv", b"strain,stress_pa\n0.001,0\n0.002,0\n0.003,0\n0.004,0\n0.005,0\n")], &["diagnose", "{d}/d.csv"], 2, &["stress signal"]),
        case(&[("d.csv", b"strain,stress_pa\n0.001,-1e4\n0.002,-2e4\n0.003,-3e4\n0.004,-4e4\n0.005,-5e4\n")], &["diagnose", "{d}/d.csv"], 2, &["stress_pa", "falls"]),
        case(&[("d.csv", b"strain,stress_pa\n0.001,1e4\n0.002,2e4\n")], &["diagnose", "{d}/d.csv"], 2, &["rows", "5"]),
        case(&[("d.csv", b"strain,stress_pa\n1.5,1e4\n0.002,2e4\n")], &["diagnose", "{d}/d.csv"], 2, &["row 2", "strain"]),
        case(&[("d.csv", b"strain,stress_pa,strain_rate_per_s\n0.001,1e4,-1\n")], &["diagnose", "{d}/d.csv"], 2, &["strain_rate_per_s"]),
    ];
    // Outputs that would destroy what is there (issue 43): an output that
    // is an input, a file and a folder target that meet.
    v.extend([
        case(toml(""), &["run", "{d}/e.toml", "--json", "{d}/e.toml"], 2, &["--json", "experiment file"]),
        case(toml(""), &["run", "{d}/e.toml", "--csv", "{d}/./e.toml"], 2, &["--csv", "experiment file"]),
        case(&[("data.csv", GOOD_CSV)], &["diagnose", "{d}/data.csv", "--json", "{d}/data.csv"], 2, &["--json", "data file"]),
        case(&[("index.html", GOOD_CSV)], &["diagnose", "{d}/index.html", "--report", "{d}"], 2, &["--report", "data file"]),
        case(&[("data.csv", GOOD_CSV)], &["diagnose", "{d}/data.csv", "--json", "{d}/x", "--report", "{d}/x"], 2, &["--report", "--json"]),
        // Bounded work and the flags that set it.
        case(toml(""), &["run", "{d}/e.toml", "--threads", "100000000"], 2, &["--threads", "all cores"]),
        case(&[], &["report", "--no-peers", "--out", "{d}/r", "--threads", "100000"], 2, &["--threads"]),
        case(toml(""), &["run", "{d}/e.toml", "--timeout-s", "10"], 2, &["--timeout-s", "--engine lammps"]),
        case(toml(""), &["run", "{d}/e.toml", "--engine", "lammps", "--timeout-s", "0"], 2, &["--timeout-s", "86400"]),
        // Messages: negative numbers parse, the ranges are --help's.
        case(&[], &["periodic", "--radius-m", "-3e-4"], 2, &["--radius-m", "1e-6 to 1e0"]),
        case(&[], &["periodic", "--radius-m=-3e-4"], 2, &["--radius-m", "1e-6 to 1e0"]),
        case(&[], &["calibrate", "--radius-m", "-3e-4"], 2, &["--radius-m", "1e-6"]),
        case(toml(""), &["crosscheck", "{d}/e.toml", "--tolerance", "-1e-2"], 2, &["--tolerance"]),
        case(toml("[specimen]\nradius_m = 1e-6\nlength_m = 0.2\n"), run, 2, &["specimen.length_m", "1e5 radii"]),
        case(&[], &["calibrate", "--poisson-ratio", "0.4999999"], 2, &["--poisson-ratio", "0.49999"]),
        case(toml("[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nmeasurement_sphere_diameter_m = 10e-3\n"), run, 2, &["test.measurement_sphere_diameter_m", "smaller side"]),
        case(&[("d.csv", GOOD_CSV), ("e.toml", b"[law]\nkn_over_ks = inf\n")], &["diagnose", "{d}/d.csv", "--experiment", "{d}/e.toml"], 2, &["unstable lattice"]),
        case(&[("d.csv", GOOD_CSV), ("e.toml", b"[specimen]\npacking = \"fcc\"\n[law]\nkn_over_ks = inf\n")], &["diagnose", "{d}/d.csv", "--experiment", "{d}/e.toml"], 2, &["law.kn_over_ks", "finite"]),
        case(&[], &["diagnose", "{d}/missing.csv"], 2, &["data file"]),
        case(&[("d.csv", GOOD_CSV)], &["diagnose", "{d}/d.csv", "--columns", "colour=Farbe"], 2, &["--columns", "colour"]),
        case(&[("d.csv", b"Dehnung,Spannung\n0.001,3000\n")], &["diagnose", "{d}/d.csv"], 2, &["--columns", "Dehnung"]),
        // Unstable lattices: the same verdict from both solvers.
        case(toml("[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nstrain = 0.1\nsteps = 1\nmeasurement_sphere_diameter_m = 2e-3\n"), run, 2, &["unstable lattice"]),
        case(toml("[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nstrain = 0.1\nsteps = 1\nmeasurement_sphere_diameter_m = 2e-3\n[solver]\nmethod = \"explicit\"\n"), run, 2, &["unstable lattice"]),
        case(toml("[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nstrain = 0.5\nsteps = 1\nmeasurement_sphere_diameter_m = 2e-3\n[solver]\nmethod = \"explicit\"\n"), run, 2, &["unstable lattice"]),
        // Measured data as test machines write them: refused where the
        // numbers cannot be what the header says, or the rows no load path.
        case(&[("d.csv", b"strain,stress_pa\n0.001,0.003\n0.002,0.006\n0.003,0.009\n0.004,0.012\n0.005,0.015\n")], &["diagnose", "{d}/d.csv"], 2, &["stress_pa", "MPa", "1e3"]),
        case(&[("d.csv", b"strain,stress_pa,Stress [MPa]\n0.001,3000\n")], &["diagnose", "{d}/d.csv"], 2, &["two name it", "Stress [MPa]"]),
        case(&[("d.csv", b"strain,stress [bar]\n0.001,3000\n")], &["diagnose", "{d}/d.csv"], 2, &["unit", "bar", "MPa"]),
        case(&[("d.csv", b"strain,stress_pa\n0.005,15000\n0.004,12000\n0.003,9000\n0.002,6000\n0.001,3000\n0,0\n")], &["diagnose", "{d}/d.csv"], 2, &["row 2", "reverse"]),
        case(&[("d.csv", b"strain,stress_pa\n0,0\n0.001,3000\n0.002,6000\n0.003,9000\n0.004,12000\n0.005,15000\n0.006,18000\n0.007,21000\n0.008,24000\n0,0\n0.001,3000\n0.002,6000\n0.003,9000\n0.004,12000\n0.005,15000\n0.006,18000\n0.007,21000\n0.008,24000\n")], &["diagnose", "{d}/d.csv"], 2, &["row 11", "pasted"]),
        case(Box::leak(Box::new([("d.csv", shuffled())])), &["diagnose", "{d}/d.csv"], 2, &["reverses", "shuffled"]),
        case(&[("d.csv", b"strain [%],stress [MPa]\n0,0\n50,1\n150,3\n")], &["diagnose", "{d}/d.csv"], 2, &["row 4", "strain"]),
    ]);
    // The bad-unit classes of every experiment-taking command.
    for cmd in ["generate", "crosscheck"] {
        v.push(case(
            toml("[law]\nestar_pa = -1.0\n"),
            Box::leak(Box::new([cmd, "{d}/e.toml"])),
            2,
            &["law.estar_pa"],
        ));
    }
    v.push(case(
        Box::leak(Box::new([
            ("e.toml", b"[law]\nestar_pa = 1e300\n" as &[u8]),
            ("data.csv", GOOD_CSV),
        ])),
        &["diagnose", "{d}/data.csv", "--experiment", "{d}/e.toml"],
        2,
        &["law.estar_pa"],
    ));
    v.push(case(
        toml("[law]\nname = \"cubic_normal\"\n"),
        &[
            "validate-law",
            "linear_contact",
            "--experiment",
            "{d}/e.toml",
        ],
        2,
        &["law.name"],
    ));
    v
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.push(p.clone());
            out.extend(files_in(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn bad_and_edge_inputs_across_every_command() {
    let table = cases();
    assert!(table.len() >= 60, "{} cases", table.len());
    let root = tempfile::tempdir().unwrap();
    for (k, c) in table.iter().enumerate() {
        let d = root.path().join(format!("case{k}"));
        std::fs::create_dir(&d).unwrap();
        for (name, bytes) in c.files {
            std::fs::write(d.join(name), bytes).unwrap();
        }
        let before = files_in(&d);
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{d}", d.to_str().unwrap()))
            .collect();
        let out = Command::new(env!("CARGO_BIN_EXE_rubberdem"))
            .args(&args)
            // The peers are not what these cases test: none is found.
            .env("RUBBERDEM_VENV", d.join("no-venv"))
            .env("PATH", "/usr/bin/nonexistent")
            .output()
            .expect("binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        let text = format!("{err}{}", String::from_utf8_lossy(&out.stdout));
        assert_eq!(out.status.code(), Some(c.code), "case {k} {args:?}: {text}");
        for n in c.names {
            assert!(
                text.contains(n),
                "case {k} {args:?} should name `{n}`: {text}"
            );
        }
        assert!(!err.contains("panicked"), "case {k} {args:?}: {err}");
        let after = files_in(&d);
        assert_eq!(before, after, "case {k} {args:?} left files: {text}");
    }
}

fn run_json(
    dir: &Path,
    name: &str,
    body: &str,
    extra: &[&str],
) -> (i32, String, serde_json::Value) {
    let input = dir.join(format!("{name}.toml"));
    std::fs::write(&input, body).unwrap();
    let json = dir.join(format!("{name}.json"));
    let out = Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args([
            "run",
            input.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .expect("binary runs");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    let v = std::fs::read_to_string(&json)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(serde_json::Value::Null);
    (out.status.code().unwrap_or(-1), text, v)
}

/// The explicit run with bond dashpots that printed E = NaN and exited 0:
/// the critical time step now accounts for the dashpots, and the result is
/// finite and equals the static solver's (the same equilibrium).
#[test]
fn bond_dashpots_give_the_static_equilibrium_not_nan() {
    let dir = tempfile::tempdir().unwrap();
    let body = "[specimen]\npacking = \"fcc\"\nlength_m = 3.5e-3\nwidth_m = 3e-3\n[test]\nsteps = 1\nstrain = 0.005\nmeasurement_sphere_diameter_m = 2e-3\n[solver.dynamics]\ndamping = \"bond\"\ngrip_velocity_m_per_s = 0.05\ndensity_scaling = 100\n";
    let (code, text, ex) = run_json(dir.path(), "explicit", body, &["--solver", "explicit"]);
    assert_eq!(code, 0, "{text}");
    assert!(!text.contains("NaN") && !text.contains("= inf"), "{text}");
    let (code, text, st) = run_json(dir.path(), "static", body, &["--solver", "static"]);
    assert_eq!(code, 0, "{text}");
    for key in ["young_modulus_pa", "poisson_ratio"] {
        let (a, b) = (ex[key].as_f64().unwrap(), st[key].as_f64().unwrap());
        assert!(
            ((a - b) / b).abs() < 5e-3,
            "{key}: explicit {a}, static {b}"
        );
    }
}

/// Small-strain tests converge (the round-off floor of the ratio) and give
/// the linear modulus: E is linear in the strain near 0 (the geometric
/// nonlinearity), so E at 1e-9 must lie on the line through E at 1e-3 and
/// 1e-5, to far better than the 1e-5 the nonlinearity moves it; round-off
/// at 1e-9 (~ε_mach/1e-9 = 2e-7) would show.
#[test]
fn tiny_strains_converge_to_the_linear_modulus() {
    let dir = tempfile::tempdir().unwrap();
    let mut e = Vec::new();
    for s in ["1e-3", "1e-5", "1e-9"] {
        let body = format!("[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nstrain = {s}\nsteps = 1\nmeasurement_sphere_diameter_m = 2e-3\n");
        let (code, text, v) = run_json(dir.path(), &format!("s{s}"), &body, &[]);
        assert_eq!(code, 0, "strain {s}: {text}");
        e.push(v["young_modulus_pa"].as_f64().expect("finite E"));
    }
    let slope = (e[0] - e[1]) / (1e-3 - 1e-5);
    let line = e[1] - slope * (1e-5 - 1e-9);
    assert!(((e[2] - line) / line).abs() < 1e-6, "{e:?}: line {line}");
}

/// The physics of a run's JSON is bit-identical for 1 and 2 threads; only
/// `metadata` (threads, wall time) differs.
#[test]
fn json_is_bit_identical_across_thread_counts_but_for_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let body = "[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nsteps = 1\nstrain = 0.002\nmeasurement_sphere_diameter_m = 2e-3\n[solver.dynamics]\ngrip_velocity_m_per_s = 0.05\ndensity_scaling = 100\ntolerance = 1e-4\n";
    for solver in ["static", "explicit"] {
        let (_, t1, mut a) = run_json(
            dir.path(),
            &format!("{solver}1"),
            body,
            &["--solver", solver, "--threads", "1"],
        );
        let (_, t2, mut b) = run_json(
            dir.path(),
            &format!("{solver}2"),
            body,
            &["--solver", solver, "--threads", "2"],
        );
        assert_eq!(a["metadata"]["threads"], 1, "{t1}");
        assert_eq!(b["metadata"]["threads"], 2, "{t2}");
        a.as_object_mut().unwrap().remove("metadata");
        b.as_object_mut().unwrap().remove("metadata");
        assert_eq!(a.to_string(), b.to_string(), "{solver}");
    }
}

const SMALL: &str = "[specimen]\nlength_m = 3e-3\nwidth_m = 3e-3\n[test]\nsteps = 1\nstrain = 0.002\nmeasurement_sphere_diameter_m = 2e-3\n";

/// A temporary folder holding `e.toml`, the small experiment.
fn small_experiment() -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let exp = d.path().join("e.toml");
    std::fs::write(&exp, SMALL).unwrap();
    (d, exp)
}

/// `run EXP --engine lammps ARGS…` with `lmp` as the LAMMPS binary.
fn run_with_lammps(exp: &Path, lmp: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args(["run", exp.to_str().unwrap(), "--engine", "lammps"])
        .args(args)
        .env("RUBBERDEM_LMP_BPM", lmp)
        .output()
        .unwrap()
}

/// An executable shell script `name` in `dir` (a stand-in for a peer).
fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn rubberdem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args(args)
        .env("RUBBERDEM_VENV", "/nonexistent")
        .output()
        .expect("binary runs")
}

/// A private node made with mknod(1) in the test's own folder (root only).
fn mknod(dir: &Path, name: &str, major: u32, minor: u32) -> Option<PathBuf> {
    let p = dir.join(name);
    let ok = Command::new("mknod")
        .arg(&p)
        .args(["c", &major.to_string(), &minor.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(p)
}

fn is_char_device(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_char_device())
}

/// Outputs to a device are written through, never replace it (issue 43:
/// `--json /dev/null` replaced /dev/null for the whole machine). The
/// devices are private nodes in a temporary folder; a full device (1:7)
/// fails the run with nothing else written.
#[test]
fn outputs_to_devices_write_through_and_a_full_one_writes_nothing() {
    let (d, exp) = small_experiment();
    let (Some(null), Some(full)) = (mknod(d.path(), "null", 1, 3), mknod(d.path(), "full", 1, 7))
    else {
        eprintln!("not root: no device nodes made; the device cases are not run");
        return;
    };
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let out = rubberdem(&["run", &s(&exp), "--json", &s(&null), "--csv", &s(&null)]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(is_char_device(&null), "the device was replaced");
    let csv = d.path().join("o.csv");
    let out = rubberdem(&["run", &s(&exp), "--json", &s(&full), "--csv", &s(&csv)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("full"), "{err}");
    assert!(is_char_device(&full) && !csv.exists(), "{err}");
    let names: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

/// `--json /dev/stdout` streams the JSON after the summary, and a FIFO
/// with a reader gets the whole JSON.
#[test]
fn stdout_and_fifos_are_streams() {
    let (d, exp) = small_experiment();
    let out = rubberdem(&["run", exp.to_str().unwrap(), "--json", "/dev/stdout"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let json_at = text.find("{\n").expect("JSON on stdout");
    assert!(text[..json_at].contains("finite specimen"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text[json_at..]).expect("whole JSON");
    assert!(v["young_modulus_pa"].as_f64().unwrap() > 0.0);
    let fifo = d.path().join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = rubberdem(&[
        "run",
        exp.to_str().unwrap(),
        "--json",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let got: serde_json::Value = serde_json::from_str(&reader.join().unwrap()).unwrap();
    assert_eq!(got["young_modulus_pa"], v["young_modulus_pa"]);
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
}

/// An output through a symbolic link writes the file it names; the link
/// stays. An output that is the input, by any name, is refused and the
/// input keeps every byte.
#[test]
fn links_are_followed_and_inputs_are_never_overwritten() {
    let (d, exp) = small_experiment();
    let (real, link) = (d.path().join("real.json"), d.path().join("link.json"));
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let out = rubberdem(&[
        "run",
        exp.to_str().unwrap(),
        "--json",
        link.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&real)
        .unwrap()
        .contains("young_modulus_pa"));
    let alias = d.path().join("alias.toml");
    std::os::unix::fs::symlink(&exp, &alias).unwrap();
    let hard = d.path().join("hard.toml");
    std::fs::hard_link(&exp, &hard).unwrap();
    for target in [&exp, &alias, &hard] {
        let out = rubberdem(&[
            "run",
            exp.to_str().unwrap(),
            "--json",
            target.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(2), "{target:?}");
        assert_eq!(std::fs::read_to_string(&exp).unwrap(), SMALL);
    }
}

/// Two runs writing the same `--json` and `--csv` at once leave one run's
/// pair, never one's JSON beside the other's CSV (each run's strain tells
/// them apart).
#[test]
fn concurrent_runs_leave_one_runs_whole_set_of_outputs() {
    let d = tempfile::tempdir().unwrap();
    let (json, csv) = (d.path().join("o.json"), d.path().join("o.csv"));
    let mut inputs = Vec::new();
    for (k, strain) in ["0.002", "0.003"].iter().enumerate() {
        let p = d.path().join(format!("e{k}.toml"));
        std::fs::write(&p, SMALL.replace("0.002", strain)).unwrap();
        inputs.push(p);
    }
    for _ in 0..12 {
        let children: Vec<_> = inputs
            .iter()
            .map(|p| {
                Command::new(env!("CARGO_BIN_EXE_rubberdem"))
                    .args([
                        "run",
                        p.to_str().unwrap(),
                        "--json",
                        json.to_str().unwrap(),
                        "--csv",
                        csv.to_str().unwrap(),
                    ])
                    .stdout(std::process::Stdio::null())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for mut c in children {
            assert!(c.wait().unwrap().success());
        }
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let from_json = v["inputs"]["test"]["strain"].as_f64().unwrap();
        let row = std::fs::read_to_string(&csv).unwrap();
        let from_csv: f64 = row
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (from_csv - from_json).abs() < 1e-9,
            "JSON of strain {from_json} beside CSV of {from_csv}"
        );
    }
}

/// An override naming no executable file is refused naming the variable.
#[test]
fn a_bad_peer_override_is_named() {
    let (d, exp) = small_experiment();
    for value in [d.path().to_path_buf(), d.path().join("missing")] {
        let out = run_with_lammps(&exp, &value, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("RUBBERDEM_LMP_BPM"), "{err}");
    }
}

/// SIGTERM ends a run with the shell's code for it, 128 + 15, and leaves
/// nothing behind.
#[test]
fn sigterm_exits_143_and_leaves_nothing() {
    let d = tempfile::tempdir().unwrap();
    let exp = d.path().join("e.toml");
    // Long enough to be interrupted: the paper's cube, 40 load steps.
    std::fs::write(&exp, "[test]\nsteps = 40\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args([
            "run",
            exp.to_str().unwrap(),
            "--json",
            d.path().join("o.json").to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{status:?}");
    assert_eq!(files_in(d.path()), vec![exp]);
}

/// A LAMMPS that hangs is stopped at `run --timeout-s` (it had no limit):
/// exit 1 naming the time-out, nothing written. The hung LAMMPS is a
/// script that sleeps, named by the override.
#[test]
fn a_hung_lammps_engine_is_stopped_at_the_time_limit() {
    let (d, exp) = small_experiment();
    let lmp = script(d.path(), "lmp", "#!/bin/sh\nsleep 60\n");
    let json = d.path().join("o.json");
    let start = std::time::Instant::now();
    let out = run_with_lammps(
        &exp,
        &lmp,
        &["--timeout-s", "2", "--json", json.to_str().unwrap()],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("timed out"), "{err}");
    assert!(
        start.elapsed().as_secs_f64() < 30.0,
        "not stopped at the limit"
    );
    assert!(!json.exists());
}

/// `--launcher` with one rank is used (`srun -n 1 lmp` on a cluster's
/// node), not silently dropped: a launcher that records its arguments.
#[test]
fn a_launcher_is_used_with_one_rank() {
    let (d, exp) = small_experiment();
    let args = d.path().join("args");
    let lmp = script(d.path(), "lmp", "#!/bin/sh\nexit 0\n");
    let launcher = script(
        d.path(),
        "launcher",
        &format!(
            "#!/bin/sh\nprintf '%s ' \"$@\" > {}\nexit 3\n",
            args.display()
        ),
    );
    let out = run_with_lammps(&exp, &lmp, &["--launcher", launcher.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let called = std::fs::read_to_string(&args).expect("the launcher ran");
    assert!(
        called.starts_with(&format!("-n 1 {}", lmp.display())),
        "{called}"
    );
}
