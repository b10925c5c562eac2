//! Implicit statics: equilibrium by Newton's method on the total bond
//! energy, with prescribed degrees of freedom eliminated. The tangent is the
//! energy's Hessian in the incremental-rotation chart (symmetric), factorised
//! by sparse Cholesky (the direct path) or preconditioned by multigrid (the
//! iterative path), and reused while it still converges fast (modified
//! Newton), refreshed when it does not.

use super::block_tangent::{BlockTangent, PinnedModes};
use super::direct::Direct;
use super::multigrid;
use super::{LinearSolver, SolverOptions, State, System};
use crate::error::{Error, Result};
use crate::law::BondLoad;
use nalgebra::{UnitQuaternion, Vector3, Vector6};
use serde::Serialize;
use std::time::Instant;

mod iterative;
mod verdict;

use iterative::IterativePath;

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
    /// The loosest Newton correction on the iterative path, set by the
    /// largest strain of the test (`iterative::loosest_tolerance`).
    loosest_correction: f64,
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
    /// Wall time of the linear path's setup so far \[s\]: the pattern and
    /// its symbolic analysis, each tangent's assembly and its factorisation
    /// (direct) or multigrid hierarchy (iterative), the stability check's
    /// included. The rest of a solve is residuals, triangular solves or
    /// Krylov iterations, and the check's LOBPCG. Reported by `bench`,
    /// never written to a run's outputs (they are deterministic).
    pub setup_s: f64,
}

/// The linear path of the Newton corrections, with what only it needs.
enum Linear {
    Direct(Box<Direct>),
    Iterative(IterativePath),
}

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
    /// to reach (`auto`'s choice and the iterative path's loosest
    /// correction depend on it).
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
        let setup = Instant::now();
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
            loosest_correction: iterative::loosest_tolerance(largest_strain),
            fixed,
            free_index,
            nfree,
            linear,
            linear_reason,
            cg_iterations: 0,
            multigrid_levels: 0,
            pinned: PinnedModes::new(),
            setup_s: setup.elapsed().as_secs_f64(),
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
    /// The stability verdict of `state`, an equilibrium reached by another
    /// solver (the explicit one): the criterion every converged static
    /// step meets ([`verdict`](self::verdict)), so that both solvers refuse
    /// the same unstable equilibria.
    pub fn check_stable(&mut self, system: &System, state: &State) -> Result<()> {
        match &mut self.linear {
            Linear::Iterative(it) => {
                it.indefinite_met = false;
                self.check_stability_iteratively(system, state)?;
            }
            Linear::Direct(_) => self.check_stability_directly(system, state)?,
        }
        Ok(())
    }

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
                        let setup = Instant::now();
                        self.check_stability_directly(system, state)?;
                        self.setup_s += setup.elapsed().as_secs_f64();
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
                    let rel_tol = iterative::correction_tolerance(
                        stats.iterations,
                        fresh,
                        ratio,
                        prev_ratio,
                        self.loosest_correction,
                    );
                    self.iterative_step(system, &rhs, rel_tol)?
                }
                Linear::Direct(d) => {
                    // A stale tangent that no longer contracts fast is
                    // refreshed.
                    if d.factor.is_some() && !fresh && ratio > 0.2 * prev_ratio {
                        d.factor = None;
                    }
                    if d.factor.is_none() {
                        let setup = Instant::now();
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
                        self.setup_s += setup.elapsed().as_secs_f64();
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
