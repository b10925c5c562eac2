//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996)
//! preconditioning conjugate gradients for the static solver's Newton
//! correction on specimens too big to factorise.
//!
//! Every unknown belongs to a particle (u and ψ = ℓθ, six per particle), so
//! the matrices are stored as 6 × 6 blocks, one per coupled particle pair;
//! a prescribed degree of freedom keeps its row as an identity row, which
//! keeps every block 6 × 6 at every level. CG's matrix is the tangent in
//! double precision; the V-cycle's levels (the finest a copy of the
//! tangent) and prolongations, which only precondition, are stored in
//! single precision (`blocks`, [`Hierarchy`]). The near-null space of a
//! bonded packing is its six rigid-body motions (u = t + ω × x, θ = ω); each
//! aggregate of particles carries them to the next level, so that the coarse
//! levels represent the smooth, nearly rigid motions the block-Jacobi
//! smoother cannot reduce, and the iteration count does not grow with the
//! specimen. All products are row-parallel with each row summed in a fixed
//! order, and every dot product is an ordered sum, so the bits do not depend
//! on the thread count.
//!
//! The finest level is assembled, not applied matrix-free from the bond
//! loop: a matrix-free product evaluates every bond's Hessian through the
//! law (the one representation every law provides), and one such pass costs
//! half a tangent assembly, which evaluates each bond from both ends: tens
//! of times the cost of a product from the assembled blocks, and a solve
//! takes ~200 finest-level products (three per CG iteration, the power
//! iterations, LOBPCG). Nor would it lower the peak memory: the setup needs
//! the assembled matrix (block-Jacobi inverses, the smoothed prolongation,
//! the Galerkin product), which a solve then holds beside its copy.
//! A law-specific compact form (a bond's direction and stiffnesses) would
//! leave generic laws behind.

mod aggregation;
mod blocks;
mod gears;
mod krylov;
mod products;

use blocks::Restriction;
pub use blocks::{dot, Block, BlockCsr};
pub(crate) use blocks::{filled_in_parallel, row_parts, Stored};
pub use gears::{gear_modes, sublattices};
pub use krylov::{lowest_eigenvalue, minres, pcg, CgOutcome};
use products::{product, Transpose};

use aggregation::{aggregate, tentative, NearNull, ISOLATED, STRENGTH};
use blocks::invert_spd;
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use rayon::prelude::*;

type Vec6 = Vector6<f64>;

/// One level of the V-cycle: its matrix in single precision (on the
/// finest level a copy of the tangent: see [`Hierarchy`]), block-Jacobi
/// inverse and Chebyshev bounds, and the prolongation to it from the next.
struct Level {
    a: BlockCsr<f32>,
    diag_inv: Vec<Block>,
    /// Upper bound of the spectrum of D⁻¹A (power iteration, ×1.1).
    lambda_max: f64,
    /// Prolongation from the next level (single precision) and the
    /// restriction by its rows (none on the coarsest).
    p: Option<(BlockCsr<f32>, Restriction)>,
}

/// What one coarsening step makes: the level's smoother and prolongation,
/// and the next level with its near-null space.
struct Coarsened {
    diag_inv: Vec<Block>,
    lambda_max: f64,
    p: BlockCsr<f32>,
    pt: Restriction,
    coarse: BlockCsr<f32>,
    near_null: Vec<NearNull>,
}

/// Where a level's near-null space comes from: on the finest level the
/// rigid-body (and gear) motions of its particles, re-centred on each
/// aggregate once the aggregates are known; on a coarse level the previous
/// step's tentative factors.
enum NearNullOf<'a> {
    Particles {
        positions: &'a [Vector3<f64>],
        fixed: &'a [bool],
        ell: f64,
        sublattice: Option<&'a [i8]>,
    },
    Aggregates(Vec<NearNull>),
}

/// The coarsest level's solver: a dense LLᵀ of its matrix (faer, one
/// thread: the same bits for any pool), or, when a mechanism left it
/// singular, the inverse on its positive eigenspace.
enum Coarsest {
    Cholesky(faer::Mat<f64>),
    Pseudo(DMatrix<f64>),
}

impl Coarsest {
    fn new<S: Stored>(a: &BlockCsr<S>) -> Self {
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
///
/// The V-cycle reads single-precision levels only, the finest a copy of
/// the tangent rounded once: its two products a cycle (the smoother's
/// residuals) read half the bytes, and CG's own product reads the tangent
/// in double precision, so the equation solved and the answer are those
/// of the tangent; only the preconditioner moved (by the rounding, 6e-8 of
/// each entry), and CG takes the same iterations. The copy is the price:
/// half the tangent's blocks more memory (BENCHMARKS.md, "The iterative
/// path").
pub struct Hierarchy {
    /// The tangent, the operator CG and the stability check apply.
    tangent: BlockCsr,
    /// The levels, the finest first, the coarsest last.
    levels: Vec<Level>,
    coarsest: Coarsest,
}

/// Degree of the Chebyshev smoother (pre and post). Degree 1 (block
/// Jacobi damped by the Chebyshev scaling) costs the finest level three
/// products per CG iteration instead of five, and those products run at the
/// memory's bandwidth: a few more CG iterations than degree 2, each
/// cheaper, and the solve faster; degree 3 saves iterations but no time
/// (BENCHMARKS.md, "The iterative path").
const CHEBYSHEV_DEGREE: usize = 1;
/// Chebyshev targets [λmax / 30, λmax]: the upper part of the spectrum that
/// the coarse levels do not represent (the usual choice in ML and MueLu).
const CHEBYSHEV_RATIO: f64 = 30.0;
/// Levels stop coarsening at this many block rows: solved densely, by a
/// factorisation whose cost grows as the cube of its rows, on one thread:
/// a few hundred rows made that factorisation most of a small cube's
/// solve, while one level more costs nearly nothing and leaves the CG
/// iterations the same.
const COARSEST_BLOCKS: usize = 60;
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
        let particles = NearNullOf::Particles {
            positions,
            fixed,
            ell,
            sublattice,
        };
        let first = if a.rows > COARSEST_BLOCKS && MAX_LEVELS > 1 {
            coarsen(&a, 0, particles, groups)
        } else {
            None
        };
        let Some(step) = first else {
            return Hierarchy {
                coarsest: Coarsest::new(&a),
                levels: vec![Level::last(a.narrowed())],
                tangent: a,
            };
        };
        let mut levels = vec![Level {
            a: a.narrowed(),
            diag_inv: step.diag_inv,
            lambda_max: step.lambda_max,
            p: Some((step.p, step.pt)),
        }];
        let (mut current, mut near_null) = (step.coarse, step.near_null);
        while current.rows > COARSEST_BLOCKS && levels.len() + 1 < MAX_LEVELS {
            let depth = levels.len();
            let Some(step) = coarsen(&current, depth, NearNullOf::Aggregates(near_null), groups)
            else {
                break;
            };
            levels.push(Level {
                a: current,
                diag_inv: step.diag_inv,
                lambda_max: step.lambda_max,
                p: Some((step.p, step.pt)),
            });
            (current, near_null) = (step.coarse, step.near_null);
        }
        let coarsest = Coarsest::new(&current);
        levels.push(Level::last(current));
        Hierarchy {
            tangent: a,
            levels,
            coarsest,
        }
    }

    /// Levels, with the block rows of each.
    pub fn sizes(&self) -> Vec<usize> {
        self.levels.iter().map(|l| l.a.rows).collect()
    }

    /// The tangent, in double precision (the finest level's operator).
    pub fn matrix(&self) -> &BlockCsr {
        &self.tangent
    }

    /// Whether the finest level has coarse levels under it, which a
    /// refreshed finest matrix can keep ([`Self::refresh_finest`]); a
    /// one-level hierarchy's solver factorised its matrix itself.
    pub fn can_lag(&self) -> bool {
        self.levels[0].p.is_some()
    }

    /// A refreshed tangent `a` (the same unknowns) on the finest level,
    /// with its own block-Jacobi smoother and a spectral bound that also
    /// keeps the one before (`LAGGED_POWER_ITERATIONS`), under the
    /// prolongations and coarse levels built from the matrix before: a
    /// lagged preconditioner (PETSc's `-snes_lag_preconditioner`). CG
    /// solves with `a` exactly; only how fast depends on how far `a` has
    /// moved from the matrix the coarse levels came from. The old matrix
    /// is dropped before `make` assembles the new one, so that the two are
    /// never held together.
    pub fn refresh_finest(&mut self, make: impl FnOnce() -> BlockCsr) {
        assert!(
            self.can_lag(),
            "a one-level hierarchy is rebuilt, not lagged"
        );
        let finest = &mut self.levels[0];
        self.tangent = BlockCsr::default();
        finest.a = BlockCsr::default();
        finest.diag_inv = Vec::new();
        let a = make();
        let (diag_inv, lambda_max) = smoother(&a, LAGGED_POWER_ITERATIONS);
        finest.a = a.narrowed();
        finest.diag_inv = diag_inv;
        finest.lambda_max = finest.lambda_max.max(lambda_max);
        self.tangent = a;
    }

    /// The tangent, the rest of the hierarchy dropped (to
    /// rebuild it with another shift without a copy).
    pub fn into_matrix(self) -> BlockCsr {
        self.tangent
    }

    /// z = M⁻¹ r by one V-cycle.
    pub fn precondition(&self, r: &[f64], z: &mut [f64]) {
        self.cycle(0, r, z);
    }

    /// The V-cycle from level `k` (0 the finest) on A_k x = b.
    fn cycle(&self, k: usize, b: &[f64], x: &mut [f64]) {
        let level = &self.levels[k];
        let Some((p, pt)) = &level.p else {
            self.coarsest.solve(b, x);
            return;
        };
        chebyshev(level, b, x, true);
        let mut r = vec![0.0; b.len()];
        level.a.residual(b, x, &mut r);
        let mut rc = vec![0.0; 6 * p.cols];
        pt.apply(p, &r, &mut rc);
        let mut xc = vec![0.0; rc.len()];
        self.cycle(k + 1, &rc, &mut xc);
        p.apply_add(&xc, x);
        chebyshev(level, b, x, false);
    }
}

impl Level {
    /// The coarsest level: its matrix only (its solver is [`Coarsest`]).
    fn last(a: BlockCsr<f32>) -> Self {
        Level {
            a,
            diag_inv: Vec::new(),
            lambda_max: 0.0,
            p: None,
        }
    }
}

/// One coarsening step of `a`, the level `depth` (0 the finest): its
/// aggregates, smoother, smoothed prolongation and Galerkin product; None
/// when no useful coarsening is left.
fn coarsen<S: Stored>(
    a: &BlockCsr<S>,
    depth: usize,
    near_null: NearNullOf,
    groups: usize,
) -> Option<Coarsened> {
    let theta = STRENGTH * 0.5f64.powi(depth as i32);
    // The finest level's nodes are particles; a coarse level's are
    // aggregates, each `groups` block rows.
    let per_node = if depth == 0 { 1 } else { groups };
    // The particles are aggregated two couplings deep (distance-two
    // aggregates of ~37 BCC particles, against ~11 for neighbourhoods): the
    // first coarse level, which had as many blocks as the finest, shrinks
    // to a quarter of them (the first prolongation from 0.8 of them to
    // 0.6), and with it the first Galerkin products, the second level's
    // and every V-cycle's work below the finest, and the peak memory. CG
    // takes more iterations, still flat in the size, each cheaper
    // (BENCHMARKS.md, "The iterative path"). Aggregating the first level's
    // aggregates instead makes the iterations grow with the size. The
    // coarse levels keep neighbourhood aggregates: theirs are already 3-D
    // blocks of aggregates.
    let aggregates = aggregate(a, theta, per_node, depth == 0);
    let count = aggregates
        .iter()
        .filter(|&&g| g != ISOLATED)
        .map(|&g| g as usize + 1)
        .max()
        .unwrap_or(0);
    if count == 0 || 2 * count * per_node > a.rows {
        return None; // no useful coarsening left
    }
    let near_null = match near_null {
        NearNullOf::Aggregates(modes) => modes,
        NearNullOf::Particles {
            positions,
            fixed,
            ell,
            sublattice,
        } => particle_modes(&aggregates, count, positions, fixed, ell, sublattice),
    };
    let (tentative, coarse_near_null) = tentative(&aggregates, count, &near_null, groups);
    drop(near_null);
    let (diag_inv, lambda_max) = smoother(a, POWER_ITERATIONS);
    // P = (I − ω D⁻¹ A) P_tent, ω = 4 / (3 λmax): the prolongation
    // smoothed once so that the coarse basis has low energy; each row of
    // A·P_tent formed for its own row of P only.
    let omega = 4.0 / (3.0 * lambda_max);
    let p: BlockCsr<f32> = product(
        a.rows,
        &tentative,
        |_| 0,
        |i| a.row_cols(i),
        |i| a.wide_row(i),
        |i, cols, row| {
            let d_inv = &diag_inv[i];
            for b in row.iter_mut() {
                *b = -omega * d_inv * *b;
            }
            // Row i's own aggregate is among its columns: A's diagonal
            // block is in the pattern.
            for (g, t) in tentative.row(i) {
                let k = cols.binary_search(&(g as u32)).expect("own aggregate");
                row[k] += t;
            }
        },
    );
    drop(tentative);
    let mut coarse: BlockCsr<f32> = Transpose::of(&p).galerkin(a, &p);
    let pt = Restriction::of(&p);
    // A coarse unknown the near-null space left empty (an aggregate of
    // prescribed particles) is decoupled: an identity row.
    let scale = coarse.max_diagonal().max(f64::MIN_POSITIVE);
    for i in 0..coarse.rows {
        coarse.update_diagonal(i, |d| {
            for k in 0..6 {
                if d[(k, k)].abs() <= 1e-14 * scale {
                    d[(k, k)] = scale;
                }
            }
        });
    }
    Some(Coarsened {
        diag_inv,
        lambda_max,
        p,
        pt,
        coarse,
        near_null: coarse_near_null,
    })
}

/// The finest level's near-null space per particle: its rigid-body motions
/// about its aggregate's centre, and with a sublattice colouring its gear
/// motions; prescribed rows zero.
fn particle_modes(
    aggregates: &[u32],
    count: usize,
    positions: &[Vector3<f64>],
    fixed: &[bool],
    ell: f64,
    sublattice: Option<&[i8]>,
) -> Vec<NearNull> {
    let mut centre = vec![(Vector3::zeros(), 0.0); count];
    for (p, &g) in aggregates.iter().enumerate() {
        if g != ISOLATED {
            centre[g as usize].0 += positions[p];
            centre[g as usize].1 += 1.0;
        }
    }
    // Each particle's blocks on its own, in parallel, as the blocks of
    // P_tent made from them.
    (0..aggregates.len())
        .into_par_iter()
        .with_min_len(256)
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
        .collect()
}

/// `a` as a dense matrix (the coarsest level's solver; checks).
fn dense<S: Stored>(a: &BlockCsr<S>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(6 * a.rows, 6 * a.cols);
    for i in 0..a.rows {
        for (c, b) in a.wide_row(i) {
            m.view_mut((6 * i, 6 * c), (6, 6)).copy_from(&b);
        }
    }
    m
}

/// Power iterations of a level's spectral bound, from a fixed start: fewer
/// leave the bound below λmax where the top eigenvalues are few (the chain
/// of `multigrid_cg_solves_a_chain_to_the_closed_form`), and degree-1
/// Chebyshev then diverges.
const POWER_ITERATIONS: usize = 15;
/// Power iterations of a refreshed finest level's bound, which also keeps
/// the bound it had: a lagged refresh moves the tangent by the strain of a
/// load step, which moves the estimate only in its fifth digit, while the
/// full count's products are a noticeable part of a big refresh. (More
/// iterations are not better on the coarse levels, whose estimates are
/// still rising at 15: more CG iterations follow.)
const LAGGED_POWER_ITERATIONS: usize = 5;

/// Block-Jacobi inverses and an upper bound of the spectrum of D⁻¹A
/// (`iterations` power iterations from a fixed start, ×1.1: the usual
/// safety margin).
fn smoother<S: Stored>(a: &BlockCsr<S>, iterations: usize) -> (Vec<Block>, f64) {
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
    for _ in 0..iterations {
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
/// Methods, alg. 12.1); from zero (x's values ignored) when `from_zero`.
/// The polynomial is fixed, so pre- and post-smoothing are the same
/// symmetric operator and the V-cycle is symmetric. Each step's update is
/// one pass over the rows, and the first step's residual is one fused
/// product (b itself from zero), so degree 1, the kept one, reads each
/// vector once.
fn chebyshev(level: &Level, b: &[f64], x: &mut [f64], from_zero: bool) {
    let (hi, lo) = (level.lambda_max, level.lambda_max / CHEBYSHEV_RATIO);
    let (theta, delta) = (0.5 * (hi + lo), 0.5 * (hi - lo));
    let sigma = theta / delta;
    let n = b.len();
    let mut r = if from_zero {
        std::borrow::Cow::Borrowed(b)
    } else {
        let mut r = vec![0.0; n];
        level.a.residual(b, x, &mut r);
        std::borrow::Cow::Owned(r)
    };
    // Only a higher degree needs the step d and the residual afterwards.
    let later = CHEBYSHEV_DEGREE > 1;
    let mut d = vec![0.0; if later { n } else { 0 }];
    jacobi_step(&level.diag_inv, &r, theta, x, &mut d, from_zero);
    if !later {
        return;
    }
    let mut rho = 1.0 / sigma;
    let (mut ad, mut z) = (vec![0.0; n], vec![0.0; n]);
    // Empty for the kept degree 1 (returned above); the steps of a higher
    // degree, kept so that the degree stays a constant to re-measure.
    #[allow(clippy::reversed_empty_ranges)]
    for _ in 1..CHEBYSHEV_DEGREE {
        level.a.apply(&d, &mut ad);
        let r = r.to_mut();
        r.par_iter_mut().zip(&ad).for_each(|(ri, a)| *ri -= a);
        z.copy_from_slice(r);
        apply_blocks(&level.diag_inv, &mut z);
        let rho_next = 1.0 / (2.0 * sigma - rho);
        let (c1, c2) = (rho_next * rho, 2.0 * rho_next / delta);
        d.par_iter_mut()
            .zip(&z)
            .for_each(|(di, zi)| *di = c1 * *di + c2 * zi);
        x.par_iter_mut().zip(&d).for_each(|(xi, di)| *xi += di);
        rho = rho_next;
    }
}

/// The first Chebyshev step in one pass: x ← x + D⁻¹r/θ (x ← 0 + D⁻¹r/θ
/// from zero), and d ← D⁻¹r/θ when d is not empty.
fn jacobi_step(
    diag_inv: &[Block],
    r: &[f64],
    theta: f64,
    x: &mut [f64],
    d: &mut [f64],
    from_zero: bool,
) {
    let step = |k: usize, xi: &mut [f64]| -> Vec6 {
        let s = diag_inv[k] * Vec6::from_column_slice(&r[6 * k..6 * k + 6]) / theta;
        for (xa, sa) in xi.iter_mut().zip(s.iter()) {
            *xa = if from_zero { 0.0 } else { *xa } + sa;
        }
        s
    };
    if d.is_empty() {
        x.par_chunks_mut(6)
            .enumerate()
            .with_min_len(256)
            .for_each(|(k, xi)| {
                step(k, xi);
            });
    } else {
        x.par_chunks_mut(6)
            .zip(d.par_chunks_mut(6))
            .enumerate()
            .with_min_len(256)
            .for_each(|(k, (xi, di))| di.copy_from_slice(step(k, xi).as_slice()));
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
        // Stopped short of convergence, it is an error that names the
        // remedy, not a result.
        let mut x = vec![0.0; 6 * n];
        let err = pcg(&m, &[], &b, &mut x, 1e-12, 2).expect_err("2 iterations are too few");
        assert!(err.to_string().contains("linear = \"direct\""), "{err}");
    }

    #[test]
    fn the_lowest_eigenvalue_of_a_chain_is_the_closed_form() {
        // The u_x block is tridiag(−1, 2, −1): λmin = 2 − 2 cos(π/(n+1));
        // the other unknowns have eigenvalue 1.
        let n = 300;
        let (a, x0) = chain(n);
        let m = Hierarchy::new(a, &x0, &vec![false; 6 * n], 1.0, None);
        let lambda = lowest_eigenvalue(&m, &[], 200, None);
        let exact = 2.0 - 2.0 * (std::f64::consts::PI / (n + 1) as f64).cos();
        assert!(
            (lambda - exact).abs() < 1e-6 * exact.max(1.0) + 1e-9,
            "{lambda} vs {exact}"
        );
        // Stopped at a threshold: above the lowest eigenvalue, the estimate
        // must fall below it (an upper bound that decides); below it, the
        // estimate must be the lowest eigenvalue (within 10 %: the next one
        // is 4× it), not a higher one the iteration happened to near.
        let above = lowest_eigenvalue(&m, &[], 200, Some(2.0 * exact));
        assert!(above < 2.0 * exact, "{above} vs threshold {}", 2.0 * exact);
        let below = lowest_eigenvalue(&m, &[], 200, Some(0.5 * exact));
        assert!(
            below >= exact * (1.0 - 1e-9) && below < 1.1 * exact,
            "{below} vs {exact}"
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
