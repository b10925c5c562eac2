//! The paper's whole study (Ren, Cheng & Xu, Figs. 2–11) as sweeps. Each
//! sweep runs the same cases three ways: the periodic cell (the infinite
//! lattice, from the law's own tangent), the exact lattice theory, and the
//! finite gripped specimen measured as PFC measures it (sphere stress / grip
//! strain, eq. 2); the paper's stated values ride along as markers. Cases
//! of one sweep run in parallel (rayon); every number is computed here, none
//! is typed in (the paper's come from `reference/`).

pub mod design;
pub mod incompressible;
pub mod reference;
pub mod rubber;
pub mod tyre;

use crate::error::{Error, Result};
pub use crate::experiment::periodic::periodic_cells;
use crate::experiment::periodic::{self, check_lattice_stable};
use crate::experiment::uniaxial::{self, UniaxialSummary};
use crate::experiment::{GripMode, TestParams};
use crate::law::{self, BondLaw, LawParams};
use crate::physics::LatticeBond;
use crate::progress::Progress;
use crate::solver::{SolverOptions, State, System};
use crate::specimen::{Packing, Specimen, SpecimenParams};
use crate::theory;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// How big the finite specimens of the sweeps are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// R = 0.5 mm in the 10 mm sweeps (D0/R = 20): the whole study in about
    /// a minute on 2 cores. The paper's own cube (R = 0.3 mm) still runs
    /// for the Table 1 point, tension and compression.
    #[default]
    Quick,
    /// R = 0.3 mm everywhere, as the paper (D0/R = 33.3), and more points.
    Full,
}

/// Options of the study.
#[derive(Debug, Clone, Copy, Default)]
pub struct StudyOptions {
    pub fidelity: Fidelity,
}

impl StudyOptions {
    /// Particle radius of the finite sweep specimens [m].
    pub fn sweep_radius(&self) -> f64 {
        match self.fidelity {
            Fidelity::Quick => 5e-4,
            Fidelity::Full => 3e-4,
        }
    }
    fn full(&self) -> bool {
        self.fidelity == Fidelity::Full
    }
}

/// Where a series comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeriesKind {
    /// rubberdem's periodic cell (infinite lattice).
    Periodic,
    /// Exact lattice theory (closed forms, condensation, Cauchy–Born).
    Theory,
    /// rubberdem's finite gripped specimen.
    Finite,
    /// A value the paper states (reference/).
    Paper,
    /// A reconstruction from the paper's data (reference/).
    Reference,
    /// A user's measured data (diagnosis).
    Measured,
}

/// One point of a series; a quantity is None where the series has none
/// (e.g. a lattice that is a mechanism, then `note` says so).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Point {
    pub x: f64,
    pub young_modulus_pa: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub coordination: Option<f64>,
    pub stress_pa: Option<f64>,
    pub note: Option<String>,
}

impl Point {
    fn en(x: f64, e: f64, nu: f64) -> Point {
        Point {
            x,
            young_modulus_pa: Some(e),
            poisson_ratio: Some(nu),
            ..Point::default()
        }
    }
    fn failed(x: f64, e: &Error) -> Point {
        Point {
            x,
            note: Some(e.to_string()),
            ..Point::default()
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Series {
    pub label: String,
    pub kind: SeriesKind,
    pub points: Vec<Point>,
}

impl Series {
    pub fn new(label: impl Into<String>, kind: SeriesKind, points: Vec<Point>) -> Series {
        Series {
            label: label.into(),
            kind,
            points,
        }
    }
}

/// One verification check: a value against an independent reference.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub name: String,
    pub value: f64,
    pub reference: f64,
    /// |value − reference| / |reference| (absolute if the reference is 0).
    pub rel_diff: f64,
    pub tolerance: f64,
    pub passed: bool,
}

impl Check {
    pub fn new(name: impl Into<String>, value: f64, reference: f64, tolerance: f64) -> Check {
        let rel_diff = if reference == 0.0 {
            value.abs()
        } else {
            ((value - reference) / reference).abs()
        };
        Check {
            name: name.into(),
            value,
            reference,
            rel_diff,
            tolerance,
            passed: rel_diff <= tolerance,
        }
    }
}

/// A figure of the paper, reproduced.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// "fig2" … "fig11".
    pub id: &'static str,
    pub title: String,
    pub x_label: String,
    /// Factor from x to the plotted unit (100 for %, 1e-6 for MPa).
    pub x_display: f64,
    pub log_x: bool,
    /// What was run: specimen, law, test.
    pub setup: String,
    pub series: Vec<Series>,
    /// The paper's stated x positions (thresholds), drawn as vertical lines.
    pub markers_x: Vec<(f64, String)>,
    pub checks: Vec<Check>,
    /// Findings in words, each computed from the series.
    pub findings: Vec<String>,
    pub wall_time_s: f64,
}

impl Sweep {
    pub fn new(
        id: &'static str,
        title: &str,
        x_label: &str,
        x_display: f64,
        setup: String,
    ) -> Sweep {
        Sweep {
            id,
            title: title.into(),
            x_label: x_label.into(),
            x_display,
            log_x: false,
            setup,
            series: Vec::new(),
            markers_x: Vec::new(),
            checks: Vec::new(),
            findings: Vec::new(),
            wall_time_s: 0.0,
        }
    }

    /// The series with this label.
    pub fn series(&self, label: &str) -> Option<&Series> {
        self.series.iter().find(|s| s.label == label)
    }
}

/// The paper's Table 1 specimen and law (10 mm BCC cube, R = 0.3 mm).
pub fn paper_specimen() -> (SpecimenParams, LawParams) {
    (SpecimenParams::default(), LawParams::default())
}

/// The paper's 1 % tension test with clamped grips.
pub fn paper_test(strain: f64) -> TestParams {
    TestParams {
        strain,
        steps: 1,
        ..TestParams::default()
    }
}

/// What one finite run gives a sweep.
#[derive(Debug, Clone)]
pub struct FinitePoint {
    pub summary: UniaxialSummary,
    pub coordination: f64,
    pub particles: usize,
}

/// The finite gripped test, on all cores.
pub fn finite(
    specimen: &SpecimenParams,
    law: &LawParams,
    test: &TestParams,
) -> Result<FinitePoint> {
    let law = law::build(law)?;
    let s = Specimen::build(specimen)?;
    let run = uniaxial::run(&s, law.as_ref(), test, &SolverOptions::default())?;
    Ok(FinitePoint {
        summary: run.result.summary,
        coordination: s.coordination(),
        particles: s.len(),
    })
}

fn finite_point(x: f64, r: Result<FinitePoint>) -> Point {
    match r {
        Ok(f) => Point {
            coordination: Some(f.coordination),
            ..Point::en(x, f.summary.young_modulus_pa, f.summary.poisson_ratio)
        },
        Err(e) => Point::failed(x, &e),
    }
}

/// Periodic cell: E, ν (mean lateral) and coordination, small strain.
pub fn periodic_point(x: f64, specimen: &SpecimenParams, law: &LawParams) -> Point {
    let r =
        law::build(law).and_then(|l| periodic::run(specimen, l.as_ref(), periodic_cells(specimen)));
    match r {
        Ok(p) => Point {
            coordination: Some(p.coordination),
            ..Point::en(x, p.young_modulus_pa, p.poisson_ratio)
        },
        Err(e) => Point::failed(x, &e),
    }
}

/// Exact lattice theory (bond sums, internal relaxation), small strain.
pub fn theory_point(x: f64, specimen: &SpecimenParams, law: &LawParams) -> Point {
    let r = law::build(law).and_then(|l| {
        let c = check_lattice_stable(specimen, l.as_ref())?;
        c.uniaxial_x()
    });
    match r {
        Ok(u) => Point::en(
            x,
            u.young_modulus_pa,
            0.5 * (u.poisson_ratio_1 + u.poisson_ratio_2),
        ),
        Err(e) => Point::failed(x, &e),
    }
}

/// The periodic cell stretched affinely to `strain` along x with zero
/// lateral stress, by the engine's own bond evaluation (`System::energy` on
/// a periodic specimen); exact for Bravais lattices, whose sites stay at
/// the affine positions by symmetry. Returns (secant E = τ_xx/ε, ν = −ε_lat/ε).
pub fn periodic_affine(
    specimen: &SpecimenParams,
    law: &dyn BondLaw,
    strain: f64,
) -> Result<(f64, f64)> {
    if specimen.packing == Packing::Hcp {
        return Err(Error::invalid(
            "specimen.packing",
            "hcp",
            "a Bravais lattice (sc, bcc, fcc): HCP's basis relaxes internally",
        ));
    }
    let cell = Specimen::build_periodic(specimen, 2)?;
    let box_size = cell.periodic.expect("periodic specimen");
    let volume = box_size.x * box_size.y * box_size.z;
    let system = System::new(&cell, law);
    let w = |l1: f64, l2: f64| {
        let mut state = State::reference(cell.len());
        state.box_gradient = Matrix3::from_diagonal(&Vector3::new(l1 - 1.0, l2 - 1.0, l2 - 1.0));
        system.energy(&state).unwrap_or(f64::NAN) / volume
    };
    let f = theory::uniaxial_from_energy(w, strain);
    Ok((f.kirchhoff_stress_pa / strain, -f.lateral_strain / strain))
}

/// Exact finite-strain Cauchy–Born theory for the same point (pair laws:
/// None for a law with a star term).
pub fn theory_affine(
    specimen: &SpecimenParams,
    law: &dyn BondLaw,
    strain: f64,
) -> Option<(f64, f64)> {
    if law.star_term().is_some() {
        return None;
    }
    let LatticeBond { kn, ks, .. } = LatticeBond::of(law, specimen);
    let f = theory::uniaxial_finite(
        specimen.packing,
        specimen.radius_m,
        specimen.cutoff(),
        kn,
        ks,
        strain,
    )?;
    Some((f.kirchhoff_stress_pa / strain, -f.lateral_strain / strain))
}

fn with_law(law: &LawParams, f: impl FnOnce(&mut LawParams)) -> LawParams {
    let mut l = law.clone();
    f(&mut l);
    l
}

fn with_specimen(s: &SpecimenParams, f: impl FnOnce(&mut SpecimenParams)) -> SpecimenParams {
    let mut p = s.clone();
    f(&mut p);
    p
}

/// Largest difference between two series at equal x: relative for E,
/// absolute for ν (which passes through 0 at kn/ks = 1).
pub fn max_diff(a: &Series, b: &Series) -> f64 {
    let mut worst: f64 = 0.0;
    for (p, q) in a.points.iter().zip(&b.points) {
        for (u, v, relative) in [
            (p.young_modulus_pa, q.young_modulus_pa, true),
            (p.poisson_ratio, q.poisson_ratio, false),
        ] {
            match (u, v) {
                (Some(u), Some(v)) => {
                    let scale = if relative { v.abs().max(1e-300) } else { 1.0 };
                    worst = worst.max(((u - v) / scale).abs())
                }
                (None, None) => {}
                _ => worst = f64::INFINITY,
            }
        }
    }
    worst
}

/// The sweep runner: a finite case per x in parallel, ticking `progress`.
fn finite_series(
    label: &str,
    xs: &[f64],
    progress: &dyn Progress,
    case: impl Fn(f64) -> (SpecimenParams, LawParams, TestParams) + Sync,
) -> Series {
    let points = xs
        .par_iter()
        .map(|&x| {
            let (s, l, t) = case(x);
            let p = finite_point(x, finite(&s, &l, &t));
            progress.advance(1);
            p
        })
        .collect();
    Series::new(label, SeriesKind::Finite, points)
}

fn lattice_series(
    label: &str,
    kind: SeriesKind,
    xs: &[f64],
    case: impl Fn(f64) -> (SpecimenParams, LawParams) + Sync,
) -> Series {
    let points = xs
        .par_iter()
        .map(|&x| {
            let (s, l) = case(x);
            match kind {
                SeriesKind::Periodic => periodic_point(x, &s, &l),
                _ => theory_point(x, &s, &l),
            }
        })
        .collect();
    Series::new(label, kind, points)
}

/// The infinite lattice beside its exact theory at `xs` (series "{name}
/// periodic" and "{name} theory"), with the check that they agree.
fn push_lattice(
    sweep: &mut Sweep,
    name: &str,
    xs: &[f64],
    case: impl Fn(f64) -> (SpecimenParams, LawParams) + Sync,
) {
    sweep.series.push(lattice_series(
        &format!("{name} periodic"),
        SeriesKind::Periodic,
        xs,
        &case,
    ));
    sweep.series.push(lattice_series(
        &format!("{name} theory"),
        SeriesKind::Theory,
        xs,
        &case,
    ));
    lattice_checks(sweep, name);
}

/// Periodic vs theory checks, one per packing series pair.
fn lattice_checks(sweep: &mut Sweep, packing: &str) {
    let (p, t) = (
        sweep.series(&format!("{packing} periodic")).cloned(),
        sweep.series(&format!("{packing} theory")).cloned(),
    );
    if let (Some(p), Some(t)) = (p, t) {
        sweep.checks.push(Check::new(
            format!(
                "{}: {packing} periodic cell = exact theory (max rel. diff of E, abs. diff of nu)",
                sweep.id
            ),
            max_diff(&p, &t),
            0.0,
            1e-9,
        ));
    }
}

fn paper_marker(label: &str, points: &[(f64, f64)]) -> Series {
    Series::new(
        label,
        SeriesKind::Paper,
        points
            .iter()
            .map(|&(x, nu)| Point {
                x,
                poisson_ratio: Some(nu),
                ..Point::default()
            })
            .collect(),
    )
}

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
        "fig2",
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
    sweep.checks.push(Check::new(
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
    sweep.checks.push(Check::new(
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

/// Fig. 3: E and ν vs E* (BCC, kn/ks = 4.5).
pub fn fig3_estar(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let spec = with_specimen(&spec0, |s| s.radius_m = opts.sweep_radius());
    let xs = [0.5e6, 2e6, 5e6, 10e6, 15e6, 20e6, 28e6];
    let mut sweep = Sweep::new(
        "fig3",
        "Fig. 3: E and nu vs particle effective modulus E* (BCC, kn/ks 4.5)",
        "E* [MPa]",
        1e-6,
        format!(
            "BCC, 10 mm cube, R = {} mm, clamped grips, 1 % tension",
            1e3 * spec.radius_m
        ),
    );
    let law = |x: f64| with_law(&law0, |l| l.estar_pa = x);
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (spec.clone(), law(x), paper_test(0.01))
        }));
    push_lattice(&mut sweep, "BCC", &xs, |x| (spec0.clone(), law(x)));
    let nu = reference::value("bcc_nu_estar")?;
    sweep
        .series
        .push(paper_marker("paper: BCC nu", &[(0.5e6, nu), (28e6, nu)]));
    // E ∝ E* exactly: the energy scales with kn, ks, so the equilibrium
    // configuration is independent of E*.
    let fin = sweep.series("BCC finite").expect("finite").clone();
    let ratios: Vec<f64> = fin
        .points
        .iter()
        .filter_map(|p| Some(p.young_modulus_pa? / p.x))
        .collect();
    if let (Some(&lo), Some(&hi)) = (
        ratios.iter().min_by(|a, b| a.total_cmp(b)),
        ratios.iter().max_by(|a, b| a.total_cmp(b)),
    ) {
        sweep.checks.push(Check::new(
            "fig3: finite E/E* constant over E* (E linear in E*), relative spread",
            hi / lo - 1.0,
            0.0,
            1e-6,
        ));
        let p = sweep.series("BCC periodic").expect("periodic").clone();
        sweep.findings.push(format!(
            "E = {:.4} E* on the finite specimen and {:.4} E* on the infinite lattice, linear as the paper found; nu = {:.4} (finite) and {:.4} (infinite) at every E*, not the paper's {nu}.",
            lo,
            p.points[0].young_modulus_pa.unwrap_or(f64::NAN) / xs[0],
            fin.points[0].poisson_ratio.unwrap_or(f64::NAN),
            p.points[0].poisson_ratio.unwrap_or(f64::NAN),
        ));
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}

const PACKINGS: [Packing; 3] = [Packing::Bcc, Packing::Fcc, Packing::Hcp];

fn upper(p: Packing) -> String {
    p.name().to_uppercase()
}

/// Fig. 4: E and ν vs kn/ks for BCC, FCC and HCP (E* = 20 MPa), with the
/// central limit kn/ks = ∞ in the findings.
pub fn fig4_kn_over_ks(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let xs: Vec<f64> = if opts.full() {
        vec![1.0, 1.5, 2.0, 3.0, 4.5, 7.0, 10.0, 20.0, 50.0, 100.0]
    } else {
        vec![1.0, 2.0, 4.5, 10.0, 20.0, 50.0, 100.0]
    };
    let mut sweep = Sweep::new(
        "fig4",
        "Fig. 4: E and nu vs kn/ks for BCC, FCC and HCP (E* 20 MPa)",
        "kn/ks [-]",
        1.0,
        format!(
            "10 mm cubes, R = {} mm, clamped grips, 1 % tension; periodic cells and exact theory of each packing",
            1e3 * opts.sweep_radius()
        ),
    );
    sweep.log_x = true;
    for packing in PACKINGS {
        let spec = with_specimen(&spec0, |s| s.packing = packing);
        let fspec = with_specimen(&spec, |s| s.radius_m = opts.sweep_radius());
        let law = |x: f64| with_law(&law0, |l| l.kn_over_ks = x);
        let name = upper(packing);
        sweep.series.push(finite_series(
            &format!("{name} finite"),
            &xs,
            progress,
            |x| (fspec.clone(), law(x), paper_test(0.01)),
        ));
        push_lattice(&mut sweep, &name, &xs, |x| (spec.clone(), law(x)));
        let central = theory_point(f64::INFINITY, &spec, &law(f64::INFINITY));
        sweep.findings.push(match (central.young_modulus_pa, central.poisson_ratio) {
            (Some(e), Some(nu)) => format!(
                "{name}, central limit kn/ks = inf (ks = 0): E = {:.3} MPa, nu = {nu:.4} (exact theory).",
                1e-6 * e
            ),
            _ => format!(
                "{name}, central limit kn/ks = inf (ks = 0): no E or nu: {}",
                central.note.unwrap_or_default()
            ),
        });
    }
    let bcc = reference::value("bcc_nu_estar")?;
    let fcc = reference::value("fcc_nu")?;
    let hcp = reference::value("hcp_nu")?;
    sweep
        .series
        .push(paper_marker("paper: BCC nu", &[(4.5, bcc)]));
    sweep
        .series
        .push(paper_marker("paper: FCC nu", &[(4.5, fcc)]));
    sweep
        .series
        .push(paper_marker("paper: HCP nu", &[(4.5, hcp)]));
    if let Some(p) = sweep.series("BCC theory") {
        let at = |x: f64| {
            p.points
                .iter()
                .find(|q| q.x == x)
                .and_then(|q| q.poisson_ratio)
                .unwrap_or(f64::NAN)
        };
        sweep.findings.push(format!(
            "BCC nu along [100] rises with kn/ks as (kn/ks - 1)/(2 kn/ks + 1): {:.3} at 4.5, {:.3} at 100, and reaches 0.5 only as ks -> 0, where E -> 0.",
            at(4.5),
            at(100.0)
        ));
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}

/// The overlap at which BCC's coordination jumps (second shell bonded),
/// found by bisection on the periodic specimen builder.
pub fn bcc_transition_overlap() -> Result<f64> {
    let coordination = |o: f64| -> Result<f64> {
        let s = SpecimenParams {
            overlap: o,
            ..SpecimenParams::default()
        };
        Ok(Specimen::build_periodic(&s, 3)?.coordination())
    };
    let (mut lo, mut hi) = (0.0, 0.2);
    if coordination(hi)? <= 8.0 {
        return Err(Error::Solver(
            "BCC coordination never jumps below overlap 0.2".into(),
        ));
    }
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if coordination(mid)? > 8.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}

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
        "fig5",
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
    sweep.checks.push(Check::new(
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

/// Displacements of the particles in the mid-plane z = D0/2 (Fig. 7):
/// (x, y, u_x, u_y) [m].
#[derive(Debug, Clone, Serialize)]
pub struct MidPlane {
    pub strain: f64,
    pub points: Vec<[f64; 4]>,
}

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
        "fig6",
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

/// Fig. 8: E and ν vs D0/R (BCC, D0 = L0 = 10 mm).
pub fn fig8_particle_size(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let radii: Vec<f64> = if opts.full() {
        vec![1e-3, 7e-4, 5e-4, 4e-4, 3.5e-4, 3e-4, 2.5e-4, 2e-4]
    } else {
        vec![1e-3, 7e-4, 5e-4, 4e-4, 3e-4]
    };
    let xs: Vec<f64> = radii.iter().map(|r| spec0.width_m / r).collect();
    let mut sweep = Sweep::new(
        "fig8",
        "Fig. 8: E and nu vs D0/R (BCC)",
        "D0/R [-]",
        1.0,
        "BCC, 10 mm cube, R from D0/R, E* 20 MPa, kn/ks 4.5, clamped grips, 1 % tension".into(),
    );
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (
                with_specimen(&spec0, |s| s.radius_m = s.width_m / x),
                law0.clone(),
                paper_test(0.01),
            )
        }));
    let ends = [xs[0], xs[xs.len() - 1]];
    push_lattice(&mut sweep, "BCC", &ends, |_| (spec0.clone(), law0.clone()));
    let threshold = reference::value("d0_over_r_threshold")?;
    sweep
        .markers_x
        .push((threshold, format!("paper: steady above D0/R = {threshold}")));
    let fin = sweep.series("BCC finite").expect("finite");
    let es: Vec<String> = fin
        .points
        .iter()
        .map(|p| {
            format!(
                "{:.1}: {:.3}",
                p.x,
                1e-6 * p.young_modulus_pa.unwrap_or(f64::NAN)
            )
        })
        .collect();
    sweep.findings.push(format!(
        "Finite E [MPa] by D0/R: {}. The clamped cube's sphere E stays above the infinite lattice's {:.3} MPa at every size: the grips restrain the lateral contraction over a length comparable with the 6 mm sphere, a boundary effect that does not vanish as R -> 0 at aspect ratio 1.",
        es.join(", "),
        1e-6 * sweep.series("BCC periodic").and_then(|p| p.points[0].young_modulus_pa).unwrap_or(f64::NAN)
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}

/// Fig. 9: E and ν vs aspect ratio L0/D0 (BCC, D0 = 10 mm).
pub fn fig9_aspect_ratio(opts: &StudyOptions, progress: &dyn Progress) -> Result<Sweep> {
    let start = Instant::now();
    let (spec0, law0) = paper_specimen();
    let xs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let mut sweep = Sweep::new(
        "fig9",
        "Fig. 9: E and nu vs aspect ratio L0/D0 (BCC)",
        "L0/D0 [-]",
        1.0,
        format!(
            "BCC, D0 = 10 mm, R = {} mm, E* 20 MPa, kn/ks 4.5, clamped grips, 1 % tension, 6 mm sphere at the centre",
            1e3 * opts.sweep_radius()
        ),
    );
    sweep
        .series
        .push(finite_series("BCC finite", &xs, progress, |x| {
            (
                with_specimen(&spec0, |s| {
                    s.radius_m = opts.sweep_radius();
                    s.length_m = x * s.width_m;
                }),
                law0.clone(),
                paper_test(0.01),
            )
        }));
    let ends = [1.0, 6.0];
    push_lattice(&mut sweep, "BCC", &ends, |_| (spec0.clone(), law0.clone()));
    let fin = sweep.series("BCC finite").expect("finite").clone();
    let per = sweep.series("BCC periodic").expect("periodic").points[0].clone();
    let (first, last) = (&fin.points[0], &fin.points[fin.points.len() - 1]);
    if let (Some(e6), Some(ep), Some(n6), Some(np)) = (
        last.young_modulus_pa,
        per.young_modulus_pa,
        last.poisson_ratio,
        per.poisson_ratio,
    ) {
        // A long specimen's centre is in uniaxial stress: its sphere
        // measurement approaches the infinite lattice, up to the free
        // surfaces a 10 mm width still has (D0/R = 20 in the quick run).
        sweep.checks.push(Check::new(
            "fig9: finite E at L0/D0 = 6 -> infinite lattice E (surface effect <= 5 %)",
            e6,
            ep,
            0.05,
        ));
        sweep.checks.push(Check::new(
            "fig9: finite nu at L0/D0 = 6 -> infinite lattice nu (surface effect <= 5 %)",
            n6,
            np,
            0.05,
        ));
    }
    sweep.findings.push(format!(
        "E falls from {:.3} MPa at L0/D0 = 1 to {:.3} MPa at 6 (infinite lattice {:.3}); nu rises from {:.4} to {:.4} ({:.4}): the aspect-ratio effect is the grip constraint fading from the measurement sphere, larger than the paper's 'minimal' at aspect 1.",
        1e-6 * first.young_modulus_pa.unwrap_or(f64::NAN),
        1e-6 * last.young_modulus_pa.unwrap_or(f64::NAN),
        1e-6 * per.young_modulus_pa.unwrap_or(f64::NAN),
        first.poisson_ratio.unwrap_or(f64::NAN),
        last.poisson_ratio.unwrap_or(f64::NAN),
        per.poisson_ratio.unwrap_or(f64::NAN),
    ));
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(sweep)
}
