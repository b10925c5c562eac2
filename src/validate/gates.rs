//! The per-bond checks that gate the engine checks, and the history check:
//! cheap, run first, and decisive for a law under development (a reference
//! state that is not stress-free or a negative stiffness leaves the engine
//! no equilibrium to find).

use super::{check, scale, skipped, Case, Check, Lcg, R};
use crate::law::{BondKinematics, BondLaw};

/// The reference configuration (r = r0, no rotation) of a bond in any
/// direction must carry no force or torque: a specimen built at rest must
/// be in equilibrium. Value: the largest generalised force over kn L0.
pub(super) fn reference_equilibrium(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    let mut worst = 0.0f64;
    let mut largest = 0.0f64;
    for _ in 0..cases {
        let c = Case::at_rest(g);
        let phys = law.physics(R, c.r0.norm());
        let f = c.response(law, false).grad;
        let m = (0..12)
            .map(|k| (f[k] * if k % 6 < 3 { 1.0 } else { 1.0 / R }).abs())
            .fold(0.0, f64::max);
        largest = largest.max(m);
        worst = worst.max(m / (phys.kn * phys.length0));
    }
    check(
        "reference_equilibrium",
        if worst.is_finite() { worst } else { f64::INFINITY },
        1e-12,
        format!("largest force of a bond at its reference state {largest:.3e} N (it must be 0: the specimen is built at rest)"),
    )
}

/// The bond's stiffness at the reference state (its 12 × 12 tangent,
/// symmetric part) must have no negative eigenvalue: else the lattice is
/// unstable and no equilibrium exists to converge to. Value: the most
/// negative eigenvalue over the largest, as a fraction.
pub(super) fn positive_stiffness(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    let mut worst = 0.0f64;
    let mut lowest = 0.0f64;
    for _ in 0..cases {
        let c = Case::at_rest(g);
        let h = c.response(law, true).hess;
        let mut m = nalgebra::DMatrix::<f64>::zeros(12, 12);
        for a in 0..12 {
            for b in 0..12 {
                m[(a, b)] = 0.5 * (h[(a, b)] + h[(b, a)]) * scale(a) * scale(b);
            }
        }
        if m.iter().any(|v| !v.is_finite()) {
            worst = f64::INFINITY;
            continue;
        }
        let eig = m.symmetric_eigen().eigenvalues;
        let max = eig.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
        let min = eig.iter().copied().fold(f64::INFINITY, f64::min);
        lowest = lowest.min(min / (R * R));
        worst = worst.max(-min / max);
    }
    check(
        "positive_stiffness",
        worst.max(0.0),
        1e-9,
        format!("lowest eigenvalue of the reference tangent {lowest:.3e} N/m (the bond's stiffness must not be negative)"),
    )
}

/// A law with history: committing a converged state must not change its
/// force (the next step restarts from what was committed), and committing
/// it again must change nothing. Value: the largest relative change.
pub(super) fn history_restarts(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    if law.state_len() == 0 {
        return skipped("history_restarts", "the law keeps no history");
    }
    let mut worst = 0.0f64;
    for _ in 0..cases {
        let c = Case::random(g, 0.05, 0.3);
        let kin = BondKinematics::new(&c.r0, &c.xi, &c.xj, &c.qi, &c.qj);
        let phys = law.physics(R, c.r0.norm());
        let mut h = vec![0.0; law.state_len()];
        let before = law.particle_response(&phys, &kin, &h, false).grad;
        law.commit(&phys, &kin, &mut h);
        let after = law.particle_response(&phys, &kin, &h, false).grad;
        let mut h2 = h.clone();
        law.commit(&phys, &kin, &mut h2);
        let again = law.particle_response(&phys, &kin, &h2, false).grad;
        let norm = before.norm().max(phys.kn * phys.length0 * 1e-9);
        worst = worst
            .max((after - before).norm() / norm)
            .max((again - after).norm() / norm);
    }
    check(
        "history_restarts",
        if worst.is_finite() {
            worst
        } else {
            f64::INFINITY
        },
        1e-8,
        "force of a converged state before and after its commit (and a second commit)",
    )
}
