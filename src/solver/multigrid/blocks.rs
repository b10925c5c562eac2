//! 6 × 6 block matrices: the storage of every multigrid level, and the
//! map from the static solver's lower-triangular tangent into it.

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
    pub(crate) fn transpose(&self) -> BlockCsr {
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
    pub(crate) fn times(&self, other: &BlockCsr) -> BlockCsr {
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
    pub(crate) fn max_diagonal(&self) -> f64 {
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
    pub fn new(pattern: &crate::solver::sparse::LowerPattern, fixed: &[bool]) -> Self {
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
