//! Bond detection: every pair whose centre distance is at most the cutoff.
//! A uniform cell grid makes it O(N); the periodic variant also searches the
//! neighbouring images of a small box.

use super::{Bond, ParticleId};
use nalgebra::Vector3;

/// All pairs (i < j) with |x_j − x_i| ≤ cutoff, sorted by (i, j).
pub fn detect(positions: &[Vector3<f64>], cutoff: f64) -> Vec<Bond> {
    if positions.is_empty() {
        return Vec::new();
    }
    let mut lo = positions[0];
    let mut hi = positions[0];
    for p in positions {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let dims: Vec<usize> = (0..3)
        .map(|k| (((hi[k] - lo[k]) / cutoff).floor() as usize) + 1)
        .collect();
    let cell_of = |p: &Vector3<f64>| -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            c[k] = (((p[k] - lo[k]) / cutoff).floor() as usize).min(dims[k] - 1);
        }
        c
    };
    let index = |c: [usize; 3]| (c[2] * dims[1] + c[1]) * dims[0] + c[0];
    // Counting sort of particles into cells (keeps ids ascending per cell).
    let ncell = dims[0] * dims[1] * dims[2];
    let mut start = vec![0usize; ncell + 1];
    let cells: Vec<usize> = positions.iter().map(|p| index(cell_of(p))).collect();
    for &c in &cells {
        start[c + 1] += 1;
    }
    for c in 0..ncell {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut members = vec![0usize; positions.len()];
    for (i, &c) in cells.iter().enumerate() {
        members[fill[c]] = i;
        fill[c] += 1;
    }
    let cut2 = cutoff * cutoff;
    let mut bonds = Vec::new();
    for (i, p) in positions.iter().enumerate() {
        let c = cell_of(p);
        let range = |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(dims[k] - 1);
        for cz in range(2) {
            for cy in range(1) {
                for cx in range(0) {
                    let cell = index([cx, cy, cz]);
                    for &j in &members[start[cell]..start[cell + 1]] {
                        if j > i {
                            let r0 = positions[j] - p;
                            if r0.norm_squared() <= cut2 {
                                bonds.push(Bond::new(
                                    ParticleId(i as u32),
                                    ParticleId(j as u32),
                                    r0,
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
    bonds.sort_by_key(|b| (b.i, b.j));
    bonds
}

/// Bonds of a periodic box with edge lengths `size`: pairs (i, j, image
/// shift) with |x_j + shift − x_i| ≤ cutoff, each pair counted once. Brute
/// force over images: the periodic cells are small (tens of sites).
pub fn detect_periodic(positions: &[Vector3<f64>], size: Vector3<f64>, cutoff: f64) -> Vec<Bond> {
    let reach: Vec<i64> = (0..3).map(|k| (cutoff / size[k]).ceil() as i64).collect();
    let cut2 = cutoff * cutoff;
    let mut bonds = Vec::new();
    for i in 0..positions.len() {
        for j in i..positions.len() {
            for sx in -reach[0]..=reach[0] {
                for sy in -reach[1]..=reach[1] {
                    for sz in -reach[2]..=reach[2] {
                        let s = (sx, sy, sz);
                        // A site's bond with its own image: keep one of each ± pair.
                        if i == j && s <= (0, 0, 0) {
                            continue;
                        }
                        let shift = Vector3::new(
                            sx as f64 * size.x,
                            sy as f64 * size.y,
                            sz as f64 * size.z,
                        );
                        let r0 = positions[j] + shift - positions[i];
                        if r0.norm_squared() <= cut2 {
                            bonds.push(Bond::new(ParticleId(i as u32), ParticleId(j as u32), r0));
                        }
                    }
                }
            }
        }
    }
    bonds
}
