//! Products of block matrices: the smoothed prolongation (A·P_tent, each
//! row finished into P's) and the Galerkin product Pᵀ A P of every coarse
//! level, formed in two passes (pattern, then blocks in place) with each
//! block's terms summed in the order they appear, so the bits do not
//! depend on the thread count; the V-cycle's products (A x, Pᵀ x) are
//! [`super::blocks`]'.

use super::blocks::{filled_in_parallel, row_parts, Block, BlockCsr, Stored, ROWS_PER_TASK};
use crate::solver::buckets::buckets;
use nalgebra::Matrix6;
use rayon::prelude::*;

/// out += A B for a double-precision A and a stored B.
#[inline(always)]
fn mat_mul_add<S: Stored>(a: &Block, b: &Matrix6<S>, out: &mut Block) {
    let (a, b, out) = (a.as_slice(), b.as_slice(), out.as_mut_slice());
    for j in 0..6 {
        for k in 0..6 {
            let bkj = b[6 * j + k].to_f64();
            for r in 0..6 {
                out[6 * j + r] += a[6 * k + r] * bkj;
            }
        }
    }
}

/// What a slab of the Galerkin product may hold of A·P, and the most slabs
/// a level is cut into ([`Transpose::galerkin`]).
const GALERKIN_SLAB_BYTES: usize = 64 << 20;
const GALERKIN_SLABS: usize = 8;

/// Rows of L · other, row `i` from its column `from(i)` on, formed in two
/// passes into exact-size arrays: the pattern first (each row's columns,
/// sorted, from `left_cols(i)`, the columns of L's row `i`), then the
/// blocks, each accumulated in place from `left(i)` (L's row `i`, in the
/// same order as `left_cols`) and handed, in double precision with the
/// row's columns, to `finish(i, columns, blocks)` before they are stored.
/// Each block sums its terms in the order they appear (L's row in order,
/// each of its blocks times `other`'s row in order), so the bits do not
/// depend on the thread count. Two passes (the pattern, then the blocks
/// into their final place) mean that no 288-byte block is moved by a sort
/// or a vector's growth and no row is copied again into the matrix.
#[allow(clippy::too_many_arguments)]
pub(crate) fn product<T, O, F, C, IC, L, IL, E>(
    rows: usize,
    other: &BlockCsr<T>,
    from: F,
    left_cols: C,
    left: L,
    finish: E,
) -> BlockCsr<O>
where
    T: Stored,
    O: Stored,
    F: Fn(usize) -> usize + Sync,
    C: Fn(usize) -> IC + Sync,
    IC: Iterator<Item = usize>,
    L: Fn(usize) -> IL + Sync,
    IL: Iterator<Item = (usize, Block)>,
    E: Fn(usize, &[u32], &mut [Block]) + Sync,
{
    // Where column j sits in the row being formed (u32::MAX: not in it),
    // one array per thread, reset after each row: sized by `other`'s
    // columns once per thread, not once per task.
    thread_local! {
        static SLOT: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    let with_slot = |f: &mut dyn FnMut(&mut [u32])| {
        SLOT.with(|slot| {
            let mut slot = slot.borrow_mut();
            if slot.len() < other.cols {
                slot.resize(other.cols, u32::MAX);
            }
            f(&mut slot)
        })
    };
    let tasks = rows.div_ceil(ROWS_PER_TASK);
    let task_rows = |t: usize| t * ROWS_PER_TASK..((t + 1) * ROWS_PER_TASK).min(rows);
    // Pass 1: each task's rows' sorted columns (from `from(i)` on, each
    // once), and the row lengths.
    let patterns: Vec<(Vec<usize>, Vec<u32>)> = (0..tasks)
        .into_par_iter()
        .map(|t| {
            let (mut lengths, mut cols) = (Vec::new(), Vec::new());
            with_slot(&mut |seen| {
                for i in task_rows(t) {
                    let (at, first) = (cols.len(), from(i));
                    for k in left_cols(i) {
                        let r = other.row_ptr[k]..other.row_ptr[k + 1];
                        let skip = other.col[r.clone()].partition_point(|&j| (j as usize) < first);
                        for &j in &other.col[r.start + skip..r.end] {
                            if seen[j as usize] == u32::MAX {
                                seen[j as usize] = 0;
                                cols.push(j);
                            }
                        }
                    }
                    cols[at..].iter().for_each(|&j| seen[j as usize] = u32::MAX);
                    cols[at..].sort_unstable();
                    lengths.push(cols.len() - at);
                }
            });
            (lengths, cols)
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(rows + 1);
    row_ptr.push(0);
    for (lengths, _) in &patterns {
        for &l in lengths {
            row_ptr.push(row_ptr.last().expect("pushed") + l);
        }
    }
    let nnz = *row_ptr.last().expect("pushed");
    let mut col = Vec::with_capacity(nnz);
    for (_, cols) in patterns {
        col.extend_from_slice(&cols);
    }
    // Pass 2: the blocks, each task into its own part of the array, zeroed
    // in parallel.
    let mut blocks: Vec<Matrix6<O>> = filled_in_parallel(nnz, O::narrow(&Block::zeros()));
    row_parts(&mut blocks, &row_ptr, ROWS_PER_TASK)
        .into_par_iter()
        .enumerate()
        .for_each(|(t, part)| {
            let r = task_rows(t);
            let base = row_ptr[r.start];
            let mut acc = Vec::new();
            with_slot(&mut |slot| {
                for i in r.clone() {
                    let cols = &col[row_ptr[i]..row_ptr[i + 1]];
                    for (s, &j) in cols.iter().enumerate() {
                        slot[j as usize] = s as u32;
                    }
                    acc.clear();
                    acc.resize(cols.len(), Block::zeros());
                    accumulate_row(left(i), other, from(i), slot, &mut acc);
                    finish(i, cols, &mut acc);
                    for (out, b) in part[row_ptr[i] - base..row_ptr[i + 1] - base]
                        .iter_mut()
                        .zip(&acc)
                    {
                        *out = O::narrow(b);
                    }
                    cols.iter().for_each(|&j| slot[j as usize] = u32::MAX);
                }
            });
        });
    BlockCsr {
        rows,
        cols: other.cols,
        row_ptr,
        col,
        blocks,
    }
}

/// acc[slot[j]] += a b for each block a of L's row (`left`) and each block
/// b of `other`'s row in columns `from_col` on: [`product`]'s numeric pass.
///
/// Compiled also for AVX2 and chosen at run time (`multiversion`): the
/// Galerkin products are bound by these 6 × 6 products, which the baseline
/// x86-64 target does two numbers at a time. The operations and their order
/// are the same in every version (Rust does not fuse a multiply and an add),
/// so the bits do not depend on the machine.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn accumulate_row<T: Stored>(
    left: impl Iterator<Item = (usize, Block)>,
    other: &BlockCsr<T>,
    from_col: usize,
    slot: &[u32],
    acc: &mut [Block],
) {
    for (k, a) in left {
        let r = other.row_ptr[k]..other.row_ptr[k + 1];
        let skip = other.col[r.clone()].partition_point(|&j| (j as usize) < from_col);
        let r = r.start + skip..r.end;
        for (&j, b) in other.col[r.clone()].iter().zip(&other.blocks[r]) {
            mat_mul_add(&a, b, &mut acc[slot[j as usize] as usize]);
        }
    }
}

/// The number of blocks of A·P, from the patterns alone (no block is
/// formed): what forming the product whole would hold.
fn product_blocks<A: Stored, P: Stored>(a: &BlockCsr<A>, p: &BlockCsr<P>) -> usize {
    (0..a.rows)
        .into_par_iter()
        .with_min_len(ROWS_PER_TASK)
        .map_init(
            || (vec![false; p.cols], Vec::new()),
            |(seen, touched), i| {
                for &k in &a.col[a.row_ptr[i]..a.row_ptr[i + 1]] {
                    let k = k as usize;
                    for &j in &p.col[p.row_ptr[k]..p.row_ptr[k + 1]] {
                        if !seen[j as usize] {
                            seen[j as usize] = true;
                            touched.push(j);
                        }
                    }
                }
                let n = touched.len();
                touched.drain(..).for_each(|j| seen[j as usize] = false);
                n
            },
        )
        .sum()
}

/// The transpose of a block matrix without a copy of its blocks: for each
/// of its rows (a column of the matrix) the matrix's rows and block indices,
/// in row order: the Galerkin product's view of Pᵀ, dropped with it (the
/// V-cycle restricts by P's rows, [`super::blocks::Restriction`]).
#[derive(Debug, Clone, Default)]
pub struct Transpose {
    row_ptr: Vec<usize>,
    /// (row of the matrix, index of its block).
    entries: Vec<(u32, u32)>,
}

impl Transpose {
    pub(crate) fn of<S: Stored>(m: &BlockCsr<S>) -> Self {
        let (row_ptr, entries) = buckets(
            m.cols,
            (0..m.rows).flat_map(|i| {
                (m.row_ptr[i]..m.row_ptr[i + 1])
                    .map(move |k| (m.col[k] as usize, (i as u32, k as u32)))
            }),
        );
        Transpose { row_ptr, entries }
    }

    fn row<'a, S: Stored>(
        &'a self,
        m: &'a BlockCsr<S>,
        c: usize,
    ) -> impl Iterator<Item = (usize, Block)> + 'a {
        self.entries[self.row_ptr[c]..self.row_ptr[c + 1]]
            .iter()
            .map(move |&(i, k)| (i as usize, S::widen(&m.blocks[k as usize]).transpose()))
    }

    /// The Galerkin product Pᵀ A P of a symmetric `a` with `p` (self its
    /// transpose), its upper triangle formed and mirrored, a slab of coarse
    /// rows at a time: the rows of A·P a slab needs are
    /// formed for it and dropped after it, so A·P, whole the largest item of
    /// the peak memory, never is. The rows two slabs share are formed twice, which the
    /// aggregates' numbering in particle order keeps to a slab's faces on a
    /// big level but not on a small one, so a level is cut into slabs only
    /// as far as its A·P needs (`GALERKIN_SLAB_BYTES` each, at most
    /// `GALERKIN_SLABS`): a small level cut into many slabs forms its rows
    /// of A·P several times over. The slabs do not change a bit of the
    /// product (each coarse block sums the same terms in the same order).
    pub(crate) fn galerkin<A: Stored, P: Stored, O: Stored>(
        &self,
        a: &BlockCsr<A>,
        p: &BlockCsr<P>,
    ) -> BlockCsr<O> {
        let bytes = product_blocks(a, p) * std::mem::size_of::<Block>();
        let slabs = bytes.div_ceil(GALERKIN_SLAB_BYTES).clamp(1, GALERKIN_SLABS);
        self.galerkin_in_slabs(a, p, slabs)
    }

    pub(super) fn galerkin_in_slabs<A: Stored, P: Stored, O: Stored>(
        &self,
        a: &BlockCsr<A>,
        p: &BlockCsr<P>,
        slabs: usize,
    ) -> BlockCsr<O> {
        let nc = p.cols;
        let slab = nc.div_ceil(slabs).max(1);
        let mut out = BlockCsr {
            rows: nc,
            cols: nc,
            row_ptr: vec![0],
            ..BlockCsr::default()
        };
        // For each coarse row, the blocks above the diagonal in its column
        // (their row and where they are stored): its part below the
        // diagonal, emitted as their transposes when the row is reached.
        let mut below: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nc];
        for start in (0..nc).step_by(slab) {
            let end = (start + slab).min(nc);
            let mut need: Vec<u32> = self.entries[self.row_ptr[start]..self.row_ptr[end]]
                .iter()
                .map(|e| e.0)
                .collect();
            need.sort_unstable();
            need.dedup();
            // The slab's rows use A·P's columns from the slab's first on.
            let ap: BlockCsr = product(
                need.len(),
                p,
                |_| start,
                |k| a.row_cols(need[k] as usize),
                |k| a.wide_row(need[k] as usize),
                |_, _, _| {},
            );
            // Only the upper triangle (columns from the row's own on): the
            // product is symmetric, so each block below the diagonal is the
            // transpose of one already formed, which halves the products
            // (and, with each diagonal block's symmetric part, makes the
            // level exactly symmetric).
            let formed = |i: usize| need.binary_search(&(i as u32)).expect("row formed");
            let part: BlockCsr<O> = product(
                end - start,
                &ap,
                |k| start + k,
                |k| {
                    let c = start + k;
                    self.entries[self.row_ptr[c]..self.row_ptr[c + 1]]
                        .iter()
                        .map(|&(i, _)| formed(i as usize))
                },
                |k| self.row(p, start + k).map(|(i, bt)| (formed(i), bt)),
                |_, _, _| {},
            );
            drop(ap);
            // Each upper block but the diagonal ones once more, below.
            out.col.reserve(2 * part.blocks.len());
            out.blocks.reserve(2 * part.blocks.len());
            for k in 0..end - start {
                let c = start + k;
                for (r, at) in std::mem::take(&mut below[c]) {
                    out.col.push(r);
                    out.blocks.push(out.blocks[at as usize].transpose());
                }
                for (j, b) in part.row(k) {
                    if j > c {
                        let at = u32::try_from(out.blocks.len()).expect("fewer than 2³² blocks");
                        below[j].push((c as u32, at));
                    }
                    out.col.push(j as u32);
                    out.blocks.push(if j == c {
                        let d = O::widen(b);
                        O::narrow(&((d + d.transpose()) * 0.5))
                    } else {
                        *b
                    });
                }
                out.row_ptr.push(out.col.len());
            }
        }
        out.col.shrink_to_fit();
        out.blocks.shrink_to_fit();
        out
    }
}
