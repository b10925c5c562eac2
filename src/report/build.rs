//! Running the study, the checks and the peer cases: `build`.

use super::*;

pub(super) fn crosscheck_cases(fidelity: Fidelity) -> Vec<Experiment> {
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
    // The first case runs the load path in three steps (the crosscheck's
    // load-path figure; each LAMMPS state costs as much as the one it had);
    // E and ν are compared at the target strain.
    let mut path = case(Packing::Bcc, 4.5, 1e-3);
    path.test.steps = 3;
    match fidelity {
        Fidelity::Quick => vec![path, volume_factor],
        Fidelity::Full => vec![
            path,
            case(Packing::Bcc, 4.5, -1e-3),
            case(Packing::Bcc, 10.0, 1e-3),
            case(Packing::Fcc, 4.5, 1e-3),
            case(Packing::Hcp, 4.5, 1e-3),
            case(Packing::Fcc, f64::INFINITY, 1e-3),
            volume_factor,
        ],
    }
}

pub(super) fn machine() -> String {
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

pub(super) fn timed<T>(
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

pub(super) fn anisotropy() -> Vec<AnisotropyRow> {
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
pub(super) fn closed_form_checks() -> Vec<Check> {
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
                        "{} {}: periodic cell",
                        packing.name().to_uppercase(),
                        crate::law::params::kn_over_ks_label(ratio)
                    );
                    out.push(Check::against(
                        format!("{name} E = closed form"),
                        e,
                        u.young_modulus_pa,
                        1e-9,
                    ));
                    out.push(Check::against(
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
pub(super) fn explicit_check() -> Check {
    let law = law::build(&LawParams::default()).expect("default law");
    let c = crate::validate::solver_agreement(law.as_ref());
    Check {
        name: format!("explicit dynamics = statics ({})", c.note),
        ..c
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
    let real_rubber_diagnosis = timed("real rubber diagnosis", &mut t, progress, || {
        diagnose::diagnose(
            &diagnose::data::Dataset::parse(reference::KAWABATA1981_UNIAXIAL)?,
            &SpecimenParams::default(),
            &LawParams::default(),
        )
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
                let worse = row
                    .rel_diff_e
                    .unwrap_or(f64::NAN)
                    .abs()
                    .max(row.rel_diff_nu.unwrap_or(f64::NAN).abs());
                checks.push(Check {
                    // The crosscheck's own verdict (E and ν each within it).
                    passed: row.passed,
                    ..Check::measured(
                        format!(
                            "{} vs rubberdem, {}: E and nu (worse of the two)",
                            row.code, row.case
                        ),
                        worse,
                        r.tolerance,
                        "",
                    )
                });
            }
            peer_cases.push(PeerCase {
                case,
                tolerance: r.tolerance,
                passed: r.passed,
                rows: r.rows,
            });
        }
    }
    let passed = checks.iter().all(|c| c.passed);
    let mut peer_list = Vec::new();
    for (name, model) in [
        ("LAMMPS with BPM", PeerModel::LammpsBpmRotational),
        ("LAMMPS (Debian)", PeerModel::LammpsHarmonic),
        ("YADE", PeerModel::YadeCohFrictMat),
    ] {
        let (code, found) = (model.label(), peers::installed(model));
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
        real_rubber_diagnosis,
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
pub(super) fn diagnose_tyre(curve: &[(f64, f64, f64)]) -> Result<Diagnosis> {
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
pub(super) fn inverse_checks(rows: &[InverseRow]) -> Vec<Check> {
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
            out.push(Check::against(
                format!("{name}: E"),
                p.young_modulus_pa.unwrap_or(f64::NAN),
                r.target_young_modulus_pa,
                1e-6,
            ));
            out.push(Check::against(
                format!("{name}: nu"),
                p.poisson_ratio.unwrap_or(f64::NAN),
                r.target_poisson_ratio,
                1e-6,
            ));
            if d.packing == Packing::Bcc {
                // Closed form: nu = (rho - 1)/(2 rho + 1) => rho = (1 + nu)/(1 - 2 nu).
                let nu = r.target_poisson_ratio;
                out.push(Check::against(
                    format!("inverse design BCC nu {nu}: kn/ks = (1 + nu)/(1 - 2 nu)"),
                    d.kn_over_ks,
                    (1.0 + nu) / (1.0 - 2.0 * nu),
                    1e-9,
                ));
            }
        }
        if let Some(Ok(d)) = &r.finite {
            out.push(Check::against(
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
