//! The stability verdict of a converged state, the same criterion on both
//! linear paths: the pinned tangent plus `stability_shift` · its largest
//! diagonal must be positive. Every converged load step is checked
//! ([`StaticSolver::solve`]), so the verdict is the state's, not the
//! path's: when only an iteration that had met an indefinite tangent was
//! checked, a slender strip at −1.5 % was refused in one load step and
//! returned numbers in four.

use super::{Linear, StaticSolver};
use crate::error::{Error, Result};
use crate::solver::multigrid;
use crate::solver::{State, System};

/// LOBPCG iterations at most of a converged state's stability check.
const STABILITY_ITERATIONS: usize = 60;

impl StaticSolver {
    /// The iterative path's stability check of a converged state, the
    /// direct path's criterion: the lowest eigenvalue of its tangent outside
    /// the gear modes (LOBPCG, multigrid-preconditioned, stopped once its
    /// verdict is clear) must not lie below −`stability_shift` · max diag.
    /// The converged tangent becomes the kept one, under the kept
    /// hierarchy's coarse levels when they can lag (the check then costs a
    /// tangent and the LOBPCG iterations, and the next load step starts
    /// from the tangent of its start), in a hierarchy of its own when the
    /// kept one cannot (one level, or the indefinite path's shifted copy).
    /// Returns whether a hierarchy was built.
    pub(super) fn check_stability_iteratively(
        &mut self,
        system: &System,
        state: &State,
    ) -> Result<bool> {
        let lag = matches!(&self.linear, Linear::Iterative(it)
            if it.kept.as_ref().is_some_and(|k| k.can_lag()));
        if lag {
            self.refresh_lagged(system, state);
        } else {
            self.prepare_iterative(system, state, self.options.floppy_shift);
        }
        let Linear::Iterative(it) = &self.linear else {
            unreachable!("iterative path")
        };
        let kept = it.kept.as_ref().expect("kept");
        let sigma = kept.shift * kept.max_diag;
        let threshold = sigma - self.options.stability_shift * kept.max_diag;
        let lambda = multigrid::lowest_eigenvalue(
            &kept.hierarchy,
            &kept.gears,
            STABILITY_ITERATIONS,
            Some(threshold),
        );
        let quotient = (lambda - sigma) / kept.max_diag;
        if quotient < -self.options.stability_shift {
            return Err(Error::UnstableLattice(format!(
                "the equilibrium is unstable: the lowest eigenvalue of its tangent stiffness outside the gear modes is {quotient:.3e} of the largest diagonal, below -{:.0e} (buckling or a mechanism)",
                self.options.stability_shift
            )));
        }
        Ok(!lag)
    }

    /// The direct path's stability check of a converged state: its pinned
    /// tangent plus `stability_shift` · max diag factorised (LLᵀ), which
    /// succeeds only if it is positive. The factor becomes the kept one, so
    /// the next load step starts from the tangent of its start (shifted by
    /// the stability shift instead of the floppy one: a constant change of
    /// the iteration matrix, whose effect Newton removes as it removes the
    /// floppy shift's). A factorisation rather than LOBPCG preconditioned by
    /// the kept factor: the lowest modes are a cluster of long waves, which
    /// LOBPCG resolves slowly, so it is the slower check.
    pub(super) fn check_stability_directly(
        &mut self,
        system: &System,
        state: &State,
    ) -> Result<()> {
        let shift = self.options.stability_shift;
        let Linear::Direct(d) = &mut self.linear else {
            unreachable!("direct path")
        };
        // The kept factor's memory back before the check's is built: the
        // two are never held together.
        d.factor = None;
        self.pinned = d.refresh(system, state, self.ell, &self.free_index);
        d.factor = Some(d.factorizer.factor(&d.pattern, &d.values, shift)?);
        Ok(())
    }
}
