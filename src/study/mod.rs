//! The paper's whole study (Ren, Cheng & Xu, Figs. 2–11) as sweeps. Each
//! sweep runs the same cases three ways: the periodic cell (the infinite
//! lattice, from the law's own tangent), the exact lattice theory, and the
//! finite gripped specimen measured as PFC measures it (sphere stress / grip
//! strain, eq. 2); the paper's stated values ride along as markers. Cases
//! of one sweep run in parallel (rayon); every number is computed here, none
//! is typed in (the paper's come from `reference/`).

pub mod design;
mod figs;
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
pub use figs::*;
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
    /// Particle radius of the finite sweep specimens \[m\].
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

pub use crate::sweep::{Check, FigureId, MidPlane, Point, Series, SeriesKind, Sweep};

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
        sweep.checks.push(Check::against(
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
