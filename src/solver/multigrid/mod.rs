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

mod aggregation;
mod blocks;
mod gears;
mod krylov;

use blocks::Transpose;
pub use blocks::{dot, Block, BlockCsr};
pub use gears::{gear_modes, sublattices};
pub use krylov::{lowest_eigenvalue, minres, pcg, CgOutcome};

use aggregation::{aggregate, tentative, NearNull, ISOLATED, STRENGTH};
use blocks::invert_spd;
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use rayon::prelude::*;

type Vec6 = Vector6<f64>;

/// One level of the hierarchy: its matrix, block-Jacobi inverse and
/// Chebyshev bounds, and the prolongation to it from the next.
struct Level {
    a: BlockCsr,
    diag_inv: Vec<Block>,
    /// Upper bound of the spectrum of D⁻¹A (power iteration, ×1.1).
    lambda_max: f64,
    /// Prolongation from the next level and its transpose, a view of it
    /// (none on the coarsest).
    p: Option<(BlockCsr, Transpose)>,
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
            let p = BlockCsr::from_row_fn(current.rows, groups * count, |i| {
                let d_inv = &diag_inv[i];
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
            });
            drop((ap, tentative));
            let pt = Transpose::of(&p);
            let mut coarse = pt.galerkin(&current, &p);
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

    /// The finest level's matrix.
    pub fn matrix(&self) -> &BlockCsr {
        &self.levels[0].a
    }

    /// The finest level's matrix, the rest of the hierarchy dropped (to
    /// rebuild it with another shift without a copy).
    pub fn into_matrix(mut self) -> BlockCsr {
        self.levels.swap_remove(0).a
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
        let mut rc = vec![0.0; 6 * p.cols];
        pt.apply(p, &r, &mut rc);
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
        let lambda = lowest_eigenvalue(&m, &[], 200);
        let exact = 2.0 - 2.0 * (std::f64::consts::PI / (n + 1) as f64).cos();
        assert!(
            (lambda - exact).abs() < 1e-6 * exact.max(1.0) + 1e-9,
            "{lambda} vs {exact}"
        );
    }
    #[test]
    fn minres_solves_an_indefinite_chain_to_the_dense_solution() {
        // The chain's Laplacian minus 0.01: nine of its axial eigenvalues
        // (2 − 2 cos(kπ/301), k ≤ 9) fall below zero, none within 1e-3 of
        // it. Preconditioned by the hierarchy of the definite chain, MINRES
        // must reach the dense LU solution.
        let n = 300;
        let sigma = 0.01;
        let (a, x0) = chain(n);
        let mut shifted = a.clone();
        for i in 0..n {
            let d = shifted.diagonal_mut(i);
            for k in 0..6 {
                d[(k, k)] -= sigma;
            }
        }
        let m = Hierarchy::new(a, &x0, &vec![false; 6 * n], 1.0, None);
        let b: Vec<f64> = (0..6 * n).map(|k| ((k % 7) as f64) - 3.0).collect();
        let mut x = vec![0.0; 6 * n];
        let its = minres(&shifted, &m, &[], &b, &mut x, 1e-12, 2000)
            .unwrap()
            .expect("a positive preconditioner");
        let exact = dense(&shifted)
            .lu()
            .solve(&DVector::from_column_slice(&b))
            .expect("nonsingular");
        let scale = exact.amax();
        for k in 0..6 * n {
            assert!(
                (x[k] - exact[k]).abs() < 1e-8 * scale,
                "{k}: {} vs {}",
                x[k],
                exact[k]
            );
        }
        assert!(its < 200, "{its}");
    }
}
