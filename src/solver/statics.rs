//! Implicit statics: equilibrium by Newton's method on the total bond
//! energy, with prescribed degrees of freedom eliminated. The tangent is the
//! energy's Hessian in the incremental-rotation chart (symmetric), factorised
//! by sparse Cholesky (the direct path) or preconditioned by multigrid (the
//! iterative path), and reused while it still converges fast (modified
//! Newton), refreshed when it does not.

use super::block_tangent::{self, BlockTangent, PinnedModes};
use super::direct::Direct;
use super::multigrid::{self, BlockCsr, CgOutcome};
use super::{LinearSolver, SolverOptions, State, System};
use crate::error::{Error, Result};
use crate::law::BondLoad;
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use serde::Serialize;

mod verdict;

/// A prescribed unknown's place in the free numbering: none.
pub(super) const NONE: u32 = u32::MAX;

/// Convergence record of one static solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SolveStats {
    pub iterations: usize,
    /// Tangent factorisations (direct) or multigrid hierarchies built
    /// (iterative).
    pub factorizations: usize,
    /// Tangent stiffness evaluations: one per factorisation, and on the
    /// iterative path also those refreshed under a kept hierarchy.
    pub tangents: usize,
    /// Final unbalanced-force ratio (mean unbalanced / mean bond force),
    /// without the loads on pinned modes.
    pub unbalanced_ratio: f64,
    /// The loads on the pinned local floppy modes alone, as a ratio of the
    /// same kind: the pins' reactions, which no Newton correction can
    /// remove (a pinned mode has no stiffness to first order) and which
    /// the convergence test leaves out as it leaves out the grips'. At
    /// most [`MAX_PINNED_RATIO`].
    pub pinned_ratio: f64,
}

/// A static solver for one system and one set of prescribed degrees of
/// freedom (6 per particle: u_x, u_y, u_z, θ_x, θ_y, θ_z).
pub struct StaticSolver {
    options: SolverOptions,
    /// Rotation scale ℓ: the unknowns are (u, ℓ θ).
    ell: f64,
    fixed: Vec<bool>,
    free_index: Vec<u32>,
    nfree: usize,
    linear: Linear,
    /// Why the linear path was taken.
    linear_reason: String,
    /// Conjugate-gradient iterations so far (iterative path).
    pub cg_iterations: usize,
    /// Levels of the last multigrid hierarchy (iterative path).
    pub multigrid_levels: usize,
    /// The local floppy modes the current tangent pinned.
    pinned: PinnedModes,
}

/// The linear path of the Newton corrections, with what only it needs.
enum Linear {
    Direct(Box<Direct>),
    Iterative(IterativePath),
}

/// The iterative path: the block pattern of the tangent, the bond graph's
/// two-colouring (bipartite lattices: computed once, it does not change with
/// the state) and the kept tangent.
struct IterativePath {
    tangent: BlockTangent,
    sublattice: Option<Vec<i8>>,
    /// Boxed: the hierarchy's finest level is held inline (its matrix,
    /// smoother and prolongation), hundreds of bytes beside the direct
    /// variant's pointer.
    kept: Option<Box<Iterative>>,
    /// A softened mode was met: check the equilibrium.
    indefinite_met: bool,
}

/// The iterative path's kept tangent: its multigrid hierarchy (whose finest
/// level is the tangent itself, pinned and shifted by `shift` · `max_diag`)
/// and the gear modes projected out of every correction.
struct Iterative {
    hierarchy: multigrid::Hierarchy,
    gears: Vec<Vec<f64>>,
    shift: f64,
    max_diag: f64,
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
    fn can_lag(&self) -> bool {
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
/// last contraction, within [`CG_TOLERANCE`, `LOOSEST_CG_TOLERANCE`].
/// Measured on the paper's cube: the same six Newton steps and the same
/// contraction per step (0.017–0.021), CG iterations 46 → 36.
const FORCING_FRACTION: f64 = 0.5;
const LOOSEST_CG_TOLERANCE: f64 = 1e-2;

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
/// −10 % with clamped grips, the same mechanism.
const FIRST_CG_TOLERANCE: f64 = 1e-5;

/// The Krylov iterations one Newton correction may take before the
/// iterative path gives up with an error naming the remedy. Multigrid
/// keeps a correction at 4–71 iterations on every specimen measured (at
/// most 30 in the large-strain sweep of BENCHMARKS.md; 71 on the slender
/// 100 × 10 × 10 mm strip at 15 %), so hundreds mean a preconditioner
/// that does not work on this tangent (e.g. a smoother whose spectral
/// bound came out low); the cap before this one, 20 × the unknowns, let
/// such a solve run for hours at a million spheres (1.3 s an iteration)
/// instead of failing.
const MAX_KRYLOV_ITERATIONS: usize = 500;

/// The largest shift (× the largest diagonal) the iterative path puts on
/// an indefinite tangent's copy to precondition MINRES with: a tangent that
/// is still not positive with it has a strongly negative mode.
const MAX_PRECONDITIONER_SHIFT: f64 = 1e-2;

/// The largest load the pinned local floppy modes may carry, as a ratio
/// of the unbalanced-force ratio's kind (mean over the particles over the
/// mean bond force). A pinned mode (the hinge of an edge particle with two
/// bonds, the twist of one with a single bond) has no stiffness to first
/// order: a load on it is second order in the deformation, and no Newton
/// correction can remove it. Measured: up to 1.1e-10 on a slender strip
/// (100 × 10 × 10 mm, BCC, R = 0.5 mm, sliding grips) at 25 % tension, on
/// its edge particles' hinges, where the ratio stalled at 1.1e-10 on both
/// paths before the convergence test left these loads out; 0 in an exactly
/// symmetric state. A reaction beyond 1e-6 of the mean bond force would
/// move E and ν at the 1e-6 level, and would mean the mechanism really is
/// driven: then the state is no static equilibrium and the solve says so.
pub const MAX_PINNED_RATIO: f64 = 1e-6;

impl StaticSolver {
    /// Sets up the linear path: the sparsity pattern and its symbolic
    /// factorisation (direct), or the block pattern (iterative);
    /// `largest_strain` is the largest |strain| the solver will be asked
    /// to reach (`auto`'s choice depends on it).
    pub fn new(
        system: &System,
        fixed: Vec<bool>,
        options: &SolverOptions,
        largest_strain: f64,
    ) -> Result<Self> {
        options.validate()?;
        let n = system.specimen.len();
        assert_eq!(fixed.len(), 6 * n);
        let mut free_index = vec![NONE; 6 * n];
        let mut nfree = 0usize;
        for (k, f) in fixed.iter().enumerate() {
            if !f {
                free_index[k] = nfree as u32;
                nfree += 1;
            }
        }
        let (direct, linear_reason) = match options.linear {
            LinearSolver::Direct => (true, "set in [solver] linear".to_string()),
            LinearSolver::Cg => (false, "set in [solver] linear".to_string()),
            LinearSolver::Auto => {
                let choice = super::memory::choose_linear(
                    system.specimen.len(),
                    system.specimen.bonds.len(),
                    system.law.star_term().is_some(),
                    largest_strain,
                    options,
                );
                (choice.direct, choice.reason)
            }
        };
        let linear = if direct {
            Linear::Direct(Box::new(Direct::new(system, &free_index, nfree)?))
        } else {
            let ends: Vec<[u32; 2]> = system
                .specimen
                .bonds
                .iter()
                .map(|b| [b.i.index() as u32, b.j.index() as u32])
                .collect();
            Linear::Iterative(IterativePath {
                tangent: BlockTangent::new(system),
                sublattice: multigrid::sublattices(n, &ends),
                kept: None,
                indefinite_met: false,
            })
        };
        let ell = if options.rotation_scale_m > 0.0 {
            options.rotation_scale_m
        } else {
            system.specimen.radius()
        };
        Ok(StaticSolver {
            options: options.clone(),
            ell,
            fixed,
            free_index,
            nfree,
            linear,
            linear_reason,
            cg_iterations: 0,
            multigrid_levels: 0,
            pinned: PinnedModes::new(),
        })
    }

    /// "direct" or "cg": the path this solver's linear systems take.
    pub fn linear_path(&self) -> &'static str {
        match self.linear {
            Linear::Direct(_) => "direct",
            Linear::Iterative(_) => "cg",
        }
    }

    /// Why that path was taken (`[solver] linear`, or auto's prediction).
    pub fn linear_reason(&self) -> &str {
        &self.linear_reason
    }

    pub fn free_dofs(&self) -> usize {
        self.nfree
    }

    /// Nonzeros of the Cholesky factor (0 on the iterative path).
    pub fn factor_nnz(&self) -> usize {
        match &self.linear {
            Linear::Direct(d) => d.factorizer.factor_nnz(),
            Linear::Iterative(_) => 0,
        }
    }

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
    fn indefinite_met(&self) -> bool {
        matches!(&self.linear, Linear::Iterative(it) if it.indefinite_met)
    }

    /// The iterative path's counterpart of a factorisation: the tangent in
    /// `state` with its multigrid hierarchy and the gear modes it confirms,
    /// kept and reused by the following Newton steps while they still
    /// contract fast (modified Newton, as the direct path reuses its
    /// factor).
    fn prepare_iterative(&mut self, system: &System, state: &State, shift: f64) {
        if let Linear::Iterative(it) = &mut self.linear {
            it.kept = None; // its memory back before the next is built
        }
        let (a, max_diag, pinned) = self.finished_tangent(system, state, shift);
        self.pinned = pinned;
        self.keep_shifted(system, a, shift, max_diag);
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
    /// Returns whether the hierarchy was rebuilt.
    ///
    /// Measured on the 79-cell cube (1 M spheres): the fifth correction
    /// contracted the ratio only 2.8×, and the refresh that followed
    /// rebuilt the hierarchy, 38 of the run's 160 s; refreshed under the
    /// kept hierarchy, the run took 107–109 s with the same 47 CG
    /// iterations, E and ν (11.3668 MPa, 0.3425).
    fn refresh_iterative(&mut self, system: &System, state: &State) -> bool {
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
    fn refresh_lagged(&mut self, system: &System, state: &State) {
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
    fn iterative_step(&mut self, system: &System, rhs: &[f64], rel_tol: f64) -> Result<Vec<f64>> {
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

    fn scale(&self, k: usize) -> f64 {
        if k % 6 < 3 {
            1.0
        } else {
            1.0 / self.ell
        }
    }

    /// The unbalanced-force ratio without the loads on the pinned modes, and
    /// the ratio of those loads alone (the pins' reactions; see
    /// [`MAX_PINNED_RATIO`]). A pinned mode is a unit vector over the
    /// particle's scaled unknowns (u, ℓ θ), whose load is (f, t / ℓ);
    /// a particle's pinned modes are orthonormal (eigenvectors of its
    /// block), so each is removed in turn.
    fn ratios(
        &self,
        system: &System,
        loads: &[(Vector3<f64>, Vector3<f64>)],
        bond_loads: &[BondLoad],
    ) -> (f64, f64) {
        if self.pinned.is_empty() {
            let ratio = system.unbalanced_ratio(loads, bond_loads, &self.fixed, self.ell);
            return (ratio, 0.0);
        }
        let mut free = loads.to_vec();
        let mut reaction = vec![(Vector3::zeros(), Vector3::zeros()); loads.len()];
        let ell = self.ell;
        for &(p, mode) in &self.pinned {
            let (f, t) = free[p];
            let g = Vector6::new(f.x, f.y, f.z, t.x / ell, t.y / ell, t.z / ell);
            let r = mode.dot(&g) * mode;
            let (rf, rt) = (
                r.fixed_rows::<3>(0).into_owned(),
                r.fixed_rows::<3>(3) * ell,
            );
            free[p].0 -= rf;
            free[p].1 -= rt;
            reaction[p].0 += rf;
            reaction[p].1 += rt;
        }
        (
            system.unbalanced_ratio(&free, bond_loads, &self.fixed, ell),
            system.unbalanced_ratio(&reaction, bond_loads, &self.fixed, ell),
        )
    }

    /// The bonds' net load on the free unknowns (scaled): minus the energy
    /// gradient, the Newton right-hand side.
    fn free_load(&self, loads: &[(Vector3<f64>, Vector3<f64>)]) -> Vec<f64> {
        let mut g = vec![0.0; self.nfree];
        for (p, (f, t)) in loads.iter().enumerate() {
            for a in 0..6 {
                let k = self.free_index[6 * p + a];
                if k != NONE {
                    let v = if a < 3 { f[a] } else { t[a - 3] };
                    g[k as usize] = v * self.scale(a);
                }
            }
        }
        g
    }

    /// Newton iterations to equilibrium from `state` (prescribed values
    /// already set in it): modified Newton, the tangent reused while it
    /// contracts fast and refreshed when it does not, local floppy modes
    /// pinned. Keeps the last factor for the next call.
    pub fn solve(&mut self, system: &System, state: &mut State) -> Result<SolveStats> {
        let mut stats = SolveStats::default();
        let mut prev_ratio = f64::INFINITY;
        let mut best = f64::INFINITY;
        let mut fresh = false;
        // Path-dependent laws switch branches (yield, damage) between
        // iterations, where a full Newton step can overshoot: a step that
        // raises the unbalanced force is halved, up to 8 times. Elastic laws
        // are smooth and keep the plain iteration (and its bits).
        let path_dependent = !system.law.is_elastic();
        let mut last_step: Option<(State, Vec<f64>)> = None;
        let mut halvings = 0;
        loop {
            // The residual from the bonds' responses without their
            // Hessians: those are evaluated only when a tangent is
            // refreshed.
            let bond_loads: Vec<BondLoad> = system.response_loads(state);
            let loads = system.particle_loads(&bond_loads);
            let (ratio, pinned_ratio) = self.ratios(system, &loads, &bond_loads);
            stats.unbalanced_ratio = ratio;
            stats.pinned_ratio = pinned_ratio;
            if !ratio.is_finite() {
                return Err(Error::Solver(format!(
                    "Newton iteration {}: the unbalanced force is not finite ({ratio}): the bond law returned a non-finite force, or the iteration diverged",
                    stats.iterations
                )));
            }
            let tolerance = self
                .options
                .tolerance
                .max(system.round_off_ratio(&bond_loads));
            // So are the steps of an indefinite tangent (MINRES on the
            // iterative path), which can head for a saddle.
            let globalise = path_dependent || self.indefinite_met();
            if globalise && ratio > tolerance && ratio > prev_ratio && halvings < 8 {
                if let Some((before, step)) = &last_step {
                    halvings += 1;
                    *state = before.clone();
                    let scaled: Vec<f64> = step.iter().map(|v| v * 0.5f64.powi(halvings)).collect();
                    self.apply(state, &scaled);
                    stats.iterations += 1;
                    continue;
                }
            }
            halvings = 0;
            if ratio <= tolerance {
                if pinned_ratio > MAX_PINNED_RATIO {
                    return Err(Error::UnstableLattice(format!(
                        "no static equilibrium: the local mechanisms pinned by the solver (hinges and twists of particles with one or two bonds) carry loads of ratio {pinned_ratio:.3e}, above {MAX_PINNED_RATIO:.0e} of the mean bond force; they would have to move, which a static solve cannot do (run it with [solver] method = \"explicit\")"
                    )));
                }
                // Every converged state must be stable up to the stability
                // shift, whatever the iteration met on its way (`verdict`);
                // the tangent checked is the next load step's start.
                match &mut self.linear {
                    Linear::Iterative(it) => {
                        it.indefinite_met = false;
                        if self.check_stability_iteratively(system, state)? {
                            stats.factorizations += 1;
                        }
                    }
                    Linear::Direct(_) => {
                        self.check_stability_directly(system, state)?;
                        stats.factorizations += 1;
                    }
                }
                stats.tangents += 1;
                return Ok(stats);
            }
            best = best.min(ratio);
            if stats.iterations >= self.options.max_iterations || ratio > 1e6 * best {
                return Err(Error::Solver(format!(
                    "no equilibrium after {} Newton iterations: unbalanced-force ratio {ratio:.3e} > tolerance {tolerance:.1e}",
                    stats.iterations
                )));
            }
            let rhs = self.free_load(&loads);
            let delta = match &mut self.linear {
                Linear::Iterative(it) => {
                    // As below for the factor: a kept tangent that no
                    // longer contracts fast is refreshed, here under the
                    // kept hierarchy while that still pays.
                    if it.kept.is_none() {
                        self.prepare_iterative(system, state, self.options.floppy_shift);
                        stats.factorizations += 1;
                        stats.tangents += 1;
                        fresh = true;
                    } else if !fresh && ratio > 0.2 * prev_ratio {
                        if self.refresh_iterative(system, state) {
                            stats.factorizations += 1;
                        }
                        stats.tangents += 1;
                        fresh = true;
                    } else {
                        fresh = false;
                    }
                    let rel_tol = if stats.iterations == 0 {
                        FIRST_CG_TOLERANCE
                    } else if fresh {
                        CG_TOLERANCE
                    } else {
                        (FORCING_FRACTION * ratio / prev_ratio)
                            .clamp(CG_TOLERANCE, LOOSEST_CG_TOLERANCE)
                    };
                    self.iterative_step(system, &rhs, rel_tol)?
                }
                Linear::Direct(d) => {
                    // A stale tangent that no longer contracts fast is
                    // refreshed.
                    if d.factor.is_some() && !fresh && ratio > 0.2 * prev_ratio {
                        d.factor = None;
                    }
                    if d.factor.is_none() {
                        self.pinned = d.refresh(system, state, self.ell, &self.free_index);
                        // A prestress can make a near-zero mode slightly
                        // negative (then LLᵀ refuses): Newton goes on with
                        // the exact indefinite tangent (LDLᵀ), and the
                        // equilibrium it reaches is checked for stability.
                        let factor = match d.factorizer.factor(
                            &d.pattern,
                            &d.values,
                            self.options.floppy_shift,
                        ) {
                            Ok(f) => f,
                            Err(Error::UnstableLattice(_)) => d.factorizer.factor_indefinite(
                                &d.pattern,
                                &d.values,
                                self.options.floppy_shift,
                            )?,
                            Err(e) => return Err(e),
                        };
                        d.factor = Some(factor);
                        stats.factorizations += 1;
                        stats.tangents += 1;
                        fresh = true;
                    } else {
                        fresh = false;
                    }
                    let mut delta = rhs;
                    d.factorizer
                        .solve_in_place(d.factor.as_ref().expect("factor present"), &mut delta);
                    if delta.iter().any(|v| !v.is_finite()) {
                        return Err(Error::Solver(
                            "the linear solve produced non-finite values".into(),
                        ));
                    }
                    delta
                }
            };
            if path_dependent || self.indefinite_met() {
                last_step = Some((state.clone(), delta.clone()));
            }
            self.apply(state, &delta);
            stats.iterations += 1;
            prev_ratio = ratio;
        }
    }

    /// x ← x + Δu; Q ← exp(Δψ/ℓ) Q.
    fn apply(&self, state: &mut State, delta: &[f64]) {
        for p in 0..state.u.len() {
            let mut w = Vector3::zeros();
            for a in 0..3 {
                let f = self.free_index[6 * p + a];
                if f != NONE {
                    state.u[p][a] += delta[f as usize];
                }
                let f = self.free_index[6 * p + 3 + a];
                if f != NONE {
                    w[a] = delta[f as usize] / self.ell;
                }
            }
            if w != Vector3::zeros() {
                state.q[p] = UnitQuaternion::from_scaled_axis(w) * state.q[p];
            }
        }
    }
}
