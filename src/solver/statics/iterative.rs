//! The iterative path of the static solver: the kept tangent (its
//! multigrid hierarchy and gear modes), refreshed under the kept hierarchy
//! while that pays (a lagged preconditioner), and each Newton correction by
//! CG, or by MINRES once CG met a softened mode, to the relative residual
//! [`correction_tolerance`] sets.

use super::{Linear, StaticSolver, NONE};
use crate::error::{Error, Result};
use crate::solver::block_tangent::{self, BlockTangent, PinnedModes};
use crate::solver::multigrid::{self, BlockCsr, CgOutcome};
use crate::solver::{State, System};
use std::time::Instant;

/// The iterative path: the block pattern of the tangent, the bond graph's
/// two-colouring (bipartite lattices: computed once, it does not change with
/// the state) and the kept tangent.
pub(super) struct IterativePath {
    pub(super) tangent: BlockTangent,
    pub(super) sublattice: Option<Vec<i8>>,
    /// Boxed: the hierarchy's finest level is held inline (its matrix,
    /// smoother and prolongation), hundreds of bytes beside the direct
    /// variant's pointer.
    pub(super) kept: Option<Box<Iterative>>,
    /// A softened mode was met: check the equilibrium.
    pub(super) indefinite_met: bool,
}

/// The iterative path's kept tangent: its multigrid hierarchy (whose finest
/// level is the tangent itself, pinned and shifted by `shift` · `max_diag`)
/// and the gear modes projected out of every correction.
pub(super) struct Iterative {
    pub(super) hierarchy: multigrid::Hierarchy,
    pub(super) gears: Vec<Vec<f64>>,
    pub(super) shift: f64,
    pub(super) max_diag: f64,
    /// After CG met a softened mode: the tangent itself (pinned, floppy
    /// shift), which MINRES solves with, the hierarchy being that of its
    /// copy shifted to definiteness.
    indefinite: Option<Box<BlockCsr>>,
    /// CG iterations of the first correction with this hierarchy, and of
    /// the last: how much a lagged hierarchy has lost.
    first_iterations: Option<usize>,
    last_iterations: usize,
}

impl Iterative {
    /// Whether a refreshed tangent can keep this hierarchy's coarse levels
    /// (a lagged preconditioner): not with one level, whose solver
    /// factorised its matrix, nor on the indefinite path, whose hierarchy
    /// is of a shifted copy.
    pub(super) fn can_lag(&self) -> bool {
        self.indefinite.is_none() && self.hierarchy.can_lag()
    }
}

/// A tangent refresh keeps the hierarchy (lagged preconditioner) while a
/// correction with it takes at most this many times the iterations of its
/// first correction; past that the hierarchy is rebuilt with the tangent.
const LAG_ITERATION_GROWTH: f64 = 1.5;

/// Relative residual of each inexact Newton correction on the iterative
/// path with a tangent just evaluated, and the tightest of the others.
const CG_TOLERANCE: f64 = 1e-3;

/// Under a kept tangent the outer iteration contracts linearly, at the
/// rate the tangent's age sets (about 0.02 a step on the paper's cube at
/// 1 %: the tangent of the predictor, whose bonds are 1 % off the
/// equilibrium's), and a correction solved much tighter than that rate is
/// work the next residual throws away (Eisenstat & Walker's forcing term).
/// So a correction under a kept tangent is solved to this fraction of the
/// last contraction, within [`CG_TOLERANCE`, [`loosest_tolerance`]].
/// Measured on the paper's cube: the same six Newton steps and the same
/// contraction per step (0.017–0.021), CG iterations 46 → 36.
const FORCING_FRACTION: f64 = 0.5;

/// The loosest correction under a kept tangent, for tests to at most
/// [`LOOSEST_AT_STRAIN`]; beyond it [`loosest_tolerance`] tightens it.
const LOOSEST_CG_TOLERANCE: f64 = 1e-2;
const LOOSEST_AT_STRAIN: f64 = 0.01;

/// The loosest relative residual of a correction under a kept tangent in
/// a test to `largest_strain`: [`LOOSEST_CG_TOLERANCE`] up to
/// [`LOOSEST_AT_STRAIN`], scaled down in proportion beyond it, to
/// [`CG_TOLERANCE`] at most. A correction's error sits in the soft modes,
/// the hinges of edge particles among them, which the prestress stiffens
/// at the predictor and which are floppy at the equilibrium; their loads
/// grow with the deformation, and under loose corrections they decay
/// slowly, so the contraction decays (0.019, 0.029, 0.033, 0.085, 0.177,
/// 0.222 on a BCC cube of 341 spheres at +10 % in one sliding step; the
/// direct path's stays at 0.02 with the same tangent) until a refresh pins
/// them with their loads, which then stay (ratio 1.8e-10, ν 1.2e-8 from
/// the direct path's, ν_y and ν_z 1.6e-8 apart). Measured on the
/// large-strain sweep of cubes of 341 and 855 spheres (66 pairs, ±2 … 10 %,
/// BENCHMARKS.md): a cap of 10⁻² leaves that pair at 1.2e-8; 3·10⁻³ at
/// every strain, all within 6.9e-9 (the paper's cube 54 → 59 CG
/// iterations); 10⁻³, within 2.0e-9 (68). Scaled with the strain, all
/// within 5.0e-9 for 9 % more CG iterations over the sweep (9,375 →
/// 10,226; on `bench`'s cubes 3.9e-9 → 3.5e-9, 9,909 → 10,879), and the
/// paper's tests (1 %) and `bench` keep their iterations and bits.
pub(super) fn loosest_tolerance(largest_strain: f64) -> f64 {
    let scale = (LOOSEST_AT_STRAIN / largest_strain.abs()).min(1.0);
    (LOOSEST_CG_TOLERANCE * scale).max(CG_TOLERANCE)
}

/// Relative residual of the first correction of each solve (a load step),
/// the largest one. Its error is not only a slower outer iteration: it
/// breaks the specimen's symmetry, and at second order loads the hinge of
/// an edge particle (a local floppy mode, pinned: no first-order stiffness),
/// which no later Newton step can see or remove. Measured on a 6-cell BCC
/// cube at +5 % in one step: with the first correction to 1e-3 the moment
/// about the hinge of the particle at (1.0, 0.3, 0.3) mm became 1.6e-6
/// after it (1e-16 on the direct path) and the ratio stalled at 1.016e-10
/// against 1e-10; no tighter later correction (1e-5 … 1e-11) moved it. To
/// 1e-4, one of 18 cubes (+10 % in two steps) ended on the wrong branch,
/// refused as unstable; to 1e-5, all 18 (±2 … 10 %, 1–5 steps, both grips)
/// reach the direct path's E within 6e-11. It is not enough everywhere: a
/// wider sweep (72 pairs, BENCHMARKS.md "Large strains") still stalls at
/// −10 % with clamped grips, the same mechanism. Under the distance-two
/// aggregates of the finest level (`multigrid::coarsen`) 1e-5 left the
/// slender strip of `the_stability_verdict_depends_on_the_state_not_on_the_path_to_it`
/// at −1 % (a soft mode, near buckling) 4e-8 from the direct path's ν,
/// over the 1e-8 the tests allow; 1e-6 reaches it, for four more CG
/// iterations on the paper's cube (15 → 19 in its first correction).
const FIRST_CG_TOLERANCE: f64 = 1e-6;

/// The Krylov iterations one Newton correction may take before the
/// iterative path gives up with an error naming the remedy. Multigrid
/// keeps a correction under a hundred iterations on every specimen
/// measured (BENCHMARKS.md, large-strain sweep and the slender strip), so
/// hundreds mean a preconditioner that does not work on this tangent (e.g.
/// a smoother whose spectral bound came out low); a cap that grows with
/// the unknowns would let such a solve run for hours at a million spheres
/// instead of failing.
const MAX_KRYLOV_ITERATIONS: usize = 500;

/// The largest shift (× the largest diagonal) the iterative path puts on
/// an indefinite tangent's copy to precondition MINRES with: a tangent that
/// is still not positive with it has a strongly negative mode.
const MAX_PRECONDITIONER_SHIFT: f64 = 1e-2;

/// The relative residual of a Newton correction on the iterative path:
/// the first of a load step (`iteration` 0) to [`FIRST_CG_TOLERANCE`], one
/// with a tangent just evaluated (`fresh`) to [`CG_TOLERANCE`], and one
/// under a kept tangent to [`FORCING_FRACTION`] of the last contraction
/// (`ratio` / `prev_ratio`) within [`CG_TOLERANCE`, `loosest`] (see
/// [`loosest_tolerance`]).
pub(super) fn correction_tolerance(
    iteration: usize,
    fresh: bool,
    ratio: f64,
    prev_ratio: f64,
    loosest: f64,
) -> f64 {
    if iteration == 0 {
        FIRST_CG_TOLERANCE
    } else if fresh {
        CG_TOLERANCE
    } else {
        (FORCING_FRACTION * ratio / prev_ratio).clamp(CG_TOLERANCE, loosest)
    }
}

impl StaticSolver {
    /// The iterative path's tangent in `state`, assembled into blocks with
    /// its local floppy modes pinned (as the direct path pins them), and
    /// its largest free diagonal and the modes pinned.
    fn block_tangent(&self, system: &System, state: &State) -> (BlockCsr, f64, PinnedModes) {
        let Linear::Iterative(it) = &self.linear else {
            unreachable!("iterative path")
        };
        let mut a = it.tangent.assemble(system, state, self.ell, &self.fixed);
        let pinned = block_tangent::pin_local_floppy_modes(&mut a, &self.fixed);
        let max_diag = block_tangent::max_free_diagonal(&a, &self.fixed);
        (a, max_diag, pinned)
    }

    /// Whether the iterative path met an indefinite tangent in this solve.
    pub(super) fn indefinite_met(&self) -> bool {
        matches!(&self.linear, Linear::Iterative(it) if it.indefinite_met)
    }

    /// The iterative path's counterpart of a factorisation: the tangent in
    /// `state` with its multigrid hierarchy and the gear modes it confirms,
    /// kept and reused by the following Newton steps while they still
    /// contract fast (modified Newton, as the direct path reuses its
    /// factor).
    pub(super) fn prepare_iterative(&mut self, system: &System, state: &State, shift: f64) {
        let setup = Instant::now();
        if let Linear::Iterative(it) = &mut self.linear {
            it.kept = None; // its memory back before the next is built
        }
        let (a, max_diag, pinned) = self.finished_tangent(system, state, shift);
        self.pinned = pinned;
        self.keep_shifted(system, a, shift, max_diag);
        self.setup_s += setup.elapsed().as_secs_f64();
    }

    /// The pinned tangent in `state` with `shift` · its largest free
    /// diagonal on the free diagonal and identity rows for the prescribed
    /// unknowns, the iteration matrix of the iterative path; and that
    /// largest diagonal, and the modes pinned.
    fn finished_tangent(
        &self,
        system: &System,
        state: &State,
        shift: f64,
    ) -> (BlockCsr, f64, PinnedModes) {
        let (mut a, max_diag, pinned) = self.block_tangent(system, state);
        block_tangent::finish(&mut a, &self.fixed, shift * max_diag, max_diag);
        (a, max_diag, pinned)
    }

    /// The gear modes `a` (with σ on its free diagonal) confirms.
    fn gear_modes_of(&self, a: &BlockCsr, sigma: f64) -> Vec<Vec<f64>> {
        let Linear::Iterative(it) = &self.linear else {
            unreachable!("iterative path")
        };
        multigrid::gear_modes(it.sublattice.as_deref(), &self.fixed, a, sigma)
    }

    /// A stale kept tangent refreshed: the tangent in `state` evaluated
    /// and pinned again, with its gear modes, under the kept hierarchy's
    /// coarse levels (a lagged preconditioner: the refreshed tangent is
    /// what CG solves with; the coarse levels only set how fast). The whole
    /// hierarchy is rebuilt instead when the lagged one has lost more than
    /// `LAG_ITERATION_GROWTH` in iterations, when it is one level, or on the
    /// indefinite path (MINRES, whose hierarchy is of a shifted copy).
    /// Returns whether the hierarchy was rebuilt. (A rebuild is a large part
    /// of a big run, and a refresh under the kept hierarchy gives the same
    /// CG iterations, E and ν: BENCHMARKS.md.)
    pub(super) fn refresh_iterative(&mut self, system: &System, state: &State) -> bool {
        let Linear::Iterative(path) = &self.linear else {
            unreachable!("iterative path")
        };
        let it = path.kept.as_ref().expect("kept");
        let lag_pays = it.first_iterations.is_some_and(|first| {
            it.last_iterations as f64 <= LAG_ITERATION_GROWTH * first.max(1) as f64
        });
        if !it.can_lag() || !lag_pays {
            self.prepare_iterative(system, state, self.options.floppy_shift);
            return true;
        }
        self.refresh_lagged(system, state);
        false
    }

    /// The kept tangent replaced by the tangent in `state` under the kept
    /// hierarchy's coarse levels, which must be able to lag.
    pub(super) fn refresh_lagged(&mut self, system: &System, state: &State) {
        let setup = Instant::now();
        let Linear::Iterative(path) = &self.linear else {
            unreachable!("iterative path")
        };
        let shift = path.kept.as_ref().expect("kept").shift;
        let Linear::Iterative(path) = &mut self.linear else {
            unreachable!("iterative path")
        };
        let mut kept = path.kept.take().expect("kept");
        let mut max_diag = 0.0;
        let mut pinned = PinnedModes::new();
        kept.hierarchy.refresh_finest(|| {
            let (a, diag, pins) = self.finished_tangent(system, state, shift);
            max_diag = diag;
            pinned = pins;
            a
        });
        self.pinned = pinned;
        kept.gears = self.gear_modes_of(kept.hierarchy.matrix(), shift * max_diag);
        kept.max_diag = max_diag;
        if let Linear::Iterative(path) = &mut self.linear {
            path.kept = Some(kept);
        }
        self.setup_s += setup.elapsed().as_secs_f64();
    }

    /// One Newton correction with the kept tangent by conjugate gradients
    /// preconditioned by its multigrid hierarchy (the gear modes projected
    /// out), to a relative residual of `rel_tol`: an inexact Newton step,
    /// so the outer iteration converges linearly at about that rate while
    /// every residual stays exact.
    ///
    /// A search direction of non-positive curvature says that the tangent
    /// at this iterate is indefinite, not that the specimen is unstable: an
    /// iterate on the way to a stable equilibrium can be (compression with
    /// sliding grips, measured: a Rayleigh quotient of −1.8e-5 of the
    /// largest diagonal in the first Newton step of a 10-cell BCC cube at
    /// −10 %, which the direct path solves). So the correction goes on as
    /// the direct path's LDLᵀ does: MINRES with the tangent itself,
    /// preconditioned by the hierarchy of its copy shifted to definiteness
    /// (four times the quotient, at least the stability shift; ten times
    /// more while the preconditioner is not positive), and the equilibrium
    /// it converges to is checked for stability at the end
    /// ([`Self::check_stability_iteratively`]), the direct path's
    /// criterion. Only a tangent that no shift up to `MAX_PRECONDITIONER_SHIFT`
    /// makes definite is refused at once, with its Rayleigh quotient.
    pub(super) fn iterative_step(
        &mut self,
        system: &System,
        rhs: &[f64],
        rel_tol: f64,
    ) -> Result<Vec<f64>> {
        let b = self.pad(rhs);
        loop {
            let Linear::Iterative(path) = &mut self.linear else {
                unreachable!("iterative path")
            };
            let it = path.kept.as_mut().expect("prepared");
            let mut x = vec![0.0; b.len()];
            // Ok(iterations), or Err(the shift the preconditioner needs
            // next, with the evidence that it needs one).
            let attempt = if let Some(tangent) = &it.indefinite {
                multigrid::minres(
                    tangent,
                    &it.hierarchy,
                    &it.gears,
                    &b,
                    &mut x,
                    rel_tol,
                    MAX_KRYLOV_ITERATIONS,
                )?
                .ok_or_else(|| {
                    (
                        10.0 * it.shift,
                        format!(
                            "shifted by {:.1e} of its largest diagonal it is still not positive",
                            it.shift
                        ),
                    )
                })
            } else {
                match multigrid::pcg(
                    &it.hierarchy,
                    &it.gears,
                    &b,
                    &mut x,
                    rel_tol,
                    MAX_KRYLOV_ITERATIONS,
                )? {
                    CgOutcome::Converged(its) => Ok(its),
                    CgOutcome::NegativeCurvature {
                        rayleigh,
                        iterations,
                    } => {
                        self.cg_iterations += iterations;
                        let quotient = (rayleigh - it.shift * it.max_diag) / it.max_diag;
                        let shift = (-4.0 * quotient).max(self.options.stability_shift);
                        Err((
                            shift,
                            format!("conjugate gradients found a direction whose stiffness (Rayleigh quotient) is {quotient:.3e} of the largest diagonal"),
                        ))
                    }
                }
            };
            let (next_shift, evidence) = match attempt {
                Ok(its) => {
                    self.cg_iterations += its;
                    it.first_iterations.get_or_insert(its);
                    it.last_iterations = its;
                    return Ok(self.unpad(&x));
                }
                Err(need) => need,
            };
            if next_shift > MAX_PRECONDITIONER_SHIFT {
                return Err(Error::UnstableLattice(format!(
                    "the tangent stiffness is indefinite beyond any preconditioner: {evidence}, and no shift up to {MAX_PRECONDITIONER_SHIFT:.0e} of the largest diagonal makes it positive: the specimen has a mode of negative stiffness under this load (buckling or a mechanism)"
                )));
            }
            path.indefinite_met = true;
            // The hierarchy rebuilt on a shifted copy; the tangent itself
            // (pinned, floppy shift) kept as MINRES's operator.
            let setup = Instant::now();
            let it = path.kept.take().expect("prepared");
            let max_diag = it.max_diag;
            let tangent = match it.indefinite {
                Some(tangent) => tangent,
                None => Box::new(it.hierarchy.into_matrix()),
            };
            // Either way the tangent carries the floppy shift (CG's kept
            // matrix is prepared with it, MINRES's operator is that matrix).
            let mut a = BlockCsr::clone(&tangent);
            block_tangent::shift(
                &mut a,
                &self.fixed,
                (next_shift - self.options.floppy_shift) * max_diag,
            );
            self.keep_shifted(system, a, next_shift, max_diag);
            if let Linear::Iterative(path) = &mut self.linear {
                path.kept.as_mut().expect("kept").indefinite = Some(tangent);
            }
            self.setup_s += setup.elapsed().as_secs_f64();
        }
    }

    /// The multigrid hierarchy of the pinned tangent `a` plus σ on its free
    /// diagonal (already added), and the gear modes it confirms.
    fn hierarchy(
        &self,
        system: &System,
        a: BlockCsr,
        sigma: f64,
    ) -> (multigrid::Hierarchy, Vec<Vec<f64>>) {
        let Linear::Iterative(it) = &self.linear else {
            unreachable!("iterative path")
        };
        let sublattice = it.sublattice.as_deref();
        let gears = self.gear_modes_of(&a, sigma);
        let m = multigrid::Hierarchy::new(
            a,
            &system.specimen.positions,
            &self.fixed,
            self.ell,
            sublattice,
        );
        (m, gears)
    }

    /// Keeps a hierarchy of `a`, the pinned tangent with `shift` · max diag
    /// already on it, as the iterative path's "factor".
    fn keep_shifted(&mut self, system: &System, a: BlockCsr, shift: f64, max_diag: f64) {
        let (hierarchy, gears) = self.hierarchy(system, a, shift * max_diag);
        self.multigrid_levels = hierarchy.sizes().len();
        let Linear::Iterative(it) = &mut self.linear else {
            unreachable!("iterative path")
        };
        it.kept = Some(Box::new(Iterative {
            hierarchy,
            gears,
            shift,
            max_diag,
            indefinite: None,
            first_iterations: None,
            last_iterations: 0,
        }));
    }

    /// A vector over the free unknowns, padded with zeros to six per
    /// particle (the block matrices' unknowns).
    fn pad(&self, free: &[f64]) -> Vec<f64> {
        self.free_index
            .iter()
            .map(|&f| if f == NONE { 0.0 } else { free[f as usize] })
            .collect()
    }

    /// The free unknowns of a padded vector.
    fn unpad(&self, padded: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.nfree];
        for (&f, &v) in self.free_index.iter().zip(padded) {
            if f != NONE {
                out[f as usize] = v;
            }
        }
        out
    }
}
