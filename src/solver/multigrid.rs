//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996)
//! preconditioning conjugate gradients for the static solver's Newton
//! correction on specimens too big to factorise.
//!
//! Every unknown belongs to a particle (u and ψ = ℓθ, six per particle), so
//! the matrices are stored as 6 × 6 blocks, one per coupled particle pair;
//! a prescribed degree of freedom keeps its row as an identity row, which
//! keeps every block 6 × 6 at every level. The near-null space of a bonded
//! packing is its six rigid-body motions (u = t + ω × x, θ = ω); each
//! aggregate of particles carries them to the next level, so that the coarse
//! levels represent the smooth, nearly rigid motions the block-Jacobi
//! smoother cannot reduce, and the iteration count does not grow with the
//! specimen. All products are row-parallel with each row summed in a fixed
//! order, and every dot product is an ordered sum, so the bits do not depend
//! on the thread count.

use super::ordered_sums;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};
use rayon::prelude::*;

pub type Block = Matrix6<f64>;
/// A block row's near-null space: the six rigid-body motions, and the gear
/// motions (three columns; zero without a sublattice colouring).
type NearNull = [Block; 2];
type Vec6 = Vector6<f64>;

/// A block-sparse matrix of 6 × 6 blocks in compressed rows (columns sorted).
#[derive(Debug, Clone, Default)]
pub struct BlockCsr {
    pub rows: usize,
    pub cols: usize,
    pub row_ptr: Vec<usize>,
    pub col: Vec<u32>,
    pub blocks: Vec<Block>,
}

impl BlockCsr {
    /// From each row's (column, block) entries, already sorted by column.
    fn from_rows(cols: usize, rows: Vec<Vec<(u32, Block)>>) -> Self {
        let mut row_ptr = Vec::with_capacity(rows.len() + 1);
        row_ptr.push(0);
        let nnz = rows.iter().map(Vec::len).sum();
        let (mut col, mut blocks) = (Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        for row in &rows {
            for &(c, b) in row {
                col.push(c);
                blocks.push(b);
            }
            row_ptr.push(col.len());
        }
        BlockCsr {
            rows: rows.len(),
            cols,
            row_ptr,
            col,
            blocks,
        }
    }

    fn row(&self, i: usize) -> impl Iterator<Item = (usize, &Block)> {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        self.col[r.clone()]
            .iter()
            .map(|&c| c as usize)
            .zip(&self.blocks[r])
    }

    /// The diagonal block of row `i` (zero if absent).
    pub fn diagonal(&self, i: usize) -> Block {
        self.row(i)
            .find(|&(c, _)| c == i)
            .map_or(Block::zeros(), |(_, b)| *b)
    }

    /// y = A x, each row in parallel.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(6)
            .enumerate()
            .with_min_len(256)
            .for_each(|(i, yi)| {
                let mut acc = Vec6::zeros();
                for (c, b) in self.row(i) {
                    acc += b * Vec6::from_column_slice(&x[6 * c..6 * c + 6]);
                }
                yi.copy_from_slice(acc.as_slice());
            });
    }

    /// The transpose (blocks transposed), rows in column order.
    fn transpose(&self) -> BlockCsr {
        let mut rows: Vec<Vec<(u32, Block)>> = vec![Vec::new(); self.cols];
        for i in 0..self.rows {
            for (c, b) in self.row(i) {
                rows[c].push((i as u32, b.transpose()));
            }
        }
        BlockCsr::from_rows(self.rows, rows)
    }

    /// The product self · other, each row in parallel; each row's blocks
    /// are accumulated in the order the terms appear (deterministic).
    fn times(&self, other: &BlockCsr) -> BlockCsr {
        assert_eq!(self.cols, other.rows);
        let rows: Vec<Vec<(u32, Block)>> = (0..self.rows)
            .into_par_iter()
            .with_min_len(64)
            .map_init(
                || vec![u32::MAX; other.cols],
                |slot, i| {
                    let mut row: Vec<(u32, Block)> = Vec::new();
                    for (k, a) in self.row(i) {
                        for (j, b) in other.row(k) {
                            let s = &mut slot[j];
                            if *s == u32::MAX {
                                *s = row.len() as u32;
                                row.push((j as u32, a * b));
                            } else {
                                row[*s as usize].1 += a * b;
                            }
                        }
                    }
                    for &(j, _) in &row {
                        slot[j as usize] = u32::MAX;
                    }
                    row.sort_unstable_by_key(|e| e.0);
                    row
                },
            )
            .collect();
        BlockCsr::from_rows(other.cols, rows)
    }

    /// The largest |entry| on the diagonal.
    fn max_diagonal(&self) -> f64 {
        (0..self.rows)
            .map(|i| {
                let d = self.diagonal(i);
                (0..6).map(|a| d[(a, a)].abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }
}

/// Where each entry of the static solver's lower-triangular tangent goes in
/// the block matrix, built once per specimen: the assembly stays the one the
/// direct path uses, and the iterative path copies it into 6 × 6 blocks.
pub struct BlockLayout {
    structure: BlockCsr,
    /// Per lower-triangle entry: its flat index (block · 36 + column-major
    /// offset) and that of its mirror (usize::MAX on the diagonal).
    targets: Vec<[usize; 2]>,
    /// Flat index of each free unknown's diagonal, and of each prescribed one.
    free_diagonal: Vec<usize>,
    fixed_diagonal: Vec<usize>,
    /// The padded index (6 p + k) of each free unknown.
    pub padded: Vec<usize>,
}

impl BlockLayout {
    pub fn new(pattern: &super::sparse::LowerPattern, fixed: &[bool]) -> Self {
        let n = fixed.len() / 6;
        let padded: Vec<usize> = (0..fixed.len()).filter(|&k| !fixed[k]).collect();
        let mut cols: Vec<Vec<u32>> = (0..n).map(|p| vec![p as u32]).collect();
        for c in 0..pattern.n {
            let pc = padded[c] / 6;
            for &r in &pattern.row_idx[pattern.col_ptr[c]..pattern.col_ptr[c + 1]] {
                let pr = padded[r] / 6;
                if pr != pc {
                    cols[pr].push(pc as u32);
                    cols[pc].push(pr as u32);
                }
            }
        }
        let rows: Vec<Vec<(u32, Block)>> = cols
            .into_par_iter()
            .map(|mut c| {
                c.sort_unstable();
                c.dedup();
                c.into_iter().map(|j| (j, Block::zeros())).collect()
            })
            .collect();
        let structure = BlockCsr::from_rows(n, rows);
        let flat = |k_row: usize, k_col: usize| -> usize {
            let (pr, pc) = (k_row / 6, k_col / 6);
            let r = structure.row_ptr[pr]..structure.row_ptr[pr + 1];
            let at = structure.col[r.clone()]
                .binary_search(&(pc as u32))
                .expect("block in the layout");
            36 * (r.start + at) + 6 * (k_col % 6) + k_row % 6
        };
        let mut targets = Vec::with_capacity(pattern.nnz());
        for c in 0..pattern.n {
            for &r in &pattern.row_idx[pattern.col_ptr[c]..pattern.col_ptr[c + 1]] {
                let (kr, kc) = (padded[r], padded[c]);
                let mirror = if r == c { usize::MAX } else { flat(kc, kr) };
                targets.push([flat(kr, kc), mirror]);
            }
        }
        let free_diagonal = padded.iter().map(|&k| flat(k, k)).collect();
        let fixed_diagonal = (0..fixed.len())
            .filter(|&k| fixed[k])
            .map(|k| flat(k, k))
            .collect();
        BlockLayout {
            structure,
            targets,
            free_diagonal,
            fixed_diagonal,
            padded,
        }
    }

    /// The block matrix of the lower-triangle `values` plus σ on the free
    /// diagonal; a prescribed unknown gets the identity row `scale`·I.
    pub fn fill(&self, values: &[f64], sigma: f64, scale: f64) -> BlockCsr {
        let mut m = self.structure.clone();
        for (v, t) in values.iter().zip(&self.targets) {
            m.blocks[t[0] / 36][t[0] % 36] += v;
            if t[1] != usize::MAX {
                m.blocks[t[1] / 36][t[1] % 36] += v;
            }
        }
        for &k in &self.free_diagonal {
            m.blocks[k / 36][k % 36] += sigma;
        }
        for &k in &self.fixed_diagonal {
            m.blocks[k / 36][k % 36] = scale;
        }
        m
    }

    /// A vector over the free unknowns, padded with zeros.
    pub fn pad(&self, free: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; 6 * self.structure.rows];
        for (&k, &v) in self.padded.iter().zip(free) {
            out[k] = v;
        }
        out
    }

    /// The free unknowns of a padded vector.
    pub fn unpad(&self, padded: &[f64]) -> Vec<f64> {
        self.padded.iter().map(|&k| padded[k]).collect()
    }
}

/// Σ a_k b_k in a fixed order (the same bits for any thread count).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    ordered_sums(a.len(), &mut Vec::new(), |k| [a[k] * b[k]])[0]
}

/// Inverse of a symmetric block that should be positive definite; a block
/// that is not (a coarse unknown the near-null space left empty, a
/// mechanism) is inverted on its positive part, so the smoother stays
/// symmetric positive semi-definite.
fn invert_spd(b: &Block) -> Block {
    if let Some(c) = b.cholesky() {
        return c.inverse();
    }
    let e = b.symmetric_eigen();
    let top = e.eigenvalues.iter().cloned().fold(0.0f64, f64::max);
    let mut inv = Block::zeros();
    for k in 0..6 {
        let lam = e.eigenvalues[k];
        if lam > 1e-12 * top {
            let v = e.eigenvectors.column(k);
            inv += (v * v.transpose()) / lam;
        }
    }
    inv
}

/// One level of the hierarchy: its matrix, block-Jacobi inverse and
/// Chebyshev bounds, and the prolongation to it from the next.
struct Level {
    a: BlockCsr,
    diag_inv: Vec<Block>,
    /// Upper bound of the spectrum of D⁻¹A (power iteration, ×1.1).
    lambda_max: f64,
    /// Prolongation from the next level and its transpose (none on the
    /// coarsest).
    p: Option<(BlockCsr, BlockCsr)>,
}

/// The coarsest level's solver: a dense LLᵀ of its matrix (faer, one
/// thread: the same bits for any pool), or, when a mechanism left it
/// singular, the inverse on its positive eigenspace.
enum Coarsest {
    Cholesky(faer::Mat<f64>),
    Pseudo(DMatrix<f64>),
}

impl Coarsest {
    fn new(a: &BlockCsr) -> Self {
        let matrix = dense(a);
        let n = matrix.nrows();
        let mut l = faer::Mat::<f64>::from_fn(n, n, |i, j| matrix[(i, j)]);
        let mut mem = faer::dyn_stack::MemBuffer::new(
            faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                n,
                faer::Par::Seq,
                Default::default(),
            ),
        );
        let factored = faer::linalg::cholesky::llt::factor::cholesky_in_place(
            l.as_mut(),
            Default::default(),
            faer::Par::Seq,
            faer::dyn_stack::MemStack::new(&mut mem),
            Default::default(),
        );
        if factored.is_ok() {
            return Coarsest::Cholesky(l);
        }
        let e = matrix.symmetric_eigen();
        let top = e.eigenvalues.iter().cloned().fold(0.0f64, f64::max);
        let mut inv = DMatrix::zeros(n, n);
        for k in 0..n {
            let lam = e.eigenvalues[k];
            if lam > 1e-12 * top {
                let v = e.eigenvectors.column(k);
                inv += (v * v.transpose()) / lam;
            }
        }
        Coarsest::Pseudo(inv)
    }

    fn solve(&self, b: &[f64], x: &mut [f64]) {
        match self {
            Coarsest::Cholesky(l) => {
                x.copy_from_slice(b);
                let n = b.len();
                let rhs = faer::MatMut::from_column_major_slice_mut(x, n, 1);
                let mut mem = faer::dyn_stack::MemBuffer::new(
                    faer::linalg::cholesky::llt::solve::solve_in_place_scratch::<f64>(
                        n,
                        1,
                        faer::Par::Seq,
                    ),
                );
                faer::linalg::cholesky::llt::solve::solve_in_place_with_conj(
                    l.as_ref(),
                    faer::Conj::No,
                    rhs,
                    faer::Par::Seq,
                    faer::dyn_stack::MemStack::new(&mut mem),
                );
            }
            Coarsest::Pseudo(inv) => {
                let s = inv * DVector::from_column_slice(b);
                x.copy_from_slice(s.as_slice());
            }
        }
    }
}

/// The multigrid hierarchy: a symmetric positive (semi-)definite
/// preconditioner M⁻¹ ≈ A⁻¹ applied by one V-cycle.
pub struct Hierarchy {
    levels: Vec<Level>,
    coarsest: Coarsest,
}

/// Degree of the Chebyshev smoother (pre and post).
const CHEBYSHEV_DEGREE: usize = 2;
/// Chebyshev targets [λmax / 30, λmax]: the upper part of the spectrum that
/// the coarse levels do not represent (the usual choice in ML and MueLu).
const CHEBYSHEV_RATIO: f64 = 30.0;
/// Levels stop coarsening at this many block rows: solved densely.
const COARSEST_BLOCKS: usize = 240;
const MAX_LEVELS: usize = 10;

/// The six rigid-body motions of particle at `x` about `centre`, in the
/// scaled unknowns (u, ψ = ℓθ): columns t_x, t_y, t_z, ω_x, ω_y, ω_z.
fn rigid_modes(x: &Vector3<f64>, centre: &Vector3<f64>, ell: f64) -> Block {
    let d = x - centre;
    let mut b = Block::zeros();
    for a in 0..3 {
        b[(a, a)] = 1.0;
        let mut e = Vector3::zeros();
        e[a] = 1.0;
        let u = e.cross(&d);
        for c in 0..3 {
            b[(c, 3 + a)] = u[c];
        }
        b[(3 + a, 3 + a)] = ell;
    }
    b
}

impl Hierarchy {
    /// Builds the hierarchy of `a` (block rows = particles at `positions`;
    /// `fixed` the six flags per particle, whose rows of the near-null space
    /// are zero; `ell` the rotation scale).
    ///
    /// With a two-colouring of the bond graph (`sublattice`: ±1 per
    /// particle, BCC and simple cubic), the gear motions join the near-null
    /// space: on a bipartite lattice a gear rotation modulated by a long
    /// wave costs almost nothing, and without it the iterations grow with
    /// the specimen (measured: 7 → 18 per correction from 6 to 20 BCC
    /// cells, flat for FCC).
    pub fn new(
        a: BlockCsr,
        positions: &[Vector3<f64>],
        fixed: &[bool],
        ell: f64,
        sublattice: Option<&[i8]>,
    ) -> Self {
        let groups = if sublattice.is_some() { 2 } else { 1 };
        // Near-null space of the finest level, per particle, before the
        // aggregates are known: the modes are re-centred per aggregate.
        let mut near_null: Vec<NearNull> = Vec::new();
        let mut levels = Vec::new();
        let mut current = a;
        let mut first = true;
        while current.rows > COARSEST_BLOCKS && levels.len() + 1 < MAX_LEVELS {
            let theta = STRENGTH * 0.5f64.powi(levels.len() as i32);
            // The finest level's nodes are particles; a coarse level's are
            // aggregates, each `groups` block rows.
            let per_node = if levels.is_empty() { 1 } else { groups };
            let aggregates = aggregate(&current, theta, per_node);
            let count = aggregates
                .iter()
                .filter(|&&g| g != ISOLATED)
                .map(|&g| g as usize + 1)
                .max()
                .unwrap_or(0);
            if count == 0 || 2 * count * per_node > current.rows {
                break; // no useful coarsening left
            }
            if first {
                let mut centre = vec![(Vector3::zeros(), 0.0); count];
                for (p, &g) in aggregates.iter().enumerate() {
                    if g != ISOLATED {
                        centre[g as usize].0 += positions[p];
                        centre[g as usize].1 += 1.0;
                    }
                }
                near_null = (0..current.rows)
                    .map(|p| {
                        let Some(&(s, n)) = centre.get(aggregates[p] as usize) else {
                            return [Block::zeros(); 2];
                        };
                        let mut b = rigid_modes(&positions[p], &(s / n), ell);
                        let mut gear = Block::zeros();
                        if let Some(colour) = sublattice {
                            for axis in 0..3 {
                                gear[(3 + axis, axis)] = f64::from(colour[p]) * ell;
                            }
                        }
                        for k in 0..6 {
                            if fixed[6 * p + k] {
                                b.set_row(k, &nalgebra::RowVector6::zeros());
                                gear.set_row(k, &nalgebra::RowVector6::zeros());
                            }
                        }
                        [b, gear]
                    })
                    .collect();
                first = false;
            }
            let (tentative, coarse_near_null) = tentative(&aggregates, count, &near_null, groups);
            let (diag_inv, lambda_max) = smoother(&current);
            // P = (I − ω D⁻¹ A) P_tent, ω = 4 / (3 λmax): the prolongation
            // smoothed once so that the coarse basis has low energy.
            let omega = 4.0 / (3.0 * lambda_max);
            let ap = current.times(&tentative);
            let rows: Vec<Vec<(u32, Block)>> = diag_inv
                .par_iter()
                .enumerate()
                .with_min_len(256)
                .map(|(i, d_inv)| {
                    let mut row: Vec<(u32, Block)> = ap
                        .row(i)
                        .map(|(c, b)| (c as u32, -omega * d_inv * b))
                        .collect();
                    for (g, t) in tentative.row(i) {
                        match row.binary_search_by_key(&(g as u32), |e| e.0) {
                            Ok(k) => row[k].1 += t,
                            Err(k) => row.insert(k, (g as u32, *t)),
                        }
                    }
                    row
                })
                .collect();
            let p = BlockCsr::from_rows(groups * count, rows);
            let pt = p.transpose();
            let ap = current.times(&p);
            let mut coarse = pt.times(&ap);
            // A coarse unknown the near-null space left empty (an aggregate
            // of prescribed particles) is decoupled: an identity row.
            let scale = coarse.max_diagonal().max(f64::MIN_POSITIVE);
            for i in 0..coarse.rows {
                for k in coarse.row_ptr[i]..coarse.row_ptr[i + 1] {
                    if coarse.col[k] as usize == i {
                        for a in 0..6 {
                            if coarse.blocks[k][(a, a)].abs() <= 1e-14 * scale {
                                coarse.blocks[k][(a, a)] = scale;
                            }
                        }
                    }
                }
            }
            levels.push(Level {
                a: current,
                diag_inv,
                lambda_max,
                p: Some((p, pt)),
            });
            near_null = coarse_near_null;
            current = coarse;
        }
        let coarsest = Coarsest::new(&current);
        let (diag_inv, lambda_max) = (Vec::new(), 0.0);
        levels.push(Level {
            a: current,
            diag_inv,
            lambda_max,
            p: None,
        });
        Hierarchy { levels, coarsest }
    }

    /// Levels, with the block rows of each.
    pub fn sizes(&self) -> Vec<usize> {
        self.levels.iter().map(|l| l.a.rows).collect()
    }

    /// Operator complexity: Σ blocks over all levels / blocks of the finest.
    pub fn complexity(&self) -> f64 {
        let total: usize = self.levels.iter().map(|l| l.a.blocks.len()).sum();
        total as f64 / self.levels[0].a.blocks.len().max(1) as f64
    }

    /// The finest level's matrix.
    pub fn matrix(&self) -> &BlockCsr {
        &self.levels[0].a
    }

    /// z = M⁻¹ r by one V-cycle.
    pub fn precondition(&self, r: &[f64], z: &mut [f64]) {
        self.cycle(0, r, z);
    }

    fn cycle(&self, k: usize, b: &[f64], x: &mut [f64]) {
        let level = &self.levels[k];
        let Some((p, pt)) = &level.p else {
            self.coarsest.solve(b, x);
            return;
        };
        x.iter_mut().for_each(|v| *v = 0.0);
        chebyshev(level, b, x, true);
        let mut r = vec![0.0; b.len()];
        level.a.apply(x, &mut r);
        r.par_iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let mut rc = vec![0.0; 6 * pt.rows];
        pt.apply(&r, &mut rc);
        let mut xc = vec![0.0; rc.len()];
        self.cycle(k + 1, &rc, &mut xc);
        let mut correction = vec![0.0; b.len()];
        p.apply(&xc, &mut correction);
        x.par_iter_mut()
            .zip(&correction)
            .for_each(|(xi, ci)| *xi += ci);
        chebyshev(level, b, x, false);
    }
}

/// Each block row of `a` as a dense matrix (the coarsest level).
fn dense(a: &BlockCsr) -> DMatrix<f64> {
    let n = 6 * a.rows;
    let mut m = DMatrix::zeros(n, n);
    for i in 0..a.rows {
        for (c, b) in a.row(i) {
            m.view_mut((6 * i, 6 * c), (6, 6)).copy_from(b);
        }
    }
    m
}

/// Block-Jacobi inverses and an upper bound of the spectrum of D⁻¹A (15
/// power iterations from a fixed start, ×1.1: the usual safety margin).
fn smoother(a: &BlockCsr) -> (Vec<Block>, f64) {
    let diag_inv: Vec<Block> = (0..a.rows)
        .into_par_iter()
        .with_min_len(256)
        .map(|i| invert_spd(&a.diagonal(i)))
        .collect();
    let n = 6 * a.rows;
    // A fixed, non-smooth start (not random: the same bits every run).
    let mut x: Vec<f64> = (0..n)
        .map(|k| 1.0 + ((k * 7919) % 13) as f64 / 13.0)
        .collect();
    let mut y = vec![0.0; n];
    let mut lambda = 1.0;
    for _ in 0..15 {
        let norm = dot(&x, &x).sqrt();
        x.iter_mut().for_each(|v| *v /= norm);
        a.apply(&x, &mut y);
        apply_blocks(&diag_inv, &mut y);
        lambda = dot(&x, &y);
        std::mem::swap(&mut x, &mut y);
    }
    let norm = dot(&x, &x).sqrt();
    (diag_inv, 1.1 * lambda.max(norm).max(f64::MIN_POSITIVE))
}

/// v ← blockdiag(d) v.
fn apply_blocks(d: &[Block], v: &mut [f64]) {
    v.par_chunks_mut(6)
        .zip(d)
        .with_min_len(256)
        .for_each(|(vi, di)| {
            let w = di * Vec6::from_column_slice(vi);
            vi.copy_from_slice(w.as_slice());
        });
}

/// Chebyshev smoothing of A x = b from x, preconditioned by block Jacobi,
/// aimed at the eigenvalues of D⁻¹A in [λmax/30, λmax] (Saad, Iterative
/// Methods, alg. 12.1), from zero when `from_zero`. The polynomial is fixed, so pre- and post-smoothing
/// are the same symmetric operator and the V-cycle is symmetric.
fn chebyshev(level: &Level, b: &[f64], x: &mut [f64], from_zero: bool) {
    let (hi, lo) = (level.lambda_max, level.lambda_max / CHEBYSHEV_RATIO);
    let (theta, delta) = (0.5 * (hi + lo), 0.5 * (hi - lo));
    let sigma = theta / delta;
    // From x = 0 (pre-smoothing) the residual is b: one product saved.
    let mut r = b.to_vec();
    if !from_zero {
        level.a.apply(x, &mut r);
        r.par_iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    }
    let mut z = r.clone();
    apply_blocks(&level.diag_inv, &mut z);
    let mut d: Vec<f64> = z.iter().map(|v| v / theta).collect();
    let mut rho = 1.0 / sigma;
    let mut ad = vec![0.0; b.len()];
    for step in 0..CHEBYSHEV_DEGREE {
        x.par_iter_mut().zip(&d).for_each(|(xi, di)| *xi += di);
        if step + 1 == CHEBYSHEV_DEGREE {
            break;
        }
        level.a.apply(&d, &mut ad);
        r.par_iter_mut().zip(&ad).for_each(|(ri, a)| *ri -= a);
        z.copy_from_slice(&r);
        apply_blocks(&level.diag_inv, &mut z);
        let rho_next = 1.0 / (2.0 * sigma - rho);
        let (c1, c2) = (rho_next * rho, 2.0 * rho_next / delta);
        d.par_iter_mut()
            .zip(&z)
            .for_each(|(di, zi)| *di = c1 * *di + c2 * zi);
        rho = rho_next;
    }
}

/// Strength of connection: block j is a strong neighbour of row i if
/// ‖A_ij‖ ≥ θ √(‖A_ii‖ ‖A_jj‖) (Frobenius norms), θ = 0.08 · 2^(−level)
/// (Vaněk et al.'s values). On the finest level every bond is strong; on the
/// coarse ones the Galerkin products add weak couplings that would make every
/// aggregate's neighbourhood overlap and stall the coarsening, while the
/// halving keeps the ~26 neighbours of a coarse 3-D aggregate (each about
/// 1/26 of the diagonal) strong.
const STRENGTH: f64 = 0.08;

/// The strong neighbours of each node (the node itself excluded), a node
/// being `per_node` consecutive block rows (the rigid and gear rows of one
/// coarse aggregate): norms are taken over all blocks between two nodes.
fn strong_graph(a: &BlockCsr, theta: f64, per_node: usize) -> Vec<Vec<u32>> {
    let nodes = a.rows / per_node;
    let couplings: Vec<Vec<(u32, f64)>> = (0..nodes)
        .into_par_iter()
        .with_min_len(256)
        .map(|u| {
            let mut row: Vec<(u32, f64)> = Vec::new();
            for r in per_node * u..per_node * (u + 1) {
                for (c, b) in a.row(r) {
                    let v = (c / per_node) as u32;
                    let w = b.norm_squared();
                    match row.iter_mut().find(|e| e.0 == v) {
                        Some(e) => e.1 += w,
                        None => row.push((v, w)),
                    }
                }
            }
            row.sort_unstable_by_key(|e| e.0);
            row
        })
        .collect();
    let diagonal: Vec<f64> = couplings
        .iter()
        .enumerate()
        .map(|(u, row)| {
            row.iter()
                .find(|e| e.0 as usize == u)
                .map_or(0.0, |e| e.1.sqrt())
        })
        .collect();
    couplings
        .par_iter()
        .enumerate()
        .with_min_len(256)
        .map(|(u, row)| {
            row.iter()
                .filter(|&&(v, w)| {
                    let v = v as usize;
                    v != u && w.sqrt() >= theta * (diagonal[u] * diagonal[v]).sqrt()
                })
                .map(|e| e.0)
                .collect()
        })
        .collect()
}

/// Greedy aggregation of the strong graph of nodes (Vaněk et al.): a node
/// whose strong neighbours are all free seeds an aggregate with them; nodes
/// left over join the aggregate of a strong neighbour, or seed one with their
/// free neighbours. A node without strong neighbours (a prescribed
/// particle's identity row) is left out of the coarse levels: the smoother
/// solves it exactly. Sequential, in node order: the aggregates do not
/// depend on the thread count. Returned per block row.
fn aggregate(a: &BlockCsr, theta: f64, per_node: usize) -> Vec<u32> {
    let graph = strong_graph(a, theta, per_node);
    let nodes = graph.len();
    let mut agg = vec![FREE; nodes];
    let mut count = 0u32;
    for i in 0..nodes {
        if graph[i].is_empty() {
            agg[i] = ISOLATED;
        }
    }
    for i in 0..nodes {
        if agg[i] != FREE || graph[i].iter().any(|&c| agg[c as usize] != FREE) {
            continue;
        }
        for &c in &graph[i] {
            agg[c as usize] = count;
        }
        agg[i] = count;
        count += 1;
    }
    let seeded = agg.clone();
    for i in 0..nodes {
        if agg[i] == FREE {
            if let Some(&c) = graph[i].iter().find(|&&c| seeded[c as usize] != FREE) {
                agg[i] = seeded[c as usize];
            }
        }
    }
    for i in 0..nodes {
        if agg[i] == FREE {
            for &c in &graph[i] {
                if agg[c as usize] == FREE {
                    agg[c as usize] = count;
                }
            }
            agg[i] = count;
            count += 1;
        }
    }
    (0..a.rows).map(|r| agg[r / per_node]).collect()
}

/// Aggregation marks: not yet aggregated, and left out of the coarse levels.
const FREE: u32 = u32::MAX;
const ISOLATED: u32 = u32::MAX - 1;

/// Orthonormalisation from a Gram matrix G = BᵀB = V Λ Vᵀ: (V Λ^{-1/2},
/// Λ^{1/2} Vᵀ) on the directions with λ > 1e-10 `reference` (zero
/// columns and rows elsewhere), so that Q = B V Λ^{-1/2} has orthonormal
/// columns and B = Q R on the spanned directions.
fn orthonormaliser(gram: &Block, reference: f64) -> (Block, Block) {
    let e = gram.symmetric_eigen();
    let (mut to_q, mut r) = (Block::zeros(), Block::zeros());
    for k in 0..6 {
        let lam = e.eigenvalues[k];
        if lam > 1e-10 * reference && lam > 0.0 {
            let v = e.eigenvectors.column(k);
            to_q.set_column(k, &(v / lam.sqrt()));
            r.set_row(k, &(v.transpose() * lam.sqrt()));
        }
    }
    (to_q, r)
}

/// The largest eigenvalue of a symmetric positive semi-definite block.
fn top_eigenvalue(g: &Block) -> f64 {
    g.symmetric_eigenvalues()
        .iter()
        .cloned()
        .fold(0.0f64, f64::max)
}

/// The tentative prolongation: per aggregate, its near-null space
/// orthonormalised, the rigid group first (B_r = Q_r R_r) and then, with
/// two groups, the gear group orthogonalised against it
/// (B_g = Q_r C + Q_g R_g). Each group is one coarse block row (rigid:
/// 2g, gear: 2g + 1), and [R_r, C] and [0, R_g] are the coarse level's near-null
/// space. Directions an aggregate does not span (all its rows prescribed; a
/// gear motion of a single particle, which is a rigid rotation) get zero
/// columns; a row left out has no entries.
fn tentative(
    aggregates: &[u32],
    count: usize,
    near_null: &[NearNull],
    groups: usize,
) -> (BlockCsr, Vec<NearNull>) {
    let mut grams = vec![[Block::zeros(); 3]; count];
    for (p, &g) in aggregates.iter().enumerate() {
        if g != ISOLATED {
            let [br, bg] = &near_null[p];
            let gram = &mut grams[g as usize];
            gram[0] += br.transpose() * br;
            gram[1] += br.transpose() * bg;
            gram[2] += bg.transpose() * bg;
        }
    }
    // Per aggregate: (to Q_r, R_r, C, to Q_g, R_g).
    let factors: Vec<[Block; 5]> = grams
        .par_iter()
        .map(|[grr, grg, ggg]| {
            let (to_qr, rr) = orthonormaliser(grr, top_eigenvalue(grr));
            if groups == 1 {
                return [to_qr, rr, Block::zeros(), Block::zeros(), Block::zeros()];
            }
            let c = to_qr.transpose() * grg;
            let (to_qg, rg) = orthonormaliser(&(ggg - c.transpose() * c), top_eigenvalue(ggg));
            [to_qr, rr, c, to_qg, rg]
        })
        .collect();
    let rows = aggregates
        .iter()
        .enumerate()
        .map(|(p, &g)| {
            if g == ISOLATED {
                return Vec::new();
            }
            let [to_qr, _, c, to_qg, _] = &factors[g as usize];
            let [br, bg] = &near_null[p];
            let qr = br * to_qr;
            let mut row = vec![((groups as u32) * g, qr)];
            if groups == 2 {
                row.push((2 * g + 1, (bg - br * to_qr * c) * to_qg));
            }
            row
        })
        .collect();
    let coarse = factors
        .into_iter()
        .flat_map(|[_, rr, c, _, rg]| {
            let rigid = [rr, c];
            let gear = [Block::zeros(), rg];
            std::iter::once(rigid).chain((groups == 2).then_some(gear))
        })
        .collect();
    (BlockCsr::from_rows(groups * count, rows), coarse)
}

/// A two-colouring of the bond graph (±1 per particle, each connected
/// component by breadth-first search from its lowest particle), or None if
/// the graph has an odd cycle (FCC, HCP: no gear motions).
pub fn sublattices(n: usize, bonds: &[[u32; 2]]) -> Option<Vec<i8>> {
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &[i, j] in bonds {
        if i != j {
            neighbours[i as usize].push(j);
            neighbours[j as usize].push(i);
        }
    }
    let mut colour = vec![0i8; n];
    for start in 0..n {
        if colour[start] != 0 {
            continue;
        }
        colour[start] = 1;
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(p) = queue.pop_front() {
            for &q in &neighbours[p] {
                let q = q as usize;
                if colour[q] == 0 {
                    colour[q] = -colour[p];
                    queue.push_back(q);
                } else if colour[q] == colour[p] {
                    return None;
                }
            }
        }
    }
    Some(colour)
}

/// The gear modes of a bipartite bond graph (BCC and simple cubic): the
/// particles of the two sublattices rotating by equal and opposite angles
/// about one axis. Each bond's mean rotation is then zero, so no bond
/// deforms except in twist, which a contact bond does not resist: an exact
/// mechanism at any amplitude, in the null space of the tangent however it
/// is loaded. Returned orthonormal (padded unknowns), and only the ones `a`
/// (with σ on its diagonal) confirms as null vectors: a prescribed rotation
/// or a law with a twisting or rolling stiffness removes them.
pub fn gear_modes(bonds: &[[u32; 2]], fixed: &[bool], a: &BlockCsr, sigma: f64) -> Vec<Vec<f64>> {
    let n = fixed.len() / 6;
    let Some(colour) = sublattices(n, bonds) else {
        return Vec::new();
    };
    let scale = a.max_diagonal();
    let mut modes: Vec<Vec<f64>> = Vec::new();
    for axis in 0..3 {
        let mut g = vec![0.0; 6 * n];
        for p in 0..n {
            if !fixed[6 * p + 3 + axis] {
                g[6 * p + 3 + axis] = f64::from(colour[p]);
            }
        }
        let norm = dot(&g, &g).sqrt();
        if norm == 0.0 {
            continue;
        }
        let mut ag = vec![0.0; 6 * n];
        a.apply(&g, &mut ag);
        let defect: f64 = ag
            .iter()
            .zip(&g)
            .map(|(x, y)| (x - sigma * y).powi(2))
            .sum::<f64>()
            .sqrt();
        if defect > 1e-9 * scale * norm {
            continue;
        }
        for m in &modes {
            let c = dot(m, &g);
            g.iter_mut().zip(m).for_each(|(x, y)| *x -= c * y);
        }
        let norm = dot(&g, &g).sqrt();
        if norm > 0.0 {
            g.iter_mut().for_each(|x| *x /= norm);
            modes.push(g);
        }
    }
    modes
}

/// The outcome of one preconditioned CG solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CgOutcome {
    /// Converged in this many iterations.
    Converged(usize),
    /// A search direction p with pᵀAp ≤ 0 was met: its Rayleigh quotient
    /// pᵀAp / pᵀp (evidence of a non-positive eigenvalue at most that).
    NegativeCurvature { rayleigh: f64, iterations: usize },
}

/// Preconditioned CG on A x = b (x from zero), with the columns of
/// `deflate` (orthonormal null vectors of A, e.g. the gear modes of a
/// bipartite lattice) projected out of every preconditioned residual and of
/// the result, so the iterate stays in their complement as the direct
/// path's does. Stops at ‖r‖ ≤ `rel_tol` ‖b‖.
pub fn pcg(
    m: &Hierarchy,
    deflate: &[Vec<f64>],
    b: &[f64],
    x: &mut [f64],
    rel_tol: f64,
    max_iterations: usize,
) -> Result<CgOutcome> {
    let a = m.matrix();
    let n = b.len();
    let project = |v: &mut [f64]| {
        for g in deflate {
            let c = dot(g, v);
            v.par_iter_mut().zip(g).for_each(|(vi, gi)| *vi -= c * gi);
        }
    };
    x.iter_mut().for_each(|v| *v = 0.0);
    let mut r = b.to_vec();
    project(&mut r);
    let bnorm = dot(&r, &r).sqrt();
    if bnorm == 0.0 {
        return Ok(CgOutcome::Converged(0));
    }
    let mut z = vec![0.0; n];
    m.precondition(&r, &mut z);
    project(&mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut ap = vec![0.0; n];
    for it in 1..=max_iterations {
        a.apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            return Ok(CgOutcome::NegativeCurvature {
                rayleigh: pap / dot(&p, &p),
                iterations: it,
            });
        }
        let alpha = rz / pap;
        x.par_iter_mut()
            .zip(&p)
            .for_each(|(xi, pi)| *xi += alpha * pi);
        r.par_iter_mut()
            .zip(&ap)
            .for_each(|(ri, ai)| *ri -= alpha * ai);
        if dot(&r, &r).sqrt() <= rel_tol * bnorm {
            project(x);
            return Ok(CgOutcome::Converged(it));
        }
        m.precondition(&r, &mut z);
        project(&mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        p.par_iter_mut()
            .zip(&z)
            .for_each(|(pi, zi)| *pi = zi + beta * *pi);
    }
    Err(Error::Solver(format!(
        "multigrid-preconditioned conjugate gradients did not reach a relative residual of {rel_tol:.0e} in {max_iterations} iterations"
    )))
}

/// The lowest eigenvalue of A in the complement of `deflate`, estimated by
/// LOBPCG with one vector (Knyazev 2001) preconditioned by the hierarchy:
/// (eigenvalue estimate, its vector's residual norm / |λ|max). A Rayleigh
/// quotient is an upper bound of the lowest eigenvalue, so a negative
/// estimate is evidence of a negative mode, whatever the Krylov method did.
pub fn lowest_eigenvalue(m: &Hierarchy, deflate: &[Vec<f64>], iterations: usize) -> (f64, f64) {
    let a = m.matrix();
    let n = 6 * a.rows;
    let project = |v: &mut [f64]| {
        for g in deflate {
            let c = dot(g, v);
            v.par_iter_mut().zip(g).for_each(|(vi, gi)| *vi -= c * gi);
        }
    };
    let normalise = |v: &mut [f64]| {
        let s = dot(v, v).sqrt();
        if s > 0.0 {
            v.par_iter_mut().for_each(|x| *x /= s);
        }
    };
    let scale = a.max_diagonal().max(f64::MIN_POSITIVE);
    // A smooth start (the lowest modes of a lattice are long waves).
    let mut x: Vec<f64> = (0..n)
        .map(|k| ((k / 6) as f64 * 0.37).sin() + 0.1 * ((k % 6) as f64))
        .collect();
    project(&mut x);
    normalise(&mut x);
    let mut ax = vec![0.0; n];
    a.apply(&x, &mut ax);
    let mut lambda = dot(&x, &ax);
    let mut previous: Option<Vec<f64>> = None;
    let mut residual_norm = f64::INFINITY;
    for _ in 0..iterations {
        let r: Vec<f64> = ax.iter().zip(&x).map(|(a, b)| a - lambda * b).collect();
        residual_norm = dot(&r, &r).sqrt() / scale;
        if residual_norm < 1e-10 {
            break;
        }
        let mut w = vec![0.0; n];
        m.precondition(&r, &mut w);
        project(&mut w);
        normalise(&mut w);
        // Rayleigh-Ritz on span{x, w, previous}.
        let mut basis = vec![x.clone(), w];
        if let Some(p) = &previous {
            basis.push(p.clone());
        }
        let images: Vec<Vec<f64>> = basis
            .iter()
            .map(|v| {
                let mut y = vec![0.0; n];
                a.apply(v, &mut y);
                y
            })
            .collect();
        let k = basis.len();
        let gram = DMatrix::from_fn(k, k, |i, j| dot(&basis[i], &basis[j]));
        let stiff = DMatrix::from_fn(k, k, |i, j| dot(&basis[i], &images[j]));
        let Some(chol) = gram.clone().cholesky() else {
            previous = None;
            continue;
        };
        let l_inv = chol
            .l()
            .try_inverse()
            .expect("triangular, positive diagonal");
        let reduced = &l_inv * &stiff * l_inv.transpose();
        let reduced = (&reduced + reduced.transpose()) * 0.5;
        let e = reduced.symmetric_eigen();
        let (imin, _) = e
            .eigenvalues
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (i, &v)| if v < b.1 { (i, v) } else { b },
            );
        let coeffs = l_inv.transpose() * e.eigenvectors.column(imin);
        let combine = |vs: &[Vec<f64>], skip_first: bool| -> Vec<f64> {
            let mut out = vec![0.0; n];
            for (c, v) in coeffs.iter().zip(vs).skip(usize::from(skip_first)) {
                out.par_iter_mut().zip(v).for_each(|(o, vi)| *o += c * vi);
            }
            out
        };
        let direction = combine(&basis, true);
        let mut xn = combine(&basis, false);
        let mut axn = combine(&images, false);
        let s = dot(&xn, &xn).sqrt();
        xn.iter_mut().for_each(|v| *v /= s);
        axn.iter_mut().for_each(|v| *v /= s);
        x = xn;
        ax = axn;
        lambda = dot(&x, &ax);
        let mut direction = direction;
        normalise(&mut direction);
        previous = Some(direction);
    }
    (lambda, residual_norm)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D chain of n particles with axial springs on u_x only and unit
    /// diagonal elsewhere: a Laplacian, whose CG iterations without
    /// multigrid grow as n.
    fn chain(n: usize) -> (BlockCsr, Vec<Vector3<f64>>) {
        let mut rows = Vec::new();
        for i in 0..n {
            let mut row = Vec::new();
            let mut d = Block::identity();
            d[(0, 0)] = 2.0;
            if i > 0 {
                let mut o = Block::zeros();
                o[(0, 0)] = -1.0;
                row.push(((i - 1) as u32, o));
            }
            row.push((i as u32, d));
            if i + 1 < n {
                let mut o = Block::zeros();
                o[(0, 0)] = -1.0;
                row.push(((i + 1) as u32, o));
            }
            rows.push(row);
        }
        let positions = (0..n).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        (BlockCsr::from_rows(n, rows), positions)
    }

    #[test]
    fn multigrid_cg_solves_a_chain_to_the_closed_form() {
        // −u'' = 1 with u(0) = u(n+1) = 0: u_i = i (n + 1 − i) / 2.
        let n = 2000;
        let (a, x0) = chain(n);
        let m = Hierarchy::new(a, &x0, &vec![false; 6 * n], 1.0, None);
        assert!(m.sizes().len() > 1);
        let b: Vec<f64> = (0..6 * n)
            .map(|k| if k % 6 == 0 { 1.0 } else { 0.0 })
            .collect();
        let mut x = vec![0.0; 6 * n];
        let CgOutcome::Converged(its) = pcg(&m, &[], &b, &mut x, 1e-12, 500).unwrap() else {
            panic!("positive definite")
        };
        for i in 0..n {
            let exact = ((i + 1) * (n - i)) as f64 / 2.0;
            assert!((x[6 * i] - exact).abs() < 1e-8 * exact, "{i}");
        }
        // Without a coarse level CG needs ~n iterations on this chain.
        assert!(its < 100, "{its}");
    }

    #[test]
    fn the_lowest_eigenvalue_of_a_chain_is_the_closed_form() {
        // The u_x block is tridiag(−1, 2, −1): λmin = 2 − 2 cos(π/(n+1));
        // the other unknowns have eigenvalue 1.
        let n = 300;
        let (a, x0) = chain(n);
        let m = Hierarchy::new(a, &x0, &vec![false; 6 * n], 1.0, None);
        let (lambda, _) = lowest_eigenvalue(&m, &[], 200);
        let exact = 2.0 - 2.0 * (std::f64::consts::PI / (n + 1) as f64).cos();
        assert!(
            (lambda - exact).abs() < 1e-6 * exact.max(1.0) + 1e-9,
            "{lambda} vs {exact}"
        );
    }
}
