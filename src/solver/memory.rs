//! What a run will need, known before it is built: the particle and bond
//! counts from the box and the packing, the memory of the path the solver
//! will take, and the machine's available memory. A run that cannot fit is
//! refused (exit 2) with the numbers and what to do instead, rather than
//! aborting half-way in an allocation.

use super::{LinearSolver, SolverMethod, SolverOptions};
use crate::error::{Error, Result};
use crate::specimen::SpecimenParams;

/// Bytes per bond the solvers keep: reference data, physics, and one
/// response with its 12 × 12 Hessian (1,152 bytes), which every path forms
/// (the explicit path for its time-step bound).
const BYTES_PER_BOND: f64 = 1_400.0;
/// Bytes per particle: positions, displacements, rotations, velocities,
/// loads, incidence and measurement data.
const BYTES_PER_PARTICLE: f64 = 600.0;
/// Bytes per nonzero of a sparse factor or matrix (value and index).
const BYTES_PER_NONZERO: f64 = 12.0;

/// The estimate of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub particles: usize,
    pub bonds: usize,
    pub bytes: f64,
    /// The bytes of the iterative path, where the direct one was estimated.
    pub iterative_bytes: Option<f64>,
}

/// Memory of the static, direct path: the factor of the tangent, whose
/// nonzeros grow as N^{4/3} for these 3-D lattices (nested dissection),
/// ~200 N^{4/3} for BCC's 4 bonds per particle (measured: 155 at 5,488
/// particles, 178 at 39,366), in proportion to the bonds per particle, and
/// 2.4× for star terms (their two-hop couplings).
fn direct_bytes(particles: f64, bonds: f64, star: bool) -> f64 {
    let per = bonds / particles.max(1.0) / 4.0;
    let nnz = 200.0 * per * particles.powf(4.0 / 3.0) * if star { 2.4 } else { 1.0 };
    nnz * BYTES_PER_NONZERO + bonds * BYTES_PER_BOND + particles * BYTES_PER_PARTICLE
}

/// Memory of the iterative path at its peak: the tangent in 6 × 6 blocks
/// (double precision), its single-precision copy on the V-cycle's finest
/// level, the smoothed prolongation and the coarse levels (single
/// precision; no bond's Hessian is held), per bond as measured in peak
/// resident memory on BCC cubes of 27 to 79 cells, and up to 4.2× that
/// with a star term's two-hop couplings (`bench --volumetric --linear cg`;
/// both in BENCHMARKS.md).
fn iterative_bytes(particles: f64, bonds: f64, star: bool) -> f64 {
    ITERATIVE_BYTES_PER_BOND * bonds * if star { 4.2 } else { 1.0 } + particles * BYTES_PER_PARTICLE
}

const ITERATIVE_BYTES_PER_BOND: f64 = 2_000.0;

/// The static solver's choice of linear path under `linear = "auto"`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearChoice {
    pub direct: bool,
    /// The prediction behind it, in words (the run summary states it).
    pub reason: String,
}

/// Predicted seconds of a direct static solve of one load step (symbolic
/// and numeric factorisation, a few back-substitutions, and the converged
/// state's stability check, a second factorisation) of a BCC-like
/// specimen: N^1.55, fitted to `bench --cells 6,10,14,20 --linear direct`
/// on 2 cores, and 5× with a star term (`bench --volumetric`: more fill
/// from the two-hop couplings). The fit and its data: BENCHMARKS.md,
/// "Where `auto` switches".
fn direct_seconds(particles: f64, bonds: f64, star: bool) -> f64 {
    let per = bonds / particles.max(1.0) / 3.6;
    DIRECT_S_AT_PAPER_CUBE * per * (particles / 5488.0).powf(1.55) * if star { 5.0 } else { 1.0 }
}

/// Predicted seconds of an iterative static solve of one load step: about
/// linear in the bonds (multigrid keeps the iterations flat), and 15× with
/// a star term (more blocks, and several times the CG iterations).
/// Its seconds per bond are fitted at the scale of the direct path's
/// prediction ([`direct_seconds`]), from the two paths run alternately on
/// the same cubes (BENCHMARKS.md, "Where `auto` switches"), so that the
/// comparison `auto` makes is between two predictions of one scale.
fn iterative_seconds(bonds: f64, star: bool) -> f64 {
    ITERATIVE_S_PER_BOND * bonds * if star { 15.0 } else { 1.0 }
}

const DIRECT_S_AT_PAPER_CUBE: f64 = 1.0;
const ITERATIVE_ADVANTAGE: f64 = 1.25;
const ITERATIVE_S_PER_BOND: f64 = 1.6e-5;

/// The largest |strain| up to which `auto` takes the iterative path as soon
/// as it is predicted `ITERATIVE_ADVANTAGE` times faster. Beyond it the
/// tangent's modes softened by the prestress (as ε²: −1.3e-6 of the largest
/// diagonal at 2 %, BENCHMARKS.md "Large strains") pass the stability shift,
/// the iterative path meets indefinite tangents and solves them by MINRES,
/// which can fail where the direct path's LDLᵀ converges (a BCC strip of
/// 100 × 10 × 10 mm, R = 0.5 mm, 11,000 spheres, at 25 % sliding tension:
/// the direct path converges, the iterative one stops with MINRES short of
/// its tolerance, and redoing the step by factorisation from its start
/// diverged too, so a fallback would not have saved it). There the margin
/// is `LARGE_STRAIN_ADVANTAGE`: a robustness margin, not a speed one, set
/// so that the crossover stays at ~11,000 BCC spheres whatever the
/// iterative path's speed (it scales with `ITERATIVE_S_PER_BOND`).
const LARGE_STRAIN: f64 = 0.02;
const LARGE_STRAIN_ADVANTAGE: f64 = 4.7;

/// The linear path `linear = "auto"` takes for a run to `largest_strain`:
/// the direct factorisation unless the iterative path is predicted at
/// least `ITERATIVE_ADVANTAGE` times faster (`LARGE_STRAIN_ADVANTAGE`
/// beyond `LARGE_STRAIN`), or the factor would not fit in half the
/// available memory, or the free unknowns exceed `direct_limit_dofs`. With
/// these fits the iterative path is taken from ~1,000 BCC spheres at small
/// strain, and from smaller sizes for FCC and HCP, whose factors fill
/// more; at large strain from ~11,000 BCC spheres. The small margin keeps
/// the exact factorisation where the two are close (6 cells).
pub fn choose_linear(
    particles: usize,
    bonds: usize,
    star: bool,
    largest_strain: f64,
    options: &SolverOptions,
) -> LinearChoice {
    let (n, b) = (particles as f64, bonds as f64);
    let (td, ti) = (direct_seconds(n, b, star), iterative_seconds(b, star));
    let bytes = direct_bytes(n, b, star);
    let avail = available_memory_bytes();
    let fits = avail.is_none_or(|a| bytes <= 0.5 * a);
    let within = 6 * particles <= options.direct_limit_dofs;
    let large = largest_strain.abs() > LARGE_STRAIN;
    let margin = if large {
        LARGE_STRAIN_ADVANTAGE
    } else {
        ITERATIVE_ADVANTAGE
    };
    let direct = td <= margin * ti && fits && within;
    let reason = format!(
        "auto: predicted direct {td:.2} s and {} vs iterative {ti:.2} s and {}{}",
        gib(bytes),
        gib(iterative_bytes(n, b, star)),
        if !within {
            format!(", above direct_limit_dofs = {}", options.direct_limit_dofs)
        } else if large && direct && td > ITERATIVE_ADVANTAGE * ti {
            format!(
                "; direct at a strain of {:.1} %: beyond {:.0} % the iterative path is the less robust one",
                100.0 * largest_strain.abs(),
                100.0 * LARGE_STRAIN
            )
        } else if !fits {
            ", the factor would not fit in half the available memory".to_string()
        } else {
            String::new()
        }
    );
    LinearChoice { direct, reason }
}

/// The estimate for a run of `params` with `options` to `largest_strain` (`star`: the law has
/// a star term).
pub fn estimate(
    params: &SpecimenParams,
    options: &SolverOptions,
    star: bool,
    largest_strain: f64,
) -> Estimate {
    let (n, b) = params.estimated_counts();
    let (nf, bf) = (n as f64, b as f64);
    let explicit = nf * BYTES_PER_PARTICLE + bf * BYTES_PER_BOND;
    let direct = match options.linear {
        LinearSolver::Direct => true,
        LinearSolver::Cg => false,
        LinearSolver::Auto => choose_linear(n, b, star, largest_strain, options).direct,
    };
    let (bytes, iterative) = match options.method {
        SolverMethod::Explicit => (explicit, None),
        SolverMethod::Static if direct => (
            direct_bytes(nf, bf, star),
            Some(iterative_bytes(nf, bf, star)),
        ),
        SolverMethod::Static => (iterative_bytes(nf, bf, star), None),
    };
    Estimate {
        particles: n,
        bonds: b,
        bytes,
        iterative_bytes: iterative,
    }
}

use crate::machine::{available_memory_bytes, gib};

/// Whether the static solver's stability check of a run of `params` fits
/// beside the explicit run's own arrays (its iterative path, within half
/// the available memory): the explicit solver's equilibria get the static
/// verdict where it does.
pub fn stability_check_fits(params: &SpecimenParams, options: &SolverOptions, star: bool) -> bool {
    let (n, b) = params.estimated_counts();
    let bytes = iterative_bytes(n as f64, b as f64, star);
    bytes <= crate::machine::CHECK_ABOVE_BYTES
        || available_memory_bytes().is_none_or(|avail| bytes <= 0.5 * avail)
        || options.method == SolverMethod::Static
}

/// Refuses a run whose estimate exceeds 90 % of the available memory,
/// naming the particle count, the estimate and the memory, and the way
/// out: the iterative solver where it would fit, else LAMMPS under MPI
/// from the generated input.
pub fn check(
    params: &SpecimenParams,
    options: &SolverOptions,
    star: bool,
    largest_strain: f64,
) -> Result<Estimate> {
    let e = estimate(params, options, star, largest_strain);
    if e.bytes <= crate::machine::CHECK_ABOVE_BYTES {
        return Ok(e);
    }
    let Some(avail) = available_memory_bytes() else {
        return Ok(e);
    };
    if e.bytes <= 0.9 * avail {
        return Ok(e);
    }
    let advice = match e.iterative_bytes {
        Some(it) if it <= 0.9 * avail => format!(
            "the iterative solver would need about {}: set `linear = \"cg\"` in [solver]",
            gib(it)
        ),
        _ => "a smaller box (specimen.length_m, specimen.width_m) or a larger radius, or LAMMPS under MPI on a cluster from the generated input (`rubberdem generate FILE`, README: Peers)".to_string(),
    };
    Err(Error::invalid(
        "specimen (length_m, width_m, radius_m)",
        format!(
            "about {} particles and {} bonds",
            e.particles, e.bonds
        ),
        &format!(
            "a run that fits in memory: this one needs about {} with the {} solver, the machine has {} available; {advice}",
            gib(e.bytes),
            match options.method {
                SolverMethod::Explicit => "explicit",
                SolverMethod::Static if e.iterative_bytes.is_some() => "direct static",
                SolverMethod::Static => "iterative static",
            },
            gib(avail)
        ),
    ))
}
