//! The static solver's direct path: the scalar lower triangle of the
//! tangent over the free unknowns, assembled from the bonds' blocks (and
//! the star couplings), its local floppy modes pinned, and its sparse
//! Cholesky (or LDLᵀ) factor in nested-dissection order. `statics` drives
//! it; the iterative path's counterpart is `block_tangent` + `multigrid`.

use super::block_tangent;
use super::sparse::{Factor, Factorizer, LowerPattern};
use super::statics::NONE;
use super::{State, System};
use crate::error::Result;
use crate::law::ParticleResponse;
use rayon::prelude::*;

/// The direct path: the scalar lower triangle of the free unknowns, where
/// each bond's blocks go in it, and its sparse Cholesky factor.
pub(super) struct Direct {
    pub(super) pattern: LowerPattern,
    pub(super) diag_slots: Vec<[u32; 36]>,
    pub(super) off_slots: Vec<[u32; 36]>,
    pub(super) factorizer: Factorizer,
    pub(super) factor: Option<Factor>,
    pub(super) values: Vec<f64>,
}

impl Direct {
    /// The scalar lower triangle of the free unknowns (each particle with
    /// itself, every bond, and with a star term every pair of a star's
    /// nodes), where each bond's blocks go in it, and the symbolic
    /// factorisation in nested-dissection order.
    pub(super) fn new(system: &System, free_index: &[u32], nfree: usize) -> Result<Self> {
        let n = system.specimen.len();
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
                nodes.extend(system.neighbours(p));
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
        let factorizer = Factorizer::new(&pattern, Some(&order), faer::Par::Seq)?;
        let values = vec![0.0; pattern.nnz()];
        Ok(Direct {
            pattern,
            diag_slots,
            off_slots,
            factorizer,
            factor: None,
            values,
        })
    }

    /// The tangent in `state`, assembled and pinned, ready to factorise;
    /// the modes pinned.
    pub(super) fn refresh(
        &mut self,
        system: &System,
        state: &State,
        ell: f64,
        free_index: &[u32],
    ) -> block_tangent::PinnedModes {
        self.assemble(
            system,
            state,
            &system.responses(state, true),
            ell,
            free_index,
        );
        self.pin_local_floppy_modes()
    }

    pub(super) fn max_diagonal(&self) -> f64 {
        (0..self.pattern.n)
            .map(|c| self.values[self.pattern.col_ptr[c]])
            .fold(0.0f64, f64::max)
    }

    /// Fills the tangent values in bond order, then the star couplings in
    /// particle order (deterministic). A star term without an energy has a
    /// non-symmetric tangent: its symmetric part is used (Newton then
    /// converges linearly, the residual stays exact).
    pub(super) fn assemble(
        &mut self,
        system: &System,
        state: &State,
        responses: &[ParticleResponse],
        ell: f64,
        free_index: &[u32],
    ) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
        let s: [f64; 12] = std::array::from_fn(|k| if k % 6 < 3 { 1.0 } else { 1.0 / ell });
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
                                let (r, col) = (free_index[6 * nx + a], free_index[6 * ny + c]);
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
    /// modes are mechanisms whose direction turns as the specimen deforms,
    /// so a reused tangent would see residual components along them; the
    /// pin keeps the Newton update from amplifying those. The residual is
    /// always the true energy gradient. A pinned mode has no stiffness to
    /// first order, so no correction can remove a load on it; at large
    /// strain one can carry a small load at second order (the hinges of a
    /// slender strip's edge particles at 25 %, 3e-8 N each), which the
    /// solver reports as a reaction of the pin (`SolveStats::pinned_ratio`).
    /// Returns the pinned modes.
    pub(super) fn pin_local_floppy_modes(&mut self) -> block_tangent::PinnedModes {
        let max_diag = self.max_diagonal();
        let pins: Vec<(usize, block_tangent::Pin)> = (0..self.diag_slots.len())
            .into_par_iter()
            .filter_map(|p| {
                let slots = &self.diag_slots[p];
                let free: Vec<usize> = (0..6).filter(|&a| slots[a * 6 + a] != NONE).collect();
                if free.is_empty() {
                    return None;
                }
                let block = nalgebra::DMatrix::from_fn(free.len(), free.len(), |x, y| {
                    let (a, b) = (free[x].max(free[y]), free[x].min(free[y]));
                    self.values[slots[a * 6 + b] as usize]
                });
                block_tangent::floppy_pin(block, &free, max_diag).map(|pin| (p, pin))
            })
            .collect();
        let mut pinned = block_tangent::PinnedModes::new();
        for (p, (add, modes)) in pins {
            pinned.extend(modes.into_iter().map(|m| (p, m)));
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
        pinned
    }
}
