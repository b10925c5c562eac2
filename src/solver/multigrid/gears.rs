//! The gear modes of bipartite bond graphs (BCC, simple cubic).

use super::{dot, BlockCsr};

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
/// `sublattice` is the bond graph's two-colouring ([`sublattices`]).
pub fn gear_modes(
    sublattice: Option<&[i8]>,
    fixed: &[bool],
    a: &BlockCsr,
    sigma: f64,
) -> Vec<Vec<f64>> {
    let n = fixed.len() / 6;
    let Some(colour) = sublattice else {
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
