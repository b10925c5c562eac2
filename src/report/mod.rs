//! `rubberdem report`: the paper's study reproduced and verified, as one
//! self-contained HTML page (SVG inline), the same as Markdown, and every
//! number as JSON. Each number is computed by the run that writes it; the
//! paper's come from `reference/`.

use crate::crosscheck::{self, Row};
use crate::diagnose::{self, Diagnosis};
use crate::error::Result;
use crate::experiment::periodic::check_lattice_stable;
use crate::io::{self, Experiment};
use crate::law::{self, LawParams};
use crate::peers;
use crate::progress::Progress;
use crate::render::doc::{self, Block};
use crate::render::plot::{self, short, Quantity};
use crate::specimen::{Packing, SpecimenParams};
use crate::study::design::{self, Design, InverseRow};
use crate::study::tyre::{self, TyreStudy};
use crate::study::{self, reference, Check, Fidelity, MidPlane, SeriesKind, StudyOptions, Sweep};
use crate::theory::{self, Directional};
use serde::Serialize;
use std::path::Path;
use std::time::{Duration, Instant};

/// Options of the report.
#[derive(Debug, Clone, Copy)]
pub struct ReportOptions {
    pub fidelity: Fidelity,
    /// Run the installed peers (LAMMPS, YADE) on the crosscheck cases.
    pub peers: bool,
    pub peer_timeout: Duration,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            fidelity: Fidelity::Quick,
            peers: true,
            peer_timeout: Duration::from_secs(600),
        }
    }
}

/// Directional elastic constants of one lattice, for the discrepancies.
#[derive(Debug, Clone, Serialize)]
pub struct AnisotropyRow {
    pub packing: Packing,
    pub kn_over_ks: f64,
    pub directional: std::result::Result<Directional, String>,
}

/// One crosscheck case run by the peers.
#[derive(Debug, Clone, Serialize)]
pub struct PeerCase {
    pub case: String,
    pub rows: Vec<Row>,
    pub passed: bool,
}

/// Wall time of a part of the report.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    pub part: String,
    pub seconds: f64,
}

/// Everything the report shows, as data (written as report.json).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub version: &'static str,
    pub fidelity: Fidelity,
    pub sweeps: Vec<Sweep>,
    pub midplane: Vec<MidPlane>,
    pub tyre: TyreStudy,
    /// `diagnose` on the reconstructed tyre curve: one law, one parameter set.
    pub tyre_diagnosis: Diagnosis,
    pub inverse: Vec<InverseRow>,
    pub anisotropy: Vec<AnisotropyRow>,
    /// "Can a bonded lattice be rubber?"
    pub rubber: study::rubber::RubberLimit,
    /// ... and with a volumetric term it can.
    pub incompressible: study::incompressible::IncompressibleStudy,
    pub peer_cases: Vec<PeerCase>,
    pub checks: Vec<Check>,
    pub passed: bool,
    pub peers: Vec<(String, String)>,
    pub machine: String,
    pub timings: Vec<Timing>,
    pub wall_time_s: f64,
}

fn crosscheck_cases(fidelity: Fidelity) -> Vec<Experiment> {
    let case = |packing: Packing, ratio: f64, strain: f64| {
        let mut e = Experiment {
            specimen: SpecimenParams {
                packing,
                length_m: 3e-3,
                width_m: 3e-3,
                ..SpecimenParams::default()
            },
            ..Experiment::default()
        };
        e.law.kn_over_ks = ratio;
        e.test.strain = strain;
        e.test.steps = 1;
        e.test.measurement_sphere_diameter_m = 2e-3;
        e
    };
    // LAMMPS's multibody volume term (bpm/spring volume/factor) on central
    // FCC, a_v = −kn L0/2: ν up from 0.25 towards 0.41 on the lattice.
    let mut volume_factor = case(Packing::Fcc, f64::INFINITY, 1e-3);
    volume_factor.law.name = crate::law::volume_factor_bond::NAME.into();
    let kn =
        std::f64::consts::PI * volume_factor.specimen.grown_radius() * volume_factor.law.estar_pa
            / 2.0;
    volume_factor.law.parameters.insert(
        "volume_factor_n".into(),
        -0.5 * kn * 2.0 * volume_factor.specimen.radius_m,
    );
    match fidelity {
        Fidelity::Quick => vec![case(Packing::Bcc, 4.5, 1e-3), volume_factor],
        Fidelity::Full => vec![
            case(Packing::Bcc, 4.5, 1e-3),
            case(Packing::Bcc, 4.5, -1e-3),
            case(Packing::Bcc, 10.0, 1e-3),
            case(Packing::Fcc, 4.5, 1e-3),
            case(Packing::Hcp, 4.5, 1e-3),
            case(Packing::Fcc, f64::INFINITY, 1e-3),
            volume_factor,
        ],
    }
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|v| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or("? GiB".into(), |kb| format!("{:.0} GiB", kb / 1048576.0));
    format!(
        "{} cores ({cpu}), {mem}, {} {}",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        std::env::consts::OS,
        std::env::consts::ARCH
    )
}

fn timed<T>(
    part: &str,
    timings: &mut Vec<Timing>,
    progress: &dyn Progress,
    f: impl FnOnce() -> T,
) -> T {
    let t = Instant::now();
    let out = f();
    let seconds = t.elapsed().as_secs_f64();
    progress.part_done(part, seconds);
    timings.push(Timing {
        part: part.into(),
        seconds,
    });
    out
}

fn anisotropy() -> Vec<AnisotropyRow> {
    let mut rows = Vec::new();
    for (packing, ratio) in [
        (Packing::Bcc, 4.5),
        (Packing::Bcc, 100.0),
        (Packing::Fcc, 4.5),
        (Packing::Fcc, f64::INFINITY),
        (Packing::Hcp, 4.5),
    ] {
        let spec = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let law = law::build(&LawParams {
            kn_over_ks: ratio,
            ..LawParams::default()
        });
        let directional = law
            .and_then(|l| check_lattice_stable(&spec, l.as_ref()))
            .and_then(|c| c.directional())
            .map_err(|e| e.to_string());
        rows.push(AnisotropyRow {
            packing,
            kn_over_ks: ratio,
            directional,
        });
    }
    rows
}

/// Closed form vs periodic cell for the Bravais lattices at Table 1.
fn closed_form_checks() -> Vec<Check> {
    let mut out = Vec::new();
    for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc] {
        for ratio in [2.0, 4.5, 10.0] {
            let spec = SpecimenParams {
                packing,
                ..SpecimenParams::default()
            };
            let lawp = LawParams {
                kn_over_ks: ratio,
                ..LawParams::default()
            };
            let Ok(l) = law::build(&lawp) else { continue };
            let a = packing.lattice_constant(spec.radius_m);
            let p = study::periodic_point(ratio, &spec, &lawp);
            if let (Some((c11, c12, c44)), Some(e), Some(nu)) = (
                crate::physics::LatticeBond::of(l.as_ref(), &spec).cubic(packing, a),
                p.young_modulus_pa,
                p.poisson_ratio,
            ) {
                if let Ok(u) = theory::cubic_matrix(c11, c12, c44).uniaxial_x() {
                    let name = format!(
                        "{} kn/ks {ratio}: periodic cell",
                        packing.name().to_uppercase()
                    );
                    out.push(Check::new(
                        format!("{name} E = closed form"),
                        e,
                        u.young_modulus_pa,
                        1e-9,
                    ));
                    out.push(Check::new(
                        format!("{name} nu = closed form"),
                        nu,
                        u.poisson_ratio_1,
                        1e-9,
                    ));
                }
            }
        }
    }
    out
}

/// Explicit dynamics vs statics on the 3 mm cube (the validate-law check).
fn explicit_check() -> Check {
    let law = law::build(&LawParams::default()).expect("default law");
    let c = crate::validate::solver_agreement(law.as_ref());
    Check {
        name: format!("explicit dynamics = statics ({})", c.note),
        value: c.value,
        reference: 0.0,
        rel_diff: c.value,
        tolerance: c.tolerance,
        passed: c.passed,
    }
}

/// Runs the whole study. `progress` ticks once per finite run.
pub fn build(opts: &ReportOptions, progress: &dyn Progress) -> Result<Report> {
    let start = Instant::now();
    let so = StudyOptions {
        fidelity: opts.fidelity,
    };
    let mut t = Vec::new();
    let mut sweeps = Vec::new();
    sweeps.push(timed("fig2 strain path", &mut t, progress, || {
        study::fig2_strain(&so, progress)
    })?);
    sweeps.push(timed("fig3 E*", &mut t, progress, || {
        study::fig3_estar(&so, progress)
    })?);
    sweeps.push(timed("fig4 kn/ks", &mut t, progress, || {
        study::fig4_kn_over_ks(&so, progress)
    })?);
    sweeps.push(timed("fig5 overlap", &mut t, progress, || {
        study::fig5_overlap(&so, progress)
    })?);
    let (fig6, midplane) = timed("fig6-7 tension/compression", &mut t, progress, || {
        study::fig6_tension_compression(&so, progress)
    })?;
    sweeps.push(fig6);
    sweeps.push(timed("fig8 D0/R", &mut t, progress, || {
        study::fig8_particle_size(&so, progress)
    })?);
    sweeps.push(timed("fig9 L0/D0", &mut t, progress, || {
        study::fig9_aspect_ratio(&so, progress)
    })?);
    let tyre = timed("fig10 tyre", &mut t, progress, || {
        tyre::fig10_tyre(&so, progress)
    })?;
    let tyre_diagnosis = timed("fig10 diagnosis", &mut t, progress, || {
        diagnose_tyre(&tyre::reconstructed_curve()?)
    })?;
    sweeps.push(timed("fig11a chart", &mut t, progress, || {
        design::fig11a_chart(&so)
    })?);
    sweeps.push(timed("fig11b chart", &mut t, progress, || {
        design::fig11b_chart(&so)
    })?);
    let inverse = timed("fig11 inverse", &mut t, progress, || {
        design::inverse_table(&so, progress)
    });
    let anisotropy = anisotropy();
    let rubber = timed("rubber limit", &mut t, progress, study::rubber::study)?;
    let incompressible = timed("incompressible", &mut t, progress, || {
        study::incompressible::study(&so)
    })?;
    let mut checks = closed_form_checks();
    for s in sweeps
        .iter()
        .chain([&tyre.sweep, &rubber.sweep, &incompressible.sweep])
    {
        checks.extend(s.checks.iter().cloned());
    }
    checks.extend(inverse_checks(&inverse));
    checks.push(timed(
        "explicit vs static",
        &mut t,
        progress,
        explicit_check,
    ));
    let mut peer_cases = Vec::new();
    if opts.peers {
        for exp in crosscheck_cases(opts.fidelity) {
            let r = timed("crosscheck case", &mut t, progress, || {
                crosscheck::run(&exp, 0.01, opts.peer_timeout)
            })?;
            let case = r.rows.first().map(|r| r.case.clone()).unwrap_or_default();
            for row in r.rows.iter().filter(|r| r.status == "ok") {
                checks.push(Check {
                    name: format!(
                        "{} vs rubberdem, {}: E and nu (worse of the two)",
                        row.code, row.case
                    ),
                    value: row
                        .rel_diff_e
                        .unwrap_or(f64::NAN)
                        .abs()
                        .max(row.rel_diff_nu.unwrap_or(f64::NAN).abs()),
                    reference: 0.0,
                    rel_diff: row
                        .rel_diff_e
                        .unwrap_or(f64::NAN)
                        .abs()
                        .max(row.rel_diff_nu.unwrap_or(f64::NAN).abs()),
                    tolerance: r.tolerance,
                    passed: row.passed,
                });
            }
            peer_cases.push(PeerCase {
                case,
                passed: r.passed,
                rows: r.rows,
            });
        }
    }
    let passed = checks.iter().all(|c| c.passed);
    let mut peer_list = Vec::new();
    for (name, code, found) in [
        (
            "LAMMPS with BPM",
            "LAMMPS bpm/rotational",
            peers::lammps_bpm(),
        ),
        (
            "LAMMPS (Debian)",
            "LAMMPS harmonic (central)",
            peers::lammps_central(),
        ),
        ("YADE", "YADE CohFrictMat", peers::yade()),
    ] {
        let version = peer_cases
            .iter()
            .flat_map(|c| &c.rows)
            .find(|r| r.code == code && !r.version.is_empty())
            .map(|r| r.version.clone());
        let status = match (found, version) {
            (None, _) => "not installed".to_string(),
            (Some(p), Some(v)) => format!("{v} ({})", p.program.display()),
            (Some(p), None) if opts.peers => {
                format!("installed ({}), no case needs it", p.program.display())
            }
            (Some(p), None) => format!("installed ({}), not run (--no-peers)", p.program.display()),
        };
        peer_list.push((name.to_string(), status));
    }
    Ok(Report {
        version: env!("CARGO_PKG_VERSION"),
        fidelity: opts.fidelity,
        sweeps,
        midplane,
        tyre,
        tyre_diagnosis,
        inverse,
        anisotropy,
        rubber,
        incompressible,
        peer_cases,
        checks,
        passed,
        peers: peer_list,
        machine: machine(),
        timings: t,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// "... and with a volumetric term it can": the extension, its
/// calibration and its verification.
fn incompressible_section(r: &Report, panels: &mut Vec<(String, String)>) -> Vec<Block> {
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

/// The diagnosis of the reconstructed tyre curve (the paper's specimen
/// packing, Table 2's kn/ks).
fn diagnose_tyre(curve: &[(f64, f64, f64)]) -> Result<Diagnosis> {
    let rows = curve
        .iter()
        .skip(1)
        .enumerate()
        .map(|(k, &(e, s, _))| diagnose::data::Row {
            strain: e,
            stress_pa: s,
            lateral_strain: None,
            strain_rate_per_s: None,
            test: "tyre".into(),
            line: k + 2,
        })
        .collect();
    let data = diagnose::data::Dataset {
        tests: vec![("tyre".into(), rows)],
    };
    let law = LawParams {
        kn_over_ks: reference::table2()?[0].kn_over_ks,
        ..LawParams::default()
    };
    diagnose::diagnose(&data, &SpecimenParams::default(), &law)
}

/// Round trips of the inverse design: the design run forward again.
fn inverse_checks(rows: &[InverseRow]) -> Vec<Check> {
    let mut out = Vec::new();
    for r in rows {
        if let Ok(d) = &r.periodic {
            let name = format!(
                "inverse design {} (E {} MPa, nu {}) -> E* {:.4} MPa, kn/ks {:.4} -> periodic run",
                d.packing.name().to_uppercase(),
                short(1e-6 * r.target_young_modulus_pa),
                r.target_poisson_ratio,
                1e-6 * d.estar_pa,
                d.kn_over_ks
            );
            let spec = SpecimenParams {
                packing: d.packing,
                ..SpecimenParams::default()
            };
            let p = study::periodic_point(
                0.0,
                &spec,
                &LawParams {
                    estar_pa: d.estar_pa,
                    kn_over_ks: d.kn_over_ks,
                    ..LawParams::default()
                },
            );
            out.push(Check::new(
                format!("{name}: E"),
                p.young_modulus_pa.unwrap_or(f64::NAN),
                r.target_young_modulus_pa,
                1e-6,
            ));
            out.push(Check::new(
                format!("{name}: nu"),
                p.poisson_ratio.unwrap_or(f64::NAN),
                r.target_poisson_ratio,
                1e-6,
            ));
            if d.packing == Packing::Bcc {
                // Closed form: nu = (rho - 1)/(2 rho + 1) => rho = (1 + nu)/(1 - 2 nu).
                let nu = r.target_poisson_ratio;
                out.push(Check::new(
                    format!("inverse design BCC nu {nu}: kn/ks = (1 + nu)/(1 - 2 nu)"),
                    d.kn_over_ks,
                    (1.0 + nu) / (1.0 - 2.0 * nu),
                    1e-9,
                ));
            }
        }
        if let Some(Ok(d)) = &r.finite {
            out.push(Check::new(
                format!(
                    "inverse design refined on the finite specimen ({} runs): nu",
                    d.finite_runs
                ),
                d.poisson_ratio,
                r.target_poisson_ratio,
                1e-3,
            ));
        }
    }
    out
}

fn mpa(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.4}", 1e-6 * v))
}

fn num(v: Option<f64>) -> String {
    // No "-0.0000" for a ν that is zero to rounding.
    v.map_or("-".into(), |v| {
        format!("{:.4}", if v.abs() < 5e-5 { 0.0 } else { v })
    })
}

/// Four decimals, with no "-0.0000" for a value that is zero to rounding.
fn f4(v: f64) -> String {
    num(Some(v))
}

fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

fn pass(p: bool) -> String {
    if p { "pass" } else { "FAIL" }.into()
}

fn heading(level: u8, text: &str, id: &str) -> Block {
    Block::Heading {
        level,
        text: text.into(),
        id: id.into(),
    }
}

/// The table under a figure: each finite series point beside the periodic
/// and theory values of the same packing at the same x.
fn sweep_table(s: &Sweep) -> Block {
    let mut rows = Vec::new();
    let has_coord = s
        .series
        .iter()
        .any(|x| x.points.iter().any(|p| p.coordination.is_some()));
    for fin in s.series.iter().filter(|x| x.kind == SeriesKind::Finite) {
        let g = fin.label.split(' ').next().unwrap_or("");
        let per = s.series(&format!("{g} periodic"));
        let th = s.series(&format!("{g} theory"));
        for p in &fin.points {
            let at = |ser: Option<&study::Series>| {
                ser.and_then(|ser| {
                    ser.points
                        .iter()
                        .find(|q| (q.x - p.x).abs() <= 1e-12 * p.x.abs().max(1.0))
                        .cloned()
                })
            };
            let (pp, tp) = (at(per), at(th));
            let mut row = vec![
                fin.label.clone(),
                short(p.x * s.x_display),
                mpa(p.young_modulus_pa),
                num(p.poisson_ratio),
                mpa(pp.as_ref().and_then(|q| q.young_modulus_pa)),
                num(pp.as_ref().and_then(|q| q.poisson_ratio)),
                mpa(tp.as_ref().and_then(|q| q.young_modulus_pa)),
                num(tp.as_ref().and_then(|q| q.poisson_ratio)),
            ];
            if has_coord {
                row.push(p.coordination.map_or("-".into(), |c| format!("{c:.3}")));
            }
            row.push(p.note.clone().unwrap_or_default());
            rows.push(row);
        }
    }
    let mut header: Vec<String> = [
        "series",
        s.x_label.as_str(),
        "E finite [MPa]",
        "nu finite",
        "E periodic [MPa]",
        "nu periodic",
        "E theory [MPa]",
        "nu theory",
    ]
    .iter()
    .map(|h| h.to_string())
    .collect();
    if has_coord {
        header.push("coordination (finite)".into());
    }
    header.push("note".into());
    Block::Table {
        id: format!("table-{}", s.id),
        caption: format!("{}: finite specimen beside the infinite lattice", s.id),
        header,
        rows,
    }
}

/// A lattice-only sweep's table (no finite series): periodic and theory.
fn lattice_table(s: &Sweep) -> Block {
    let mut rows = Vec::new();
    for per in s.series.iter().filter(|x| x.kind == SeriesKind::Periodic) {
        let g = per.label.trim_end_matches(" periodic");
        let th = s.series(&format!("{g} theory"));
        for (k, p) in per
            .points
            .iter()
            .enumerate()
            .step_by(per.points.len().div_ceil(6).max(1))
        {
            let t = th.and_then(|t| t.points.get(k));
            rows.push(vec![
                g.to_string(),
                short(p.x * s.x_display),
                mpa(p.young_modulus_pa),
                num(p.poisson_ratio),
                mpa(t.and_then(|q| q.young_modulus_pa)),
                num(t.and_then(|q| q.poisson_ratio)),
            ]);
        }
    }
    Block::Table {
        id: format!("table-{}", s.id),
        caption: format!(
            "{}: periodic cell beside exact theory (every few points)",
            s.id
        ),
        header: vec![
            "series".into(),
            s.x_label.clone(),
            "E periodic [MPa]".into(),
            "nu periodic".into(),
            "E theory [MPa]".into(),
            "nu theory".into(),
        ],
        rows,
    }
}

fn figure(s: &Sweep, panels: &mut Vec<(String, String)>) -> Block {
    let mut fig = Vec::new();
    // Coordination only where it changes along x (the overlap sweep's jump).
    let varies = s.series.iter().any(|x| {
        let c: Vec<f64> = x.points.iter().filter_map(|p| p.coordination).collect();
        let lo = c.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = c.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        hi - lo > 1.0
    });
    let mut quantities = vec![
        Quantity::Stress,
        Quantity::YoungModulus,
        Quantity::PoissonRatio,
    ];
    if varies {
        quantities.push(Quantity::Coordination);
    }
    for q in quantities {
        if let Some(svg) = plot::panel(s, q) {
            let name = format!("{}_{}", s.id, q.name());
            panels.push((name.clone(), svg.clone()));
            fig.push((name, svg));
        }
    }
    Block::Figure {
        id: format!("figure-{}", s.id),
        caption: s.title.clone(),
        panels: fig,
    }
}

fn sweep_blocks(s: &Sweep, panels: &mut Vec<(String, String)>) -> Vec<Block> {
    let mut b = vec![
        heading(2, &s.title, s.id),
        Block::Paragraph(format!(
            "Setup: {}. Run time {:.1} s.",
            s.setup, s.wall_time_s
        )),
        figure(s, panels),
    ];
    if !s.findings.is_empty() {
        b.push(Block::List(s.findings.clone()));
    }
    if s.series.iter().any(|x| x.kind == SeriesKind::Finite) {
        b.push(sweep_table(s));
    } else {
        b.push(lattice_table(s));
    }
    b
}

fn design_text(d: &Design) -> String {
    format!(
        "E* {:.4} MPa, kn/ks {:.4} -> E {:.4} MPa, nu {:.4}",
        1e-6 * d.estar_pa,
        d.kn_over_ks,
        1e-6 * d.young_modulus_pa,
        d.poisson_ratio
    )
}

fn periodic_value(report: &Report, id: &str, label: &str, x: f64) -> Option<study::Point> {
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

fn discrepancies(r: &Report) -> Vec<Block> {
    let mut items = Vec::new();
    let bcc = periodic_value(r, "fig4", "BCC theory", 4.5);
    let fcc = periodic_value(r, "fig4", "FCC theory", 4.5);
    let hcp = periodic_value(r, "fig4", "HCP theory", 4.5);
    let bcc100 = periodic_value(r, "fig4", "BCC theory", 100.0);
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
            .find(|s| s.id == "fig4")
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
    if let Some(s) = r.sweeps.iter().find(|s| s.id == "fig5") {
        items.extend(s.findings.iter().cloned());
    }
    if let Some(s) = r.sweeps.iter().find(|s| s.id == "fig8") {
        items.push(format!(
            "Particle size (Fig. 8). Paper: E and nu steady above D0/R = {}. Ours: {}",
            paper("d0_over_r_threshold"),
            s.findings.join(" ")
        ));
    }
    if let Some(s) = r.sweeps.iter().find(|s| s.id == "fig9") {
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
        .find(|s| s.id == "fig2")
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
            "inf".into()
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
    let failed = r.checks.iter().filter(|c| !c.passed).count();
    b.push(Block::Paragraph(format!(
        "rubberdem {} ({:?} run). The paper models rubber tyre strips in PFC3D as regular sphere packings joined by linear contact bonds and measures E and nu in uniaxial tension. Every figure below is run three ways: rubberdem's periodic cell (the infinite lattice), exact lattice theory, and rubberdem's finite gripped specimen measured as PFC does (6 mm measurement sphere, eq. 2); LAMMPS and YADE run the crosscheck cases where they are installed; the paper's stated values are red circles. {} of {} verification checks pass.",
        r.version,
        r.fidelity,
        r.checks.len() - failed,
        r.checks.len()
    )));
    // At a glance: the Table 1 point by every source.
    let paper = |id: &str| reference::value(id).map(short).unwrap_or_default();
    let f6 = r.sweeps.iter().find(|s| s.id == "fig6");
    let cube = f6
        .and_then(|s| s.series("BCC finite, paper's cube"))
        .and_then(|s| s.points.iter().find(|p| p.x > 0.0).cloned());
    let bcc_t = periodic_value(r, "fig4", "BCC theory", 4.5);
    let bcc_p = periodic_value(r, "fig4", "BCC periodic", 4.5);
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
    b.push(heading(2, "Verification", "verification"));
    b.push(Block::Table {
        id: "table-verification".into(),
        caption: "Every check: value, independent reference, relative difference, tolerance".into(),
        header: [
            "check",
            "value",
            "reference",
            "rel. diff",
            "tolerance",
            "result",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: r
            .checks
            .iter()
            .map(|c| {
                vec![
                    c.name.clone(),
                    sci(c.value),
                    sci(c.reference),
                    format!("{:.2e}", c.rel_diff),
                    format!("{:.0e}", c.tolerance),
                    pass(c.passed),
                ]
            })
            .collect(),
    });
    b.push(heading(3, "Crosscheck with LAMMPS and YADE", "crosscheck"));
    let mut rows = Vec::new();
    for c in &r.peer_cases {
        for row in &c.rows {
            rows.push(vec![
                row.code.clone(),
                row.version.clone(),
                row.case.clone(),
                mpa(row.young_modulus_pa),
                num(row.poisson_ratio),
                row.rel_diff_e
                    .map_or("-".into(), |v| format!("{:+.3} %", 100.0 * v)),
                row.rel_diff_nu
                    .map_or("-".into(), |v| format!("{:+.3} %", 100.0 * v)),
                row.status.clone(),
            ]);
        }
    }
    if rows.is_empty() {
        rows.push(vec![
            "LAMMPS, YADE".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
            "not run".into(),
        ]);
    }
    b.push(Block::Table {
        id: "table-crosscheck".into(),
        caption: "The same specimen run by each code, measured by rubberdem's definitions".into(),
        header: [
            "code",
            "version",
            "case",
            "E [MPa]",
            "nu",
            "rel. diff E",
            "rel. diff nu",
            "status",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    });
    for s in r.sweeps.iter().filter(|s| !s.id.starts_with("fig11")) {
        b.extend(sweep_blocks(s, &mut panels));
        if s.id == "fig6" {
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
    b.push(heading(2, &ts.title, ts.id));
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
    // Fig. 11.
    b.push(heading(2, "Fig. 11: design chart and its inverse", "fig11"));
    for s in r.sweeps.iter().filter(|s| s.id.starts_with("fig11")) {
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

/// The report's files, named relative to its folder: `index.html`,
/// `report.md`, `report.json` and the SVG panels. Fails on a non-finite
/// number in the report's data.
pub fn files(r: &Report) -> Result<Vec<(String, String)>> {
    let json = io::to_json(r)?;
    let (title, blocks, panels) = document(r);
    let mut out: Vec<(String, String)> = panels
        .into_iter()
        .map(|(name, svg)| (format!("{name}.svg"), svg))
        .collect();
    out.push(("report.json".into(), json));
    out.push(("report.md".into(), doc::markdown(&title, &blocks)));
    out.push(("index.html".into(), doc::html(&title, &blocks)));
    Ok(out)
}

/// Writes the report's [`files`] into `dir`, all or nothing.
pub fn write(r: &Report, dir: &Path) -> Result<()> {
    let mut out = io::Outputs::new();
    out.dir("--out", dir)?;
    for (name, text) in files(r)? {
        out.stage(&dir.join(name), text.as_bytes())?;
    }
    out.commit()
}
