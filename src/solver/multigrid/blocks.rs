//! 6 × 6 block matrices: the storage of every multigrid level.
//!
//! The tangent, the matrix CG solves with, is stored in double precision;
//! the levels of the V-cycle (the finest a copy of the tangent) and the
//! prolongations are only the preconditioner's, and are stored in single
//! precision (computed in double, rounded once when stored). Rounding them
//! changes the preconditioner, not the equation CG solves, and halves what
//! every V-cycle reads from memory on them: the first prolongation has
//! about 0.6 of the finest level's blocks, the first coarse level about a
//! quarter.

use crate::solver::ordered_sums;
use nalgebra::Matrix6;
use rayon::prelude::*;

pub type Block = Matrix6<f64>;

/// The number type a block matrix is stored in: every computation widens
/// its blocks to double precision first.
pub trait Stored: nalgebra::Scalar + Copy + Default + Send + Sync {
    fn to_f64(self) -> f64;
    fn widen(b: &Matrix6<Self>) -> Block;
    fn narrow(b: &Block) -> Matrix6<Self>;
}

impl Stored for f64 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn widen(b: &Block) -> Block {
        *b
    }
    #[inline(always)]
    fn narrow(b: &Block) -> Block {
        *b
    }
}

impl Stored for f32 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn widen(b: &Matrix6<f32>) -> Block {
        b.cast::<f64>()
    }
    #[inline(always)]
    fn narrow(b: &Block) -> Matrix6<f32> {
        b.cast::<f32>()
    }
}

/// acc += B x for a stored block B and x's six entries: written out on the
/// column-major storage, so that the compiler keeps the six sums in
/// registers and widens each column as it loads it (nalgebra's product of a
/// widened copy took about twice the time on the single-precision levels).
#[inline(always)]
fn mul_add<S: Stored>(b: &Matrix6<S>, x: &[f64], acc: &mut [f64; 6]) {
    let b = b.as_slice();
    for c in 0..6 {
        let xc = x[c];
        for r in 0..6 {
            acc[r] += b[6 * c + r].to_f64() * xc;
        }
    }
}

/// acc += Bᵀ x, as [`mul_add`].
#[inline(always)]
fn tr_mul_add<S: Stored>(b: &Matrix6<S>, x: &[f64], acc: &mut [f64]) {
    let b = b.as_slice();
    for c in 0..6 {
        let mut s = 0.0;
        for r in 0..6 {
            s += b[6 * c + r].to_f64() * x[r];
        }
        acc[c] += s;
    }
}

/// Block rows per parallel task of a product.
pub(super) const ROWS_PER_TASK: usize = 256;

/// Block rows per task of a V-cycle's product of a matrix of `rows`:
/// `ROWS_PER_TASK`, or an eighth of a small level's rows (at least 16), so
/// that a small level still splits evenly between the threads (the paper's
/// cube's second level, 300 rows, ran as tasks of 256 and 44 rows: on one
/// thread, in effect). Each row is summed on its own, so the bits do not
/// depend on the split.
fn product_task_rows(rows: usize) -> usize {
    rows.div_ceil(8).clamp(16, ROWS_PER_TASK)
}

/// Rows of P per part of a restriction Pᵀ x, at most: set by P's size
/// alone (not per thread), so that the parts, and the order their sums are
/// added in, do not depend on the thread count; big enough that the coarse
/// rows two neighbouring parts share (those of the aggregates across their
/// boundary) are few.
const RESTRICTION_PART_ROWS: usize = 8192;
/// A smaller P is cut into this many parts, of `MIN_RESTRICTION_PART_ROWS`
/// rows at least, so that a small level's restriction still runs on every
/// thread (in one part it would run on one), and a level of a few hundred
/// rows splits evenly too, as the products split small levels
/// (`product_task_rows`). The parts are added in order: the same bits for
/// any thread count.
const RESTRICTION_PARTS: usize = 8;
const MIN_RESTRICTION_PART_ROWS: usize = 32;
/// Coarse rows per parallel task when a restriction's parts are added.
const COARSE_ROWS_PER_TASK: usize = 1024;

/// The rows of A x from row `first` on, each summed in column order and
/// handed with its row to `store`, which writes it into its six entries of
/// `out` (y = A x, r = b − A x, y += A x: one pass each, where a product
/// and a vector operation took two). Compiled also for AVX2, chosen at run
/// time, as the Galerkin products' kernel: the single-precision levels' products are
/// bound by the widening and the arithmetic, not by memory.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn product_rows<S: Stored, F: Fn(usize, &[f64; 6], &mut [f64])>(
    a: &BlockCsr<S>,
    first: usize,
    x: &[f64],
    out: &mut [f64],
    store: F,
) {
    for (k, oi) in out.chunks_exact_mut(6).enumerate() {
        let mut acc = [0.0; 6];
        for (c, b) in a.row(first + k) {
            mul_add(b, &x[6 * c..6 * c + 6], &mut acc);
        }
        store(first + k, &acc, oi);
    }
}

/// acc += the part of mᵀ x from m's rows `rows`, acc holding the coarse
/// rows from `first` on: m's blocks are read in their stored order, as
/// [`product_rows`] reads them.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn scatter_rows<S: Stored>(
    m: &BlockCsr<S>,
    rows: std::ops::Range<usize>,
    first: usize,
    x: &[f64],
    acc: &mut [f64],
) {
    for i in rows {
        let xi = &x[6 * i..6 * i + 6];
        for k in m.row_ptr[i]..m.row_ptr[i + 1] {
            let c = m.col[k] as usize - first;
            tr_mul_add(&m.blocks[k], xi, &mut acc[6 * c..6 * c + 6]);
        }
    }
}

/// `n` copies of `value`, written in parallel: a fresh array's first touch
/// (its page faults) is itself a cost, shared between the threads this way
/// (the tangent's blocks, a product's blocks before they are accumulated).
pub(crate) fn filled_in_parallel<T: Copy + Send + Sync>(n: usize, value: T) -> Vec<T> {
    (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .map(|_| value)
        .collect()
}

/// `data`, the entries of a matrix whose rows start at `row_ptr`, cut into
/// one part per `rows_per_task` consecutive rows: disjoint slices that
/// parallel tasks fill each with their own rows (a product's blocks, the
/// tentative prolongation's, a tangent's rows).
pub(crate) fn row_parts<'a, T>(
    data: &'a mut [T],
    row_ptr: &[usize],
    rows_per_task: usize,
) -> Vec<&'a mut [T]> {
    let rows = row_ptr.len() - 1;
    let mut parts = Vec::with_capacity(rows.div_ceil(rows_per_task));
    let mut rest = data;
    for first in (0..rows).step_by(rows_per_task) {
        let end = (first + rows_per_task).min(rows);
        let (part, tail) = rest.split_at_mut(row_ptr[end] - row_ptr[first]);
        parts.push(part);
        rest = tail;
    }
    parts
}

/// A block-sparse matrix of 6 × 6 blocks in compressed rows (columns
/// sorted), stored in `S` (double precision unless said).
#[derive(Debug, Clone, Default)]
pub struct BlockCsr<S: Stored = f64> {
    pub rows: usize,
    pub cols: usize,
    pub row_ptr: Vec<usize>,
    pub col: Vec<u32>,
    pub blocks: Vec<Matrix6<S>>,
}

impl BlockCsr {
    /// This matrix rounded to single precision (the same pattern), each
    /// block converted on its own.
    pub(crate) fn narrowed(&self) -> BlockCsr<f32> {
        BlockCsr {
            rows: self.rows,
            cols: self.cols,
            row_ptr: self.row_ptr.clone(),
            col: self.col.clone(),
            blocks: self
                .blocks
                .par_iter()
                .with_min_len(4096)
                .map(f32::narrow)
                .collect(),
        }
    }
}

impl<S: Stored> BlockCsr<S> {
    /// From each row's (column, block) entries, already sorted by column
    /// (the tests' matrices).
    #[cfg(test)]
    pub(crate) fn from_rows(cols: usize, rows: Vec<Vec<(u32, Block)>>) -> Self {
        let mut row_ptr = Vec::with_capacity(rows.len() + 1);
        row_ptr.push(0);
        let nnz = rows.iter().map(Vec::len).sum();
        let (mut col, mut blocks) = (Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        for row in &rows {
            for &(c, b) in row {
                col.push(c);
                blocks.push(S::narrow(&b));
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

    pub(crate) fn row(&self, i: usize) -> impl Iterator<Item = (usize, &Matrix6<S>)> {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        self.col[r.clone()]
            .iter()
            .map(|&c| c as usize)
            .zip(&self.blocks[r])
    }

    /// Row `i`'s columns.
    pub(crate) fn row_cols(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.col[self.row_ptr[i]..self.row_ptr[i + 1]]
            .iter()
            .map(|&c| c as usize)
    }

    /// Row `i`'s blocks in double precision.
    pub(crate) fn wide_row(&self, i: usize) -> impl Iterator<Item = (usize, Block)> + '_ {
        self.row(i).map(|(c, b)| (c, S::widen(b)))
    }

    /// The diagonal block of row `i` (zero if absent).
    pub fn diagonal(&self, i: usize) -> Block {
        self.row(i)
            .find(|&(c, _)| c == i)
            .map_or(Block::zeros(), |(_, b)| S::widen(b))
    }

    /// Where row `i`'s diagonal block is stored (it must be in the pattern).
    fn diagonal_at(&self, i: usize) -> usize {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        let at = self.col[r.clone()]
            .binary_search(&(i as u32))
            .expect("diagonal block in the pattern");
        r.start + at
    }

    /// Changes row `i`'s diagonal block (which must be in the pattern),
    /// in double precision.
    pub(crate) fn update_diagonal(&mut self, i: usize, change: impl FnOnce(&mut Block)) {
        let k = self.diagonal_at(i);
        let mut d = S::widen(&self.blocks[k]);
        change(&mut d);
        self.blocks[k] = S::narrow(&d);
    }

    /// y = A x, each row in parallel.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.rows_in_parallel(x, y, |_, s, y| y.copy_from_slice(s));
    }

    /// r = b − A x, each row in parallel.
    pub fn residual(&self, b: &[f64], x: &[f64], r: &mut [f64]) {
        self.rows_in_parallel(x, r, |i, s, r| {
            for (d, (ri, s)) in r.iter_mut().zip(s).enumerate() {
                *ri = b[6 * i + d] - s;
            }
        });
    }

    /// y += A x, each row in parallel.
    pub fn apply_add(&self, x: &[f64], y: &mut [f64]) {
        self.rows_in_parallel(x, y, |_, s, y| {
            y.iter_mut().zip(s).for_each(|(yi, s)| *yi += s);
        });
    }

    fn rows_in_parallel<F>(&self, x: &[f64], out: &mut [f64], store: F)
    where
        F: Fn(usize, &[f64; 6], &mut [f64]) + Sync,
    {
        let rows = product_task_rows(self.rows);
        out.par_chunks_mut(6 * rows)
            .enumerate()
            .for_each(|(t, out)| product_rows(self, t * rows, x, out, &store));
    }

    /// The largest |entry| on the diagonal.
    pub(crate) fn max_diagonal(&self) -> f64 {
        (0..self.rows)
            .map(|i| {
                let d = self.diagonal(i);
                (0..6).map(|a| d[(a, a)].abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }
}

impl BlockCsr {
    /// The diagonal block of row `i` (which must be in the pattern).
    pub fn diagonal_mut(&mut self, i: usize) -> &mut Block {
        let k = self.diagonal_at(i);
        &mut self.blocks[k]
    }
}

/// The restriction y = Pᵀ x of a V-cycle, by P's rows: each part of
/// `RESTRICTION_PART_ROWS` rows scatters its blocks' products into the
/// range of coarse rows it touches, and the parts are added in order. Read
/// by its columns instead ([`super::products::Transpose`]), P's blocks were gathered out of
/// their stored order and the restriction took about twice the time of the
/// prolongation P x, a bandwidth-bound read of the same blocks.
#[derive(Debug, Clone, Default)]
pub struct Restriction {
    /// Rows of P per part.
    part_rows: usize,
    /// The coarse rows each part touches, first and one past the last.
    parts: Vec<(usize, usize)>,
}

impl Restriction {
    pub(crate) fn of<S: Stored>(p: &BlockCsr<S>) -> Self {
        let part_rows = p
            .rows
            .div_ceil(RESTRICTION_PARTS)
            .clamp(MIN_RESTRICTION_PART_ROWS, RESTRICTION_PART_ROWS);
        Self::in_parts(p, part_rows)
    }

    fn in_parts<S: Stored>(p: &BlockCsr<S>, part_rows: usize) -> Self {
        let parts = (0..p.rows.div_ceil(part_rows))
            .map(|k| {
                let rows = k * part_rows..((k + 1) * part_rows).min(p.rows);
                let cols = &p.col[p.row_ptr[rows.start]..p.row_ptr[rows.end]];
                match (cols.iter().min(), cols.iter().max()) {
                    (Some(&lo), Some(&hi)) => (lo as usize, hi as usize + 1),
                    _ => (0, 0),
                }
            })
            .collect();
        Restriction { part_rows, parts }
    }

    /// y = Pᵀ x: each coarse entry the sum of its parts' sums in part
    /// order, each part's in P's row order (the same bits for any thread
    /// count).
    pub(crate) fn apply<S: Stored>(&self, p: &BlockCsr<S>, x: &[f64], y: &mut [f64]) {
        let sums: Vec<Vec<f64>> = self
            .parts
            .par_iter()
            .enumerate()
            .map(|(k, &(lo, hi))| {
                let rows = k * self.part_rows..((k + 1) * self.part_rows).min(p.rows);
                let mut acc = vec![0.0; 6 * (hi - lo)];
                scatter_rows(p, rows, lo, x, &mut acc);
                acc
            })
            .collect();
        y.par_chunks_mut(6 * COARSE_ROWS_PER_TASK)
            .enumerate()
            .for_each(|(t, y)| {
                y.fill(0.0);
                let first = t * COARSE_ROWS_PER_TASK;
                let end = first + y.len() / 6;
                for (&(lo, hi), sum) in self.parts.iter().zip(&sums) {
                    let (from, to) = (lo.max(first), hi.min(end));
                    if from >= to {
                        continue;
                    }
                    let part = &sum[6 * (from - lo)..6 * (to - lo)];
                    y[6 * (from - first)..6 * (to - first)]
                        .iter_mut()
                        .zip(part)
                        .for_each(|(yi, s)| *yi += s);
                }
            });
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
pub(super) fn invert_spd(b: &Block) -> Block {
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

#[cfg(test)]
mod tests {
    use super::super::dense;
    use super::super::products::Transpose;
    use super::*;
    use nalgebra::DVector;

    /// A block matrix of `rows` × `cols` blocks with a fixed, irregular
    /// pattern and entries (no randomness: the same every run).
    fn sample(rows: usize, cols: usize, seed: usize) -> Vec<Vec<(u32, Block)>> {
        (0..rows)
            .map(|i| {
                let mut row: Vec<(u32, Block)> = (0..cols)
                    .filter(|&j| (i * 7 + j * 3 + seed) % 5 < 2 || i % cols == j)
                    .map(|j| {
                        let b = Block::from_fn(|r, c| {
                            let k = (i * 131 + j * 71 + r * 13 + c * 5 + seed) % 97;
                            k as f64 / 97.0 - 0.5
                        });
                        (j as u32, b)
                    })
                    .collect();
                row.sort_unstable_by_key(|e| e.0);
                row
            })
            .collect()
    }

    /// `rows` plus its transpose: a symmetric block matrix, as every level
    /// is (the Galerkin product forms only its upper triangle).
    fn symmetric(rows: Vec<Vec<(u32, Block)>>) -> Vec<Vec<(u32, Block)>> {
        let mut sum: Vec<std::collections::BTreeMap<u32, Block>> =
            vec![Default::default(); rows.len()];
        for (i, row) in rows.iter().enumerate() {
            for &(j, b) in row {
                *sum[i].entry(j).or_insert_with(Block::zeros) += b;
                *sum[j as usize].entry(i as u32).or_insert_with(Block::zeros) += b.transpose();
            }
        }
        sum.into_iter().map(|m| m.into_iter().collect()).collect()
    }

    #[test]
    fn products_equal_the_dense_products_of_the_stored_values() {
        // The written-out kernels (and whichever version the machine runs)
        // against nalgebra's dense products of the same stored values: A x,
        // Pᵀ x and Pᵀ A P, with a symmetric A in double and P in single
        // precision.
        let (n, nc) = (700, 90);
        let a = BlockCsr::<f64>::from_rows(n, symmetric(sample(n, n, 1)));
        let p = BlockCsr::<f32>::from_rows(nc, sample(n, nc, 2));
        let (da, dp) = (dense(&a), dense(&p));
        let x: Vec<f64> = (0..6 * n).map(|k| ((k * 37) % 11) as f64 - 5.0).collect();
        let close = |got: &[f64], want: &DVector<f64>| {
            let scale = want.amax().max(1.0);
            got.iter()
                .zip(want.iter())
                .all(|(g, w)| (g - w).abs() <= 1e-12 * scale)
        };
        let mut y = vec![0.0; 6 * n];
        a.apply(&x, &mut y);
        assert!(close(&y, &(&da * DVector::from_column_slice(&x))), "A x");
        // In the parts P's size sets (three), and in parts of 64 rows whose
        // coarse rows overlap.
        for restriction in [Restriction::of(&p), Restriction::in_parts(&p, 64)] {
            let mut yc = vec![0.0; 6 * nc];
            restriction.apply(&p, &x, &mut yc);
            assert!(
                close(&yc, &(dp.transpose() * DVector::from_column_slice(&x))),
                "Pᵀ x"
            );
        }
        // Whole, and in slabs of coarse rows (the same bits either way).
        let pt = Transpose::of(&p);
        let whole: BlockCsr = pt.galerkin_in_slabs(&a, &p, 1);
        let want = dp.transpose() * &da * &dp;
        let got = dense(&whole);
        let scale = want.amax();
        assert!(
            (got - want).amax() <= 1e-12 * scale,
            "Pᵀ A P off by more than 1e-12"
        );
        for i in 0..nc {
            for (j, b) in whole.row(i) {
                let mirror = whole
                    .row(j)
                    .find(|&(c, _)| c == i)
                    .expect("symmetric pattern");
                assert!(*b == mirror.1.transpose(), "Pᵀ A P exactly symmetric");
            }
        }
        let slabs: BlockCsr = pt.galerkin_in_slabs(&a, &p, 7);
        assert_eq!(whole.col, slabs.col, "pattern in slabs");
        assert!(
            whole.blocks == slabs.blocks,
            "Pᵀ A P in slabs not the same bits"
        );
    }
}
