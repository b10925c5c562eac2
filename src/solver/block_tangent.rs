//! The iterative path's tangent, assembled straight from the bonds'
//! Hessians into 6 × 6 blocks, one per coupled particle pair.
//!
//! The direct path needs the scalar lower triangle its factorisation reads;
//! the iterative one needs only blocks. Going through the triangle cost
//! 2.3 kB per bond of pattern and index map on top of the blocks (measured
//! on a 20-cell BCC cube), and it was the largest item of the iterative
//! path's memory. Each block row gathers its own particle's bonds in bond
//! order, in parallel, so the bits do not depend on the thread count, and
//! evaluates each of them itself: a bond's Hessian is evaluated twice, once
//! from each end, and no bond's Hessian outlives its use. Holding them all
//! (1.25 kB per bond) was the iterative path's peak memory at 1 M spheres
//! (4.8 GB beside the 2.5 GB tangent), and writing them cost more time than
//! evaluating them twice.

use super::multigrid::{filled_in_parallel, row_parts, Block, BlockCsr};
use super::{State, System};
use nalgebra::{DMatrix, Matrix6, Vector6};
use rayon::prelude::*;

/// The block pattern of a system's tangent: every particle with itself, the
/// two ends of every bond and, with a star term, every pair of nodes of a
/// particle's star.
pub struct BlockTangent {
    row_ptr: Vec<usize>,
    col: Vec<u32>,
}

impl BlockTangent {
    pub fn new(system: &System) -> Self {
        let n = system.specimen.len();
        let mut cols: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .map(|p| {
                let mut c = vec![p as u32];
                c.extend(system.neighbours(p).map(|q| q as u32));
                c
            })
            .collect();
        if system.law.star_term().is_some() {
            for p in 0..n {
                let mut nodes = vec![p];
                nodes.extend(system.neighbours(p));
                for &x in &nodes {
                    cols[x].extend(nodes.iter().map(|&y| y as u32));
                }
            }
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut col = Vec::new();
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            col.extend_from_slice(&c);
            row_ptr.push(col.len());
        }
        BlockTangent { row_ptr, col }
    }

    fn slot(&self, row: usize, col: usize) -> usize {
        let r = self.row_ptr[row]..self.row_ptr[row + 1];
        r.start
            + self.col[r]
                .binary_search(&(col as u32))
                .expect("coupling in the block pattern")
    }

    /// The tangent in `state` from the bonds' Hessians, in the scaled
    /// unknowns (u, ψ = ℓθ), plus the symmetric part of the star coupling;
    /// the rows and columns of the `fixed` unknowns are zero (their
    /// diagonals are set by [`finish`]).
    pub fn assemble(&self, system: &System, state: &State, ell: f64, fixed: &[bool]) -> BlockCsr {
        let star = system.star_context(state);
        let n = self.row_ptr.len() - 1;
        let s: [f64; 12] = std::array::from_fn(|k| if k % 6 < 3 { 1.0 } else { 1.0 / ell });
        // Zeroed in parallel: a fresh array's first touch (its page faults)
        // is a large part of an assembly, shared between the threads so.
        let mut blocks = filled_in_parallel(self.col.len(), Block::zeros());
        let mut rows = row_parts(&mut blocks, &self.row_ptr, 1);
        rows.par_iter_mut()
            .enumerate()
            .with_min_len(256)
            .for_each(|(p, row)| {
                let start = self.row_ptr[p];
                let cols = &self.col[start..self.row_ptr[p + 1]];
                let at = |c: usize| cols.binary_search(&(c as u32)).expect("in pattern");
                let diagonal = at(p);
                for &(b, is_i) in system.bonds_of(p) {
                    let h = system
                        .bond_response(state, b as usize, true, star.as_ref())
                        .hess;
                    // p's own rows of the bond's Hessian: 0..6 if it is i.
                    let (own, other) = if is_i { (0, 6) } else { (6, 0) };
                    let q = system.other_end(b, is_i);
                    let off = at(q);
                    for a in 0..6 {
                        for c in 0..6 {
                            let w = s[own + a];
                            row[diagonal][(a, c)] += h[(own + a, own + c)] * w * s[own + c];
                            row[off][(a, c)] += h[(own + a, other + c)] * w * s[other + c];
                        }
                    }
                }
            });
        drop(rows);
        if let Some(st) = system.star_state(state) {
            // Sequential, in particle order: a star adds to the rows of all
            // its nodes (the volumetric law's smaller specimens).
            for (p, rows) in system.star_rows(&st).iter().enumerate() {
                let (nodes, u, w) = system.star_vectors(&st, rows, p);
                for (x, &nx) in nodes.iter().enumerate() {
                    for (y, &ny) in nodes.iter().enumerate() {
                        let block = &mut blocks[self.slot(nx, ny)];
                        for a in 0..3 {
                            for c in 0..3 {
                                block[(a, c)] += 0.5 * (u[x][a] * w[y][c] + w[x][a] * u[y][c]);
                            }
                        }
                    }
                }
            }
        }
        // Prescribed unknowns are eliminated: their rows and columns empty.
        blocks
            .par_chunks_mut(1024)
            .enumerate()
            .for_each(|(chunk, blocks)| {
                let first = chunk * 1024;
                let mut p = self.row_ptr.partition_point(|&r| r <= first) - 1;
                for (k, block) in blocks.iter_mut().enumerate() {
                    let k = first + k;
                    while self.row_ptr[p + 1] <= k {
                        p += 1;
                    }
                    let q = self.col[k] as usize;
                    for a in 0..6 {
                        if fixed[6 * p + a] {
                            block.set_row(a, &nalgebra::RowVector6::zeros());
                        }
                        if fixed[6 * q + a] {
                            block.set_column(a, &nalgebra::Vector6::zeros());
                        }
                    }
                }
            });
        BlockCsr {
            rows: n,
            cols: n,
            row_ptr: self.row_ptr.clone(),
            col: self.col.clone(),
            blocks,
        }
    }
}

/// The largest diagonal entry over the free unknowns.
pub fn max_free_diagonal(a: &BlockCsr, fixed: &[bool]) -> f64 {
    (0..a.rows)
        .into_par_iter()
        .with_min_len(1024)
        .map(|p| {
            let d = a.diagonal(p);
            (0..6)
                .filter(|&k| !fixed[6 * p + k])
                .map(|k| d[(k, k)])
                .fold(0.0f64, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

/// The local floppy modes a tangent pinned: (particle, unit vector over
/// its six scaled unknowns (u, ℓ θ), zero on the prescribed ones), in
/// particle order. The Newton corrections cannot move along them, so the
/// load on them is a reaction, not a residual the solver can remove
/// (`StaticSolver::solve` measures convergence without it).
pub type PinnedModes = Vec<(usize, Vector6<f64>)>;

/// A particle's pin: the spring over its six unknowns, and the modes it
/// pins.
pub type Pin = (Matrix6<f64>, Vec<Vector6<f64>>);

/// The pin of a particle's local floppy modes: `block` is its diagonal
/// block restricted to its `free` unknowns; every eigenvector whose
/// eigenvalue is below 1e-8 · `max_diag` gets a spring `max_diag` v vᵀ
/// (returned over the six unknowns, with the modes). None when there is
/// none.
pub fn floppy_pin(block: DMatrix<f64>, free: &[usize], max_diag: f64) -> Option<Pin> {
    // Most particles have none: a Cholesky factor of the block less twice
    // the threshold proves it (every eigenvalue above 2e-8 · max diag, far
    // beyond the rounding of a 6 × 6 block) at a fraction of the
    // eigen-decomposition's cost; only the others are decomposed. (The
    // paper's cube: 5,488 decompositions a tangent before.)
    let n = block.nrows();
    let margin = DMatrix::<f64>::identity(n, n) * (2e-8 * max_diag);
    if (&block - margin).cholesky().is_some() {
        return None;
    }
    let eig = block.symmetric_eigen();
    let mut add = Matrix6::zeros();
    let mut modes = Vec::new();
    for (k, &lam) in eig.eigenvalues.iter().enumerate() {
        if lam < 1e-8 * max_diag {
            let v = eig.eigenvectors.column(k);
            for (x, &a) in free.iter().enumerate() {
                for (y, &b) in free.iter().enumerate() {
                    add[(a, b)] += max_diag * v[x] * v[y];
                }
            }
            let mut mode = Vector6::zeros();
            for (x, &a) in free.iter().enumerate() {
                mode[a] = v[x];
            }
            modes.push(mode);
        }
    }
    (!modes.is_empty()).then_some((add, modes))
}

/// Pins every particle's local floppy modes in the block tangent (as the
/// direct path does in its triangle; see `StaticSolver`), and returns them.
pub fn pin_local_floppy_modes(a: &mut BlockCsr, fixed: &[bool]) -> PinnedModes {
    let max_diag = max_free_diagonal(a, fixed);
    let pins: Vec<(usize, Pin)> = (0..a.rows)
        .into_par_iter()
        .with_min_len(256)
        .filter_map(|p| {
            let free: Vec<usize> = (0..6).filter(|&k| !fixed[6 * p + k]).collect();
            if free.is_empty() {
                return None;
            }
            let d = a.diagonal(p);
            let block = DMatrix::from_fn(free.len(), free.len(), |x, y| d[(free[x], free[y])]);
            floppy_pin(block, &free, max_diag).map(|pin| (p, pin))
        })
        .collect();
    let mut pinned = PinnedModes::new();
    for (p, (add, modes)) in pins {
        *a.diagonal_mut(p) += add;
        pinned.extend(modes.into_iter().map(|m| (p, m)));
    }
    pinned
}

/// The iteration matrix from the assembled tangent: σ on every free
/// diagonal, `scale` on every prescribed one (an identity row, which keeps
/// every block 6 × 6).
pub fn finish(a: &mut BlockCsr, fixed: &[bool], sigma: f64, scale: f64) {
    shift(a, fixed, sigma);
    for p in 0..a.rows {
        let d = a.diagonal_mut(p);
        for k in (0..6).filter(|&k| fixed[6 * p + k]) {
            d[(k, k)] = scale;
        }
    }
}

/// Adds `sigma` to every free diagonal (a change of shift).
pub fn shift(a: &mut BlockCsr, fixed: &[bool], sigma: f64) {
    for p in 0..a.rows {
        let d = a.diagonal_mut(p);
        for k in 0..6 {
            if !fixed[6 * p + k] {
                d[(k, k)] += sigma;
            }
        }
    }
}
