//! Aggregation and the tentative prolongation: how one level's particles or
//! aggregates are grouped into the next level's unknowns.

use super::blocks::ROWS_PER_TASK;
use super::{filled_in_parallel, row_parts, Block, BlockCsr, Stored};
use crate::solver::buckets::buckets;
use rayon::prelude::*;

/// A block row's near-null space: the six rigid-body motions, and the gear
/// motions (three columns; zero without a sublattice colouring).
pub(super) type NearNull = [Block; 2];

/// Strength of connection: block j is a strong neighbour of row i if
/// ‖A_ij‖ ≥ θ √(‖A_ii‖ ‖A_jj‖) (Frobenius norms), θ = 0.08 · 2^(−level)
/// (Vaněk et al.'s values). On the finest level every bond is strong; on the
/// coarse ones the Galerkin products add weak couplings that would make every
/// aggregate's neighbourhood overlap and stall the coarsening, while the
/// halving keeps the ~26 neighbours of a coarse 3-D aggregate (each about
/// 1/26 of the diagonal) strong.
pub(super) const STRENGTH: f64 = 0.08;

/// The strong neighbours of each node (the node itself excluded), a node
/// being `per_node` consecutive block rows (the rigid and gear rows of one
/// coarse aggregate): norms are taken over all blocks between two nodes.
fn strong_graph<S: Stored>(a: &BlockCsr<S>, theta: f64, per_node: usize) -> Vec<Vec<u32>> {
    let nodes = a.rows / per_node;
    let couplings: Vec<Vec<(u32, f64)>> = (0..nodes)
        .into_par_iter()
        .with_min_len(256)
        .map(|u| {
            let mut row: Vec<(u32, f64)> = Vec::new();
            for r in per_node * u..per_node * (u + 1) {
                for (c, b) in a.wide_row(r) {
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

/// Each node's neighbours within two strong couplings (itself excluded),
/// sorted: the strong graph's square.
fn squared(graph: &[Vec<u32>]) -> Vec<Vec<u32>> {
    graph
        .par_iter()
        .enumerate()
        .with_min_len(256)
        .map(|(u, near)| {
            let mut reach = near.clone();
            for &v in near {
                reach.extend_from_slice(&graph[v as usize]);
            }
            reach.sort_unstable();
            reach.dedup();
            reach.retain(|&v| v as usize != u);
            reach
        })
        .collect()
}

/// Greedy aggregation of the strong graph of nodes (Vaněk et al.), or of
/// its square (`two_hops`: a node's neighbours within two strong
/// couplings, distance-two aggregation): a node whose neighbours are all
/// free seeds an aggregate with them; nodes left over join the aggregate
/// of a neighbour, or seed one with their free neighbours. A node without
/// strong neighbours (a prescribed particle's identity row) is left out of
/// the coarse levels: the smoother solves it exactly. Sequential, in node
/// order: the aggregates do not depend on the thread count. Returned per
/// block row.
pub(super) fn aggregate<S: Stored>(
    a: &BlockCsr<S>,
    theta: f64,
    per_node: usize,
    two_hops: bool,
) -> Vec<u32> {
    let mut graph = strong_graph(a, theta, per_node);
    if two_hops {
        graph = squared(&graph);
    }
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
pub(super) const ISOLATED: u32 = u32::MAX - 1;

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
pub(super) fn tentative(
    aggregates: &[u32],
    count: usize,
    near_null: &[NearNull],
    groups: usize,
) -> (BlockCsr, Vec<NearNull>) {
    // Each aggregate's particles in particle order (a counting sort), so
    // that its Gram sums run in parallel over the aggregates and still add
    // in the order of a loop over the particles.
    let (start, members) = buckets(
        count,
        aggregates
            .iter()
            .enumerate()
            .filter(|&(_, &g)| g != ISOLATED)
            .map(|(p, &g)| (g as usize, p as u32)),
    );
    // Per aggregate: (to Q_r, R_r, C, to Q_g, R_g).
    let factors: Vec<[Block; 5]> = (0..count)
        .into_par_iter()
        .map(|g| {
            let (mut grr, mut grg, mut ggg) = (Block::zeros(), Block::zeros(), Block::zeros());
            for &p in &members[start[g]..start[g + 1]] {
                let [br, bg] = &near_null[p as usize];
                grr += br.transpose() * br;
                grg += br.transpose() * bg;
                ggg += bg.transpose() * bg;
            }
            let (to_qr, rr) = orthonormaliser(&grr, top_eigenvalue(&grr));
            if groups == 1 {
                return [to_qr, rr, Block::zeros(), Block::zeros(), Block::zeros()];
            }
            let c = to_qr.transpose() * grg;
            let (to_qg, rg) = orthonormaliser(&(ggg - c.transpose() * c), top_eigenvalue(&ggg));
            [to_qr, rr, c, to_qg, rg]
        })
        .collect();
    // P_tent straight into its arrays: a row per particle, with one block
    // per group (none for a row left out), its columns known from the
    // aggregates alone, and its blocks written in parallel into an array
    // of their final size, a part per task of `ROWS_PER_TASK` rows, never
    // gathered through growing vectors and copied.
    let width = |g: u32| if g == ISOLATED { 0 } else { groups };
    let mut row_ptr = Vec::with_capacity(aggregates.len() + 1);
    row_ptr.push(0);
    let mut col = Vec::with_capacity(groups * aggregates.len());
    for &g in aggregates {
        col.extend((0..width(g) as u32).map(|k| groups as u32 * g + k));
        row_ptr.push(col.len());
    }
    let mut blocks: Vec<Block> = filled_in_parallel(col.len(), Block::zeros());
    let task_rows = |t: usize| t * ROWS_PER_TASK..((t + 1) * ROWS_PER_TASK).min(aggregates.len());
    let parts = row_parts(&mut blocks, &row_ptr, ROWS_PER_TASK);
    parts.into_par_iter().enumerate().for_each(|(t, part)| {
        let mut out = part.iter_mut();
        for p in task_rows(t) {
            let g = aggregates[p];
            if g == ISOLATED {
                continue;
            }
            let [to_qr, _, c, to_qg, _] = &factors[g as usize];
            let [br, bg] = &near_null[p];
            let qr = br * to_qr;
            *out.next().expect("a block per group") = qr;
            if groups == 2 {
                *out.next().expect("a block per group") = (bg - qr * c) * to_qg;
            }
        }
    });
    let tentative = BlockCsr {
        rows: aggregates.len(),
        cols: groups * count,
        row_ptr,
        col,
        blocks,
    };
    let coarse = factors
        .into_iter()
        .flat_map(|[_, rr, c, _, rg]| {
            let rigid = [rr, c];
            let gear = [Block::zeros(), rg];
            std::iter::once(rigid).chain((groups == 2).then_some(gear))
        })
        .collect();
    (tentative, coarse)
}
