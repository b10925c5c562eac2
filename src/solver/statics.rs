//! Implicit statics: equilibrium by Newton's method on the total bond
//! energy, with prescribed degrees of freedom eliminated. The tangent is the
//! energy's Hessian in the incremental-rotation chart (symmetric), factorised
//! by sparse Cholesky and reused while it still converges fast (modified
//! Newton), refreshed when it does not.

use super::multigrid::{self, CgOutcome};
use super::sparse::{Factor, Factorizer, LowerPattern};
use super::{LinearSolver, SolverOptions, State, System};
use crate::error::{Error, Result};
use crate::law::ParticleResponse;
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::Serialize;

const NONE: u32 = u32::MAX;

/// Convergence record of one static solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SolveStats {
    pub iterations: usize,
    pub factorizations: usize,
    /// Final unbalanced-force ratio (mean unbalanced / mean bond force).
    pub unbalanced_ratio: f64,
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
    pattern: LowerPattern,
    diag_slots: Vec<[u32; 36]>,
    off_slots: Vec<[u32; 36]>,
    /// None when the iterative path is used.
    factorizer: Option<Factorizer>,
    factor: Option<Factor>,
    values: Vec<f64>,
    /// The block layout of the iterative path (None on the direct one).
    layout: Option<multigrid::BlockLayout>,
    /// Why the linear path was taken.
    linear_reason: String,
    /// The bond graph's two-colouring (iterative path, bipartite lattices):
    /// computed once, it does not change with the state.
    sublattice: Option<Vec<i8>>,
    /// The kept tangent of the iterative path (its "factor").
    iterative: Option<Iterative>,
    /// The iterative path met a softened mode: check the equilibrium.
    indefinite_met: bool,
    /// Conjugate-gradient iterations so far (iterative path).
    pub cg_iterations: usize,
    /// Levels of the last multigrid hierarchy (iterative path).
    pub multigrid_levels: usize,
}

/// The iterative path's kept tangent: its multigrid hierarchy (whose finest
/// level is the tangent itself, pinned and shifted by `shift` · `max_diag`)
/// and the gear modes projected out of every correction.
struct Iterative {
    hierarchy: multigrid::Hierarchy,
    gears: Vec<Vec<f64>>,
    shift: f64,
    max_diag: f64,
}

/// Relative residual of each inexact Newton correction on the iterative
/// path.
const CG_TOLERANCE: f64 = 1e-3;

impl StaticSolver {
    /// Sets up the sparsity pattern and its symbolic factorisation.
    pub fn new(system: &System, fixed: Vec<bool>, options: &SolverOptions) -> Result<Self> {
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
        let block = |p: usize, q: usize, lower_only: bool| -> Vec<(usize, (usize, usize))> {
            let mut out = Vec::new();
            for a in 0..6 {
                for b in 0..6 {
                    let (r, c) = (free_index[6 * p + a], free_index[6 * q + b]);
                    if r != NONE && c != NONE && (!lower_only || r >= c) {
                        out.push((a * 6 + b, (r as usize, c as usize)));
                    }
                }
            }
            out
        };
        let mut entries = Vec::new();
        for p in 0..n {
            entries.extend(block(p, p, true).into_iter().map(|e| e.1));
        }
        for bond in &system.specimen.bonds {
            let (i, j) = (bond.i.index(), bond.j.index());
            if i != j {
                entries.extend(block(j, i, false).into_iter().map(|e| e.1));
            }
        }
        // Particle couplings: the bonds, and with a star term every pair of
        // a particle's neighbours.
        let mut couplings: Vec<(usize, usize)> = system
            .specimen
            .bonds
            .iter()
            .map(|b| (b.i.index(), b.j.index()))
            .collect();
        if system.law.star_term().is_some() {
            for p in 0..n {
                let mut nodes = vec![p];
                nodes.extend(system.bonds_of(p).iter().map(|&(b, is_i)| {
                    let bond = &system.specimen.bonds[b as usize];
                    if is_i {
                        bond.j.index()
                    } else {
                        bond.i.index()
                    }
                }));
                for (k, &x) in nodes.iter().enumerate() {
                    for &y in &nodes[k + 1..] {
                        couplings.push((x, y));
                    }
                }
                for &x in &nodes {
                    for &y in &nodes {
                        for a in 0..3 {
                            for b in 0..3 {
                                let (r, c) = (free_index[6 * x + a], free_index[6 * y + b]);
                                if r != NONE && c != NONE && r >= c {
                                    entries.push((r as usize, c as usize));
                                }
                            }
                        }
                    }
                }
            }
        }
        let pattern = LowerPattern::from_entries(nfree, entries);
        let slots = |p: usize, q: usize, lower_only: bool| -> [u32; 36] {
            let mut s = [NONE; 36];
            for (k, (r, c)) in block(p, q, lower_only) {
                s[k] = pattern.slot(r, c) as u32;
            }
            s
        };
        let diag_slots = (0..n).map(|p| slots(p, p, true)).collect();
        let off_slots = system
            .specimen
            .bonds
            .iter()
            .map(|b| {
                if b.i == b.j {
                    [NONE; 36]
                } else {
                    slots(b.j.index(), b.i.index(), false)
                }
            })
            .collect();
        // Elimination order: nested dissection of the particles, each
        // particle's free unknowns together.
        let mut order = Vec::with_capacity(nfree);
        for p in super::ordering::nested_dissection(&system.specimen.positions, &couplings) {
            order.extend(
                (0..6)
                    .map(|a| free_index[6 * p + a])
                    .filter(|&f| f != NONE)
                    .map(|f| f as usize),
            );
        }
        let (direct, linear_reason) = match options.linear {
            LinearSolver::Direct => (true, "set in [solver] linear".to_string()),
            LinearSolver::Cg => (false, "set in [solver] linear".to_string()),
            LinearSolver::Auto => {
                let choice = super::memory::choose_linear(
                    system.specimen.len(),
                    system.specimen.bonds.len(),
                    system.law.star_term().is_some(),
                    options,
                );
                (choice.direct, choice.reason)
            }
        };
        let factorizer = if direct {
            Some(Factorizer::new(&pattern, Some(&order), faer::Par::Seq)?)
        } else {
            None
        };
        let ell = if options.rotation_scale_m > 0.0 {
            options.rotation_scale_m
        } else {
            system.specimen.radius()
        };
        let values = vec![0.0; pattern.nnz()];
        let layout = (!direct).then(|| multigrid::BlockLayout::new(&pattern, &fixed));
        Ok(StaticSolver {
            options: options.clone(),
            ell,
            fixed,
            free_index,
            nfree,
            pattern,
            diag_slots,
            off_slots,
            factorizer,
            factor: None,
            sublattice: if direct {
                None
            } else {
                let ends: Vec<[u32; 2]> = system
                    .specimen
                    .bonds
                    .iter()
                    .map(|b| [b.i.index() as u32, b.j.index() as u32])
                    .collect();
                multigrid::sublattices(n, &ends)
            },
            layout,
            linear_reason,
            iterative: None,
            indefinite_met: false,
            values,
            cg_iterations: 0,
            multigrid_levels: 0,
        })
    }

    /// "direct" or "cg": the path this solver's linear systems take.
    pub fn linear_path(&self) -> &'static str {
        if self.factorizer.is_some() {
            "direct"
        } else {
            "cg"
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
        self.factorizer.as_ref().map_or(0, |f| f.factor_nnz())
    }

    /// The iterative path's counterpart of a factorisation: the tangent
    /// in `state` assembled (pinned as for the factor) into blocks, with its
    /// multigrid hierarchy and the gear modes it confirms, kept and reused
    /// by the following Newton steps while they still contract fast
    /// (modified Newton, as the direct path reuses its factor).
    fn prepare_iterative(
        &mut self,
        system: &System,
        state: &State,
        responses: &[ParticleResponse],
        shift: f64,
    ) {
        self.assemble(system, state, responses);
        self.pin_local_floppy_modes();
        let max_diag = self.max_diagonal();
        self.keep_hierarchy(system, shift, max_diag);
    }

    /// One Newton correction with the kept tangent by conjugate gradients
    /// preconditioned by its multigrid hierarchy (the gear modes projected
    /// out), to a relative residual of `CG_TOLERANCE`: an inexact Newton
    /// step, so the outer iteration converges linearly at about that rate
    /// while every residual stays exact.
    ///
    /// A search direction of non-positive curvature is evidence, not a
    /// verdict: its Rayleigh quotient is an upper bound of the lowest
    /// eigenvalue, so a quotient below −`stability_shift` · max diag proves
    /// the instability the direct path would report; a milder one is a
    /// prestress softening a near-zero mode, and the step is repeated with
    /// the stability shift (as the direct path goes on with LDLᵀ) and the
    /// equilibrium checked at the end.
    fn iterative_step(&mut self, system: &System, rhs: &[f64]) -> Result<Vec<f64>> {
        let b = self.layout.as_ref().expect("iterative path").pad(rhs);
        loop {
            let it = self.iterative.as_ref().expect("prepared");
            let mut x = vec![0.0; b.len()];
            let max_iterations = 20 * b.len().max(100);
            let outcome = multigrid::pcg(
                &it.hierarchy,
                &it.gears,
                &b,
                &mut x,
                CG_TOLERANCE,
                max_iterations,
            )?;
            match outcome {
                CgOutcome::Converged(its) => {
                    self.cg_iterations += its;
                    return Ok(self.layout.as_ref().expect("iterative path").unpad(&x));
                }
                CgOutcome::NegativeCurvature {
                    rayleigh,
                    iterations,
                } => {
                    self.cg_iterations += iterations;
                    let quotient = (rayleigh - it.shift * it.max_diag) / it.max_diag;
                    if quotient < -self.options.stability_shift
                        || it.shift >= self.options.stability_shift
                    {
                        return Err(Error::UnstableLattice(format!(
                            "the tangent stiffness is indefinite: conjugate gradients found a direction whose stiffness (Rayleigh quotient) is {quotient:.3e} of the largest diagonal, below the stability threshold -{:.0e}: the specimen has a mode of negative stiffness under this load (buckling or a mechanism)",
                            self.options.stability_shift
                        )));
                    }
                    self.indefinite_met = true;
                    let max_diag = it.max_diag;
                    self.keep_hierarchy(system, self.options.stability_shift, max_diag);
                }
            }
        }
    }

    /// The multigrid hierarchy of the assembled tangent plus σ, and the gear
    /// modes it confirms.
    fn hierarchy(
        &self,
        system: &System,
        sigma: f64,
        max_diag: f64,
    ) -> (multigrid::Hierarchy, Vec<Vec<f64>>) {
        let layout = self.layout.as_ref().expect("iterative path");
        let a = layout.fill(&self.values, sigma, max_diag);
        let sublattice = self.sublattice.as_deref();
        let gears = multigrid::gear_modes(sublattice, &self.fixed, &a, sigma);
        let m = multigrid::Hierarchy::new(
            a,
            &system.specimen.positions,
            &self.fixed,
            self.ell,
            sublattice,
        );
        (m, gears)
    }

    /// Keeps a hierarchy of the assembled tangent plus `shift` · max diag as
    /// the iterative path's "factor".
    fn keep_hierarchy(&mut self, system: &System, shift: f64, max_diag: f64) {
        let (hierarchy, gears) = self.hierarchy(system, shift * max_diag, max_diag);
        self.multigrid_levels = hierarchy.sizes().len();
        self.iterative = Some(Iterative {
            hierarchy,
            gears,
            shift,
            max_diag,
        });
    }

    /// The iterative path's stability check of a converged state reached
    /// through a softened mode: the lowest eigenvalue of the tangent outside
    /// the gear modes (LOBPCG, multigrid-preconditioned) must not lie below
    /// −`stability_shift` · max diag, the direct path's criterion.
    fn check_stability_iteratively(&mut self, system: &System, state: &State) -> Result<()> {
        self.assemble(system, state, &system.responses(state, true));
        self.pin_local_floppy_modes();
        let max_diag = self.max_diagonal();
        let sigma = self.options.floppy_shift * max_diag;
        let (m, gears) = self.hierarchy(system, sigma, max_diag);
        let lambda = multigrid::lowest_eigenvalue(&m, &gears, 60);
        let quotient = (lambda - sigma) / max_diag;
        if quotient < -self.options.stability_shift {
            return Err(Error::UnstableLattice(format!(
                "the equilibrium is unstable: the lowest eigenvalue of its tangent stiffness outside the gear modes is {quotient:.3e} of the largest diagonal, below -{:.0e} (buckling or a mechanism)",
                self.options.stability_shift
            )));
        }
        Ok(())
    }

    fn max_diagonal(&self) -> f64 {
        (0..self.nfree)
            .map(|c| self.values[self.pattern.col_ptr[c]])
            .fold(0.0f64, f64::max)
    }

    fn scale(&self, k: usize) -> f64 {
        if k % 6 < 3 {
            1.0
        } else {
            1.0 / self.ell
        }
    }

    /// Fills the tangent values in bond order, then the star couplings in
    /// particle order (deterministic). A star term without an energy has a
    /// non-symmetric tangent: its symmetric part is used (Newton then
    /// converges linearly, the residual stays exact).
    fn assemble(&mut self, system: &System, state: &State, responses: &[ParticleResponse]) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
        let s: [f64; 12] = std::array::from_fn(|k| self.scale(k));
        for (b, (bond, r)) in system.specimen.bonds.iter().zip(responses).enumerate() {
            let (i, j) = (bond.i.index(), bond.j.index());
            let h = &r.hess;
            let mut add = |slots: &[u32; 36], ro: usize, co: usize| {
                for a in 0..6 {
                    for c in 0..6 {
                        let slot = slots[a * 6 + c];
                        if slot != NONE {
                            self.values[slot as usize] +=
                                h[(ro + a, co + c)] * s[ro + a] * s[co + c];
                        }
                    }
                }
            };
            add(&self.diag_slots[i], 0, 0);
            add(&self.diag_slots[j], 6, 6);
            if i == j {
                add(&self.diag_slots[i], 0, 6);
                add(&self.diag_slots[i], 6, 0);
            } else {
                add(&self.off_slots[b], 6, 0);
            }
        }
        if let Some(st) = system.star_state(state) {
            let rows = system.star_rows(&st);
            for (p, rows) in rows.iter().enumerate() {
                let (nodes, u, w) = system.star_vectors(&st, rows, p);
                for (x, &nx) in nodes.iter().enumerate() {
                    for (y, &ny) in nodes.iter().enumerate() {
                        for a in 0..3 {
                            for c in 0..3 {
                                let (r, col) =
                                    (self.free_index[6 * nx + a], self.free_index[6 * ny + c]);
                                if r != NONE && col != NONE && r >= col {
                                    let slot = self.pattern.slot(r as usize, col as usize);
                                    self.values[slot] +=
                                        0.5 * (u[x][a] * w[y][c] + w[x][a] * u[y][c]);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// Adds a stiff spring, in the iteration matrix only, along every local
    /// floppy mode: a null vector of a particle's own diagonal block (its
    /// motion with all neighbours held), e.g. the twist and two hinges of a
    /// particle with one bond, the hinge of an edge particle with two. These
    /// modes are exact mechanisms whose direction turns as the specimen
    /// deforms, so a reused tangent would see residual components along them;
    /// the pin keeps the Newton update from amplifying those. The residual
    /// is always the true energy gradient, so the converged state is an exact
    /// equilibrium (a pinned mechanism carries no force).
    fn pin_local_floppy_modes(&mut self) {
        let max_diag = (0..self.nfree)
            .map(|c| self.values[self.pattern.col_ptr[c]])
            .fold(0.0f64, f64::max);
        let pins: Vec<(usize, nalgebra::DMatrix<f64>)> = (0..self.diag_slots.len())
            .into_par_iter()
            .filter_map(|p| {
                let slots = &self.diag_slots[p];
                let free: Vec<usize> = (0..6).filter(|&a| slots[a * 6 + a] != NONE).collect();
                let m = free.len();
                if m == 0 {
                    return None;
                }
                let mut block = nalgebra::DMatrix::<f64>::zeros(m, m);
                for (x, &a) in free.iter().enumerate() {
                    for (y, &b) in free.iter().enumerate() {
                        let (r, c) = if a >= b { (a, b) } else { (b, a) };
                        block[(x, y)] = self.values[slots[r * 6 + c] as usize];
                    }
                }
                let eig = block.symmetric_eigen();
                let mut add = nalgebra::DMatrix::<f64>::zeros(6, 6);
                let mut any = false;
                for (k, &lam) in eig.eigenvalues.iter().enumerate() {
                    if lam < 1e-8 * max_diag {
                        let v = eig.eigenvectors.column(k);
                        for (x, &a) in free.iter().enumerate() {
                            for (y, &b) in free.iter().enumerate() {
                                add[(a, b)] += max_diag * v[x] * v[y];
                            }
                        }
                        any = true;
                    }
                }
                any.then_some((p, add))
            })
            .collect();
        for (p, add) in pins {
            let slots = &self.diag_slots[p];
            for a in 0..6 {
                for b in 0..=a {
                    let slot = slots[a * 6 + b];
                    if slot != NONE {
                        self.values[slot as usize] += add[(a, b)];
                    }
                }
            }
        }
    }

    /// Gradient restricted to the free unknowns (scaled).
    fn free_gradient(&self, system: &System, responses: &[ParticleResponse]) -> Vec<f64> {
        let mut g = vec![0.0; self.nfree];
        for (bond, r) in system.specimen.bonds.iter().zip(responses) {
            for (p, off) in [(bond.i.index(), 0), (bond.j.index(), 6)] {
                for a in 0..6 {
                    let f = self.free_index[6 * p + a];
                    if f != NONE {
                        g[f as usize] += r.grad[off + a] * self.scale(a);
                    }
                }
            }
        }
        g
    }

    /// Unbalanced-force ratio of `responses` over the free degrees of freedom.
    pub fn unbalanced_ratio(&self, system: &System, responses: &[ParticleResponse]) -> f64 {
        system.unbalanced_ratio(
            &system.particle_loads(responses),
            responses,
            &self.fixed,
            self.ell,
        )
    }

    /// Newton iterations to equilibrium from `state` (prescribed values
    /// already set in it): modified Newton, the tangent reused while it
    /// contracts fast and refreshed when it does not, local floppy modes
    /// pinned. Keeps the last factor for the next call.
    pub fn solve(&mut self, system: &System, state: &mut State) -> Result<SolveStats> {
        self.iterate(system, state)
    }

    fn iterate(&mut self, system: &System, state: &mut State) -> Result<SolveStats> {
        let mut stats = SolveStats::default();
        let mut prev_ratio = f64::INFINITY;
        let mut best = f64::INFINITY;
        let mut fresh = false;
        let mut indefinite = false;
        // Path-dependent laws switch branches (yield, damage) between
        // iterations, where a full Newton step can overshoot: a step that
        // raises the unbalanced force is halved, up to 8 times. Elastic laws
        // are smooth and keep the plain iteration (and its bits).
        let globalise = !system.law.is_elastic();
        let mut last_step: Option<(State, Vec<f64>)> = None;
        let mut halvings = 0;
        loop {
            let need_tangent = self.factor.is_none() && self.iterative.is_none();
            let mut responses = system.responses(state, need_tangent);
            let ratio = self.unbalanced_ratio(system, &responses);
            stats.unbalanced_ratio = ratio;
            if !ratio.is_finite() {
                return Err(Error::Solver(format!(
                    "Newton iteration {}: the unbalanced force is not finite ({ratio}): the bond law returned a non-finite force, or the iteration diverged",
                    stats.iterations
                )));
            }
            let tolerance = self
                .options
                .tolerance
                .max(system.round_off_ratio(&responses));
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
                if self.factorizer.is_none() && self.indefinite_met {
                    self.check_stability_iteratively(system, state)?;
                    self.indefinite_met = false;
                }
                if indefinite {
                    // The iteration met an indefinite tangent: the
                    // equilibrium itself must be stable up to the tolerance.
                    self.assemble(system, state, &system.responses(state, true));
                    self.pin_local_floppy_modes();
                    self.factor = Some(self.factorizer.as_ref().expect("direct path").factor(
                        &self.pattern,
                        &self.values,
                        self.options.stability_shift,
                    )?);
                    stats.factorizations += 1;
                }
                return Ok(stats);
            }
            best = best.min(ratio);
            if stats.iterations >= self.options.max_iterations || ratio > 1e6 * best {
                return Err(Error::Solver(format!(
                    "no equilibrium after {} Newton iterations: unbalanced-force ratio {ratio:.3e} > tolerance {tolerance:.1e}",
                    stats.iterations
                )));
            }
            if self.factorizer.is_none() {
                // As below for the factor: a kept tangent that no longer
                // contracts fast is refreshed.
                if self.iterative.is_some() && !fresh && ratio > 0.2 * prev_ratio {
                    self.iterative = None;
                }
                if self.iterative.is_none() {
                    if !need_tangent {
                        responses = system.responses(state, true);
                    }
                    self.prepare_iterative(system, state, &responses, self.options.floppy_shift);
                    stats.factorizations += 1;
                    fresh = true;
                } else {
                    fresh = false;
                }
                let mut rhs = self.free_gradient(system, &responses);
                rhs.iter_mut().for_each(|v| *v = -*v);
                let delta = self.iterative_step(system, &rhs)?;
                self.apply(state, &delta);
                stats.iterations += 1;
                prev_ratio = ratio;
                continue;
            }
            // A stale tangent that no longer contracts fast is refreshed.
            if self.factor.is_some() && !fresh && ratio > 0.2 * prev_ratio {
                self.factor = None;
            }
            if self.factor.is_none() {
                if !need_tangent {
                    responses = system.responses(state, true);
                }
                self.assemble(system, state, &responses);
                self.pin_local_floppy_modes();
                // A prestress can make a near-zero mode slightly negative
                // (then LLᵀ refuses): Newton goes on with the exact
                // indefinite tangent (LDLᵀ), and the equilibrium it reaches
                // is checked for stability.
                let factor = match self.factorizer.as_ref().expect("direct path").factor(
                    &self.pattern,
                    &self.values,
                    self.options.floppy_shift,
                ) {
                    Ok(f) => f,
                    Err(Error::UnstableLattice(_)) => {
                        indefinite = true;
                        self.factorizer
                            .as_ref()
                            .expect("direct path")
                            .factor_indefinite(
                                &self.pattern,
                                &self.values,
                                self.options.floppy_shift,
                            )?
                    }
                    Err(e) => return Err(e),
                };
                self.factor = Some(factor);
                stats.factorizations += 1;
                fresh = true;
            } else {
                fresh = false;
            }
            let mut delta = self.free_gradient(system, &responses);
            delta.iter_mut().for_each(|v| *v = -*v);
            self.factorizer
                .as_ref()
                .expect("direct path")
                .solve_in_place(self.factor.as_ref().expect("factor present"), &mut delta);
            if delta.iter().any(|v| !v.is_finite()) {
                return Err(Error::Solver(
                    "the linear solve produced non-finite values".into(),
                ));
            }
            if globalise {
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
