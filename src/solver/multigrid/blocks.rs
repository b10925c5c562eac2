//! 6 × 6 block matrices: the storage of every multigrid level.

use crate::solver::ordered_sums;
use nalgebra::{Matrix6, Vector6};
use rayon::prelude::*;

pub type Block = Matrix6<f64>;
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
    pub(crate) fn from_rows(cols: usize, rows: Vec<Vec<(u32, Block)>>) -> Self {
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

    pub(crate) fn row(&self, i: usize) -> impl Iterator<Item = (usize, &Block)> {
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

    /// The diagonal block of row `i` (which must be in the pattern).
    pub fn diagonal_mut(&mut self, i: usize) -> &mut Block {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        let at = self.col[r.clone()]
            .binary_search(&(i as u32))
            .expect("diagonal block in the pattern");
        &mut self.blocks[r.start + at]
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

    /// The product self · other, each row in parallel; each row's blocks
    /// are accumulated in the order the terms appear (deterministic).
    pub(crate) fn times(&self, other: &BlockCsr) -> BlockCsr {
        assert_eq!(self.cols, other.rows);
        multiply(self.rows, |i| self.row(i).map(|(k, a)| (k, *a)), other)
    }

    /// The block rows built by `row` (each sorted by column), computed in
    /// parallel a chunk at a time and appended: the rows in flight are one
    /// chunk, not a second copy of the whole matrix.
    pub(crate) fn from_row_fn<F>(rows: usize, cols: usize, row: F) -> BlockCsr
    where
        F: Fn(usize) -> Vec<(u32, Block)> + Sync,
    {
        const CHUNK: usize = 4096;
        let mut m = BlockCsr {
            rows,
            cols,
            row_ptr: Vec::with_capacity(rows + 1),
            ..BlockCsr::default()
        };
        m.row_ptr.push(0);
        for start in (0..rows).step_by(CHUNK) {
            let chunk: Vec<Vec<(u32, Block)>> = (start..(start + CHUNK).min(rows))
                .into_par_iter()
                .with_min_len(64)
                .map(&row)
                .collect();
            for r in chunk {
                for (c, b) in r {
                    m.col.push(c);
                    m.blocks.push(b);
                }
                m.row_ptr.push(m.col.len());
            }
        }
        m.col.shrink_to_fit();
        m.blocks.shrink_to_fit();
        m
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

/// The product L · other, L given by its rows (`left_row(i)`: column and
/// block of each entry), every row in parallel and its blocks accumulated in
/// the order the terms appear (deterministic).
fn multiply<F, I>(rows: usize, left_row: F, other: &BlockCsr) -> BlockCsr
where
    F: Fn(usize) -> I + Sync,
    I: Iterator<Item = (usize, Block)>,
{
    // Where column j sits in the row being built (u32::MAX: not yet), one
    // array per thread, reset after each row.
    thread_local! {
        static SLOT: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    BlockCsr::from_row_fn(rows, other.cols, |i| {
        SLOT.with(|slot| {
            let mut slot = slot.borrow_mut();
            if slot.len() < other.cols {
                slot.resize(other.cols, u32::MAX);
            }
            let mut row: Vec<(u32, Block)> = Vec::new();
            for (k, a) in left_row(i) {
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
        })
    })
}

/// The transpose of a block matrix without a copy of its blocks: for each
/// of its rows (a column of the matrix) the matrix's rows and block indices,
/// in row order. The restriction Pᵀ of every level is one, which saves the
/// prolongation's size again.
#[derive(Debug, Clone, Default)]
pub struct Transpose {
    row_ptr: Vec<usize>,
    /// (row of the matrix, index of its block).
    entries: Vec<(u32, u32)>,
}

impl Transpose {
    pub(crate) fn of(m: &BlockCsr) -> Self {
        let mut row_ptr = vec![0usize; m.cols + 1];
        for &c in &m.col {
            row_ptr[c as usize + 1] += 1;
        }
        for c in 0..m.cols {
            row_ptr[c + 1] += row_ptr[c];
        }
        let mut fill = row_ptr.clone();
        let mut entries = vec![(0u32, 0u32); m.col.len()];
        for i in 0..m.rows {
            for k in m.row_ptr[i]..m.row_ptr[i + 1] {
                let c = m.col[k] as usize;
                entries[fill[c]] = (i as u32, k as u32);
                fill[c] += 1;
            }
        }
        Transpose { row_ptr, entries }
    }

    fn row<'a>(&'a self, m: &'a BlockCsr, c: usize) -> impl Iterator<Item = (usize, Block)> + 'a {
        self.entries[self.row_ptr[c]..self.row_ptr[c + 1]]
            .iter()
            .map(move |&(i, k)| (i as usize, m.blocks[k as usize].transpose()))
    }

    /// y = mᵀ x, each row of mᵀ in parallel (summed in row order of m).
    pub(crate) fn apply(&self, m: &BlockCsr, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(6)
            .enumerate()
            .with_min_len(64)
            .for_each(|(c, yc)| {
                let mut acc = Vec6::zeros();
                for &(i, k) in &self.entries[self.row_ptr[c]..self.row_ptr[c + 1]] {
                    let i = i as usize;
                    acc +=
                        m.blocks[k as usize].tr_mul(&Vec6::from_column_slice(&x[6 * i..6 * i + 6]));
                }
                yc.copy_from_slice(acc.as_slice());
            });
    }

    /// The Galerkin product Pᵀ A P of `a` with `p` (self its transpose),
    /// a slab of coarse rows at a time: the rows of A·P a slab needs are
    /// formed for it and dropped after it, so A·P is never whole. It was
    /// the largest item of the peak memory (204 MiB of 654 on a 27-cell
    /// cube); the rows two slabs share are formed twice, which the
    /// aggregates' numbering in particle order keeps to a slab's faces.
    pub(crate) fn galerkin(&self, a: &BlockCsr, p: &BlockCsr) -> BlockCsr {
        const SLABS: usize = 8;
        let nc = p.cols;
        let slab = nc.div_ceil(SLABS).max(1);
        let mut out = BlockCsr {
            rows: nc,
            cols: nc,
            row_ptr: vec![0],
            ..BlockCsr::default()
        };
        for start in (0..nc).step_by(slab) {
            let end = (start + slab).min(nc);
            let mut need: Vec<u32> = self.entries[self.row_ptr[start]..self.row_ptr[end]]
                .iter()
                .map(|e| e.0)
                .collect();
            need.sort_unstable();
            need.dedup();
            let ap = multiply(
                need.len(),
                |k| a.row(need[k] as usize).map(|(c, b)| (c, *b)),
                p,
            );
            let part = multiply(
                end - start,
                |k| {
                    self.row(p, start + k).map(|(i, bt)| {
                        let at = need.binary_search(&(i as u32)).expect("row formed");
                        (at, bt)
                    })
                },
                &ap,
            );
            let base = out.col.len();
            out.row_ptr
                .extend(part.row_ptr[1..].iter().map(|&r| base + r));
            out.col.extend_from_slice(&part.col);
            out.blocks.extend_from_slice(&part.blocks);
        }
        out.col.shrink_to_fit();
        out.blocks.shrink_to_fit();
        out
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
