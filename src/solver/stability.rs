//! The stability limit of the explicit solver: Gershgorin bounds of the
//! largest eigenvalues of M⁻¹K (the bonds' reference tangents and the star
//! coupling) and of M⁻¹C (the bond dashpots), from which `dynamics` takes
//! its critical time step, and the default step the generated LAMMPS inputs
//! use too.

use super::dynamics::DynamicsOptions;
use super::{State, System};
use crate::law::Matrix12;
use crate::specimen::Bond;

/// Adds one bond's 12 × 12 block `m` (in q = (x_i, ω_i, x_j, ω_j)) to the
/// Gershgorin row sums `rows` of |M^{-1/2} m M^{-1/2}|, translations scaled
/// by the mass and rotations by the inertia: the one loop both bounds share.
fn add_row_sums(rows: &mut [f64], bond: &Bond, m: &Matrix12, mass: f64, inertia: f64) {
    let scale = |k: usize| {
        if k % 6 < 3 {
            1.0 / mass.sqrt()
        } else {
            1.0 / inertia.sqrt()
        }
    };
    for a in 0..12 {
        let s: f64 = (0..12)
            .map(|c| (m[(a, c)] * scale(a) * scale(c)).abs())
            .sum();
        let row = if a < 6 {
            6 * bond.i.index() + a
        } else {
            6 * bond.j.index() + a - 6
        };
        rows[row] += s;
    }
}

/// Upper bound of the largest eigenvalue of M⁻¹K over the bonds' reference
/// tangents: Gershgorin's row sums of |M^{-1/2} K M^{-1/2}|. The leapfrog
/// is stable for dt < 2/√λ_max, so dt_crit = 2/√(bound) is safe for the
/// whole lattice (and ≈ 2× smaller than the sharp limit for a uniform one).
pub fn gershgorin_bound(system: &System, mass: f64, inertia: f64) -> f64 {
    let n = system.specimen.len();
    let state = State::reference(n);
    let resp = system.responses(&state, true);
    let mut rows = vec![0.0f64; 6 * n];
    for (b, r) in system.specimen.bonds.iter().zip(&resp) {
        add_row_sums(&mut rows, b, &r.hess, mass, inertia);
    }
    // The star coupling sym(U Wᵀ) (translations only): row sums of its
    // absolute values are at most ½(|U_a| Σ|W| + |W_a| Σ|U|).
    if let Some(st) = system.star_state(&state) {
        for (p, star) in system.star_rows(&st).iter().enumerate() {
            let (nodes, u, w) = system.star_vectors(&st, star, p);
            let su: f64 = u.iter().map(|v| v.abs().sum()).sum();
            let sw: f64 = w.iter().map(|v| v.abs().sum()).sum();
            for (x, &node) in nodes.iter().enumerate() {
                for a in 0..3 {
                    rows[6 * node + a] += 0.5 * (u[x][a].abs() * sw + w[x][a].abs() * su) / mass;
                }
            }
        }
    }
    rows.into_iter().fold(0.0, f64::max)
}

/// Upper bound of the largest eigenvalue of M⁻¹C for the bond dashpots
/// (Gershgorin row sums of |M^{-1/2} C M^{-1/2}|) [1/s]: per bond
/// C = Gᵀ D G, with G the map from the two particles' velocities to the
/// relative velocity at the contact point, v_c = v_j − v_i + h × (ω_i + ω_j)
/// (h = r/2), and D = c_n n nᵀ + c_s (I − n nᵀ), c = 2 ζ √(m/2 · k).
pub fn dashpot_bound(system: &System, mass: f64, inertia: f64, zeta: f64) -> f64 {
    use nalgebra::{Matrix3, SMatrix};
    let n = system.specimen.len();
    let state = State::reference(n);
    let mut rows = vec![0.0f64; 6 * n];
    let m_red = 0.5 * mass;
    for (b, bond) in system.specimen.bonds.iter().enumerate() {
        let r = system.kinematics(&state, b).r;
        let dir = r.normalize();
        let h = 0.5 * r;
        let phys = &system.physics[b];
        let (cn, cs) = (
            2.0 * zeta * (m_red * phys.kn).sqrt(),
            2.0 * zeta * (m_red * phys.ks).sqrt(),
        );
        let nn = dir * dir.transpose();
        let d = cn * nn + cs * (Matrix3::identity() - nn);
        let hx = h.cross_matrix();
        let mut g = SMatrix::<f64, 3, 12>::zeros();
        g.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(-Matrix3::identity()));
        g.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        g.fixed_view_mut::<3, 3>(0, 6)
            .copy_from(&Matrix3::identity());
        g.fixed_view_mut::<3, 3>(0, 9).copy_from(&hx);
        add_row_sums(&mut rows, bond, &(g.transpose() * d * g), mass, inertia);
    }
    rows.into_iter().fold(0.0, f64::max)
}

/// The time step the explicit solver takes for `system` without damping or
/// density scaling: the default safety factor times the Gershgorin bound
/// 2/√λ_max of M⁻¹K \[s\]. The generated LAMMPS inputs step with it too, so
/// that every code's step is safe by the same argument.
pub fn default_time_step(system: &System) -> f64 {
    let mass = system.specimen.particle_mass();
    let r = system.specimen.radius();
    let lambda_max = gershgorin_bound(system, mass, 0.4 * mass * r * r);
    DynamicsOptions::default().safety_factor * 2.0 / lambda_max.sqrt()
}
