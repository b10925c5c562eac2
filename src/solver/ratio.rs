//! PFC's unbalanced-force ratio, the convergence measure of every solver
//! path (static Newton, explicit relaxation), and its round-off floor.

use super::{ordered_sums, System};
use crate::law::BondForces;
use nalgebra::Vector3;

impl System<'_> {
    /// PFC's unbalanced-force ratio: mean over particles with a free degree
    /// of freedom of the unbalanced load on those degrees of freedom
    /// (force, or torque / `ell`, whichever is larger), over the mean bond
    /// force, floored at the force of a 1e-6 bond strain so that the ratio
    /// stays meaningful at zero load.
    pub fn unbalanced_ratio<T: BondForces>(
        &self,
        loads: &[(Vector3<f64>, Vector3<f64>)],
        responses: &[T],
        fixed: &[bool],
        ell: f64,
    ) -> f64 {
        // Ordered sums: the same bits on any thread count.
        let [sum, count] = ordered_sums(loads.len(), &mut Vec::new(), |p| {
            let (f, t) = &loads[p];
            match unbalanced_load(f, t, &fixed[6 * p..6 * p + 6], ell) {
                Some(u) => [u, 1.0],
                None => [0.0, 0.0],
            }
        });
        let [bond_sum, _] = ordered_sums(responses.len(), &mut Vec::new(), |b| {
            [responses[b].force_j().norm(), 0.0]
        });
        self.ratio_of_sums(sum, count, bond_sum).0
    }

    /// The ratio and its round-off floor from the sums: Σ unbalanced load
    /// over the `count` particles with a free degree of freedom, and
    /// Σ |f| over the bonds.
    pub fn ratio_of_sums(
        &self,
        unbalanced_sum: f64,
        count: f64,
        bond_force_sum: f64,
    ) -> (f64, f64) {
        let nb = self.specimen.bonds.len().max(1) as f64;
        let kl = self.mean_kn_length0;
        let floored = (bond_force_sum / nb).max(1e-6 * kl);
        let unbal = unbalanced_sum / count.max(1.0);
        let ratio = if floored > 0.0 {
            unbal / floored
        } else {
            unbal
        };
        (ratio, 64.0 * f64::EPSILON * kl / floored)
    }

    /// The unbalanced-force ratio that round-off alone leaves in a state of
    /// exact equilibrium. A bond force kn (L − L0) is the difference of two
    /// lengths of order L0, each rounded to ε_mach relative, so its absolute
    /// error is about ε_mach kn L0 whatever the strain, and a particle sums
    /// a dozen of them: the ratio cannot fall below ~ε_mach kn L0 / (mean
    /// bond force), 2e-11 at 1e-5 strain. Convergence tests use
    /// max(tolerance, this), so a tolerance stays meaningful at tiny strains
    /// (64 is a dozen bonds with headroom; at 1 % strain the floor is 1e-12,
    /// below the default tolerance, so ordinary runs are unchanged).
    pub fn round_off_ratio<T: BondForces>(&self, responses: &[T]) -> f64 {
        let [bond_sum, _] = ordered_sums(responses.len(), &mut Vec::new(), |b| {
            [responses[b].force_j().norm(), 0.0]
        });
        self.ratio_of_sums(0.0, 0.0, bond_sum).1
    }
}

/// A particle's unbalanced load on its free degrees of freedom (`fixed`:
/// its six flags): the force, or the torque / `ell`, whichever is larger;
/// None if every degree of freedom is fixed.
#[inline]
pub fn unbalanced_load(
    f: &Vector3<f64>,
    t: &Vector3<f64>,
    fixed: &[bool],
    ell: f64,
) -> Option<f64> {
    let (mut uf, mut ut) = (0.0, 0.0);
    let mut any = false;
    for a in 0..3 {
        if !fixed[a] {
            uf += f[a] * f[a];
            any = true;
        }
        if !fixed[3 + a] {
            ut += t[a] * t[a];
            any = true;
        }
    }
    any.then(|| uf.max(ut / (ell * ell)).sqrt())
}
