//! Geometric nested dissection of the particles' coupling graph: a fill-reducing
//! elimination order for the sparse Cholesky factor. A lattice specimen is
//! a regular 3-D grid, for which nested dissection keeps the factor at
//! O(N^{4/3}) nonzeros where minimum degree grows much faster.

use nalgebra::Vector3;

/// Parts smaller than this are ordered as they come.
const LEAF: usize = 48;

/// Particle elimination order (new position → particle index) for the
/// coupling graph given by its `edges` (the bonds, and with a multibody
/// term every pair of a particle's neighbours: the separator must cut
/// those couplings too, or it is no separator and the factor fills in):
/// each part is split at the median plane normal to its longest extent;
/// the particles of the upper half coupled to the lower half form the
/// separator, which is eliminated after both halves.
pub fn nested_dissection(positions: &[Vector3<f64>], edges: &[(usize, usize)]) -> Vec<usize> {
    let n = positions.len();
    let (start, adj) = super::buckets::buckets(
        n,
        edges
            .iter()
            .filter(|&&(i, j)| i != j)
            .flat_map(|&(i, j)| [(i, j), (j, i)]),
    );
    let mut side = vec![0u8; n];
    let mut order = Vec::with_capacity(n);
    let mut ids: Vec<usize> = (0..n).collect();
    dissect(&mut ids, positions, &start, &adj, &mut side, &mut order);
    order
}

fn dissect(
    ids: &mut [usize],
    positions: &[Vector3<f64>],
    start: &[usize],
    adj: &[usize],
    side: &mut [u8],
    order: &mut Vec<usize>,
) {
    if ids.len() <= LEAF {
        order.extend_from_slice(ids);
        return;
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for &p in ids.iter() {
        lo = lo.inf(&positions[p]);
        hi = hi.sup(&positions[p]);
    }
    let axis = (hi - lo).imax();
    ids.sort_by(|&a, &b| {
        positions[a][axis]
            .total_cmp(&positions[b][axis])
            .then(a.cmp(&b))
    });
    let mid = ids.len() / 2;
    // Mark the halves: 1 = lower, 2 = upper (0 = outside this part).
    for (k, &p) in ids.iter().enumerate() {
        side[p] = if k < mid { 1 } else { 2 };
    }
    let (lower, upper) = ids.split_at_mut(mid);
    let mut rest = Vec::with_capacity(upper.len());
    let mut sep = Vec::new();
    for &p in upper.iter() {
        if adj[start[p]..start[p + 1]].iter().any(|&q| side[q] == 1) {
            sep.push(p);
        } else {
            rest.push(p);
        }
    }
    for &p in lower.iter().chain(upper.iter()) {
        side[p] = 0;
    }
    let mut lower = lower.to_vec();
    dissect(&mut lower, positions, start, adj, side, order);
    dissect(&mut rest, positions, start, adj, side, order);
    order.extend_from_slice(&sep);
}
