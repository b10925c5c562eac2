//! Conjugate gradients, MINRES and LOBPCG preconditioned by the hierarchy.

use super::{dot, BlockCsr, Hierarchy};
use crate::error::{Error, Result};
use crate::solver::ordered_sums;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// v ← v − Σ (g·v) g over the orthonormal vectors `deflate`.
fn project_out(deflate: &[Vec<f64>], v: &mut [f64]) {
    for g in deflate {
        let c = dot(g, v);
        v.par_iter_mut().zip(g).for_each(|(vi, gi)| *vi -= c * gi);
    }
}

/// The outcome of one preconditioned CG solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CgOutcome {
    /// Converged in this many iterations.
    Converged(usize),
    /// A search direction p with pᵀAp ≤ 0 was met: its Rayleigh quotient
    /// pᵀAp / pᵀp (evidence of a non-positive eigenvalue at most that).
    NegativeCurvature { rayleigh: f64, iterations: usize },
}

/// Preconditioned CG on A x = b (x from zero), with the columns of
/// `deflate` (orthonormal null vectors of A, e.g. the gear modes of a
/// bipartite lattice) projected out of every preconditioned residual and of
/// the result, so the iterate stays in their complement as the direct
/// path's does. Stops at ‖r‖ ≤ `rel_tol` ‖b‖.
pub fn pcg(
    m: &Hierarchy,
    deflate: &[Vec<f64>],
    b: &[f64],
    x: &mut [f64],
    rel_tol: f64,
    max_iterations: usize,
) -> Result<CgOutcome> {
    let a = m.matrix();
    let n = b.len();
    let project = |v: &mut [f64]| project_out(deflate, v);
    x.iter_mut().for_each(|v| *v = 0.0);
    let mut r = b.to_vec();
    project(&mut r);
    let bnorm = dot(&r, &r).sqrt();
    if bnorm == 0.0 {
        return Ok(CgOutcome::Converged(0));
    }
    let mut z = vec![0.0; n];
    m.precondition(&r, &mut z);
    project(&mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut ap = vec![0.0; n];
    for it in 1..=max_iterations {
        a.apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            return Ok(CgOutcome::NegativeCurvature {
                rayleigh: pap / dot(&p, &p),
                iterations: it,
            });
        }
        let alpha = rz / pap;
        x.par_iter_mut()
            .zip(&p)
            .for_each(|(xi, pi)| *xi += alpha * pi);
        r.par_iter_mut()
            .zip(&ap)
            .for_each(|(ri, ai)| *ri -= alpha * ai);
        if dot(&r, &r).sqrt() <= rel_tol * bnorm {
            project(x);
            return Ok(CgOutcome::Converged(it));
        }
        m.precondition(&r, &mut z);
        project(&mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        p.par_iter_mut()
            .zip(&z)
            .for_each(|(pi, zi)| *pi = zi + beta * *pi);
    }
    Err(Error::Solver(format!(
        "multigrid-preconditioned conjugate gradients did not reach a relative residual of {rel_tol:.0e} in {max_iterations} iterations: the preconditioner does not work on this tangent; [solver] linear = \"direct\" solves it by factorisation"
    )))
}

/// Preconditioned MINRES (Paige & Saunders 1975, in the form of Elman,
/// Silvester & Wathen, *Finite Elements and Fast Iterative Solvers*, alg.
/// 4.1) on `op` x = b for a symmetric `op` that may be indefinite, with the
/// symmetric positive definite preconditioner `m` (a hierarchy of `op`
/// shifted to definiteness). Where CG meets a direction of negative
/// curvature, MINRES minimises the residual over the same Krylov space and
/// so gives the Newton correction of the tangent itself, as the direct
/// path's LDLᵀ does, where CG on the shifted tangent gives a damped one
/// whose iteration stalls along the softened mode. `deflate` as for
/// [`pcg`]. Stops when the residual in the M⁻¹ norm falls to `rel_tol`
/// times that of b; returns the iterations, or None when the
/// preconditioner turned out not to be positive (then no answer is
/// claimed).
pub fn minres(
    op: &BlockCsr,
    m: &Hierarchy,
    deflate: &[Vec<f64>],
    b: &[f64],
    x: &mut [f64],
    rel_tol: f64,
    max_iterations: usize,
) -> Result<Option<usize>> {
    let n = b.len();
    let project = |v: &mut [f64]| project_out(deflate, v);
    x.iter_mut().for_each(|v| *v = 0.0);
    let mut v = b.to_vec();
    project(&mut v);
    let mut z = vec![0.0; n];
    m.precondition(&v, &mut z);
    project(&mut z);
    let zv = dot(&z, &v);
    if zv == 0.0 {
        return Ok(Some(0));
    }
    if zv.is_nan() || zv < 0.0 {
        return Ok(None);
    }
    let mut gamma = zv.sqrt();
    let gamma_start = gamma;
    let (mut gamma_prev, mut eta) = (1.0, gamma);
    let (mut s_prev, mut s, mut c_prev, mut c) = (0.0, 0.0, 1.0, 1.0);
    let mut v_prev = vec![0.0; n];
    let (mut w_prev, mut w) = (vec![0.0; n], vec![0.0; n]);
    let mut az = vec![0.0; n];
    let mut z_next = vec![0.0; n];
    for it in 1..=max_iterations {
        z.par_iter_mut().for_each(|zi| *zi /= gamma);
        op.apply(&z, &mut az);
        let delta = dot(&az, &z);
        // v_{j+1} = A z_j − (δ/γ_j) v_j − (γ_j/γ_{j−1}) v_{j−1}, into v_prev.
        let (a1, a2) = (delta / gamma, gamma / gamma_prev);
        v_prev
            .par_iter_mut()
            .zip(&az)
            .zip(&v)
            .for_each(|((vp, a), vj)| *vp = a - a1 * vj - a2 * *vp);
        std::mem::swap(&mut v, &mut v_prev);
        // z_{j+1} = M⁻¹ v_{j+1}; z_j is still needed for w.
        m.precondition(&v, &mut z_next);
        project(&mut z_next);
        let zv = dot(&z_next, &v);
        if zv.is_nan() || zv < 0.0 {
            return Ok(None);
        }
        let gamma_next = zv.sqrt();
        // The QR factorisation of the tridiagonal Lanczos matrix by Givens
        // rotations, one column per iteration.
        let alpha0 = c * delta - c_prev * s * gamma;
        let alpha1 = alpha0.hypot(gamma_next);
        let alpha2 = s * delta + c_prev * c * gamma;
        let alpha3 = s_prev * gamma;
        (c_prev, s_prev) = (c, s);
        (c, s) = (alpha0 / alpha1, gamma_next / alpha1);
        // w_{j+1} = (z_j − α3 w_{j−1} − α2 w_j)/α1, into w_prev.
        w_prev
            .par_iter_mut()
            .zip(&w)
            .zip(&z)
            .for_each(|((wp, wj), zj)| *wp = (zj - alpha3 * *wp - alpha2 * wj) / alpha1);
        std::mem::swap(&mut w, &mut w_prev);
        let step = c * eta;
        x.par_iter_mut()
            .zip(&w)
            .for_each(|(xi, wi)| *xi += step * wi);
        eta *= -s;
        if !eta.is_finite() || !alpha1.is_finite() {
            return Ok(None);
        }
        if eta.abs() <= rel_tol * gamma_start || gamma_next == 0.0 {
            project(x);
            return Ok(Some(it));
        }
        (gamma_prev, gamma) = (gamma, gamma_next);
        std::mem::swap(&mut z, &mut z_next);
    }
    Err(Error::Solver(format!(
        "multigrid-preconditioned MINRES did not reach a relative residual of {rel_tol:.0e} in {max_iterations} iterations: the preconditioner does not work on this tangent; [solver] linear = \"direct\" solves it by factorisation"
    )))
}

/// The lowest eigenvalue of A in the complement of `deflate`, estimated by
/// LOBPCG with one vector (Knyazev 2001) preconditioned by the hierarchy,
/// until the residual is 1e-10 of the largest diagonal. A Rayleigh
/// quotient is an upper bound of the lowest eigenvalue, so a negative
/// estimate is evidence of a negative mode, whatever the Krylov method did.
///
/// With a `threshold` the iteration stops as soon as the estimate is clear
/// of it: below it (the upper bound already decides), or above it by ten
/// times the residual (the eigenvalue the estimate has converged to lies
/// within the residual of it). A stability check needs that verdict, not
/// the digits: on the paper's cube the estimate is 1.41e-3 of the largest
/// diagonal after 8 iterations, and the same to 3 digits after 60.
///
/// Measured and not kept: a start prolongated from the coarsest level's
/// lowest mode (a long wave) took a 40-cell cube's check from 14 to 9
/// iterations, but on a slender strip at −1.25 % LOBPCG then settled on a
/// long wave and missed the mode at −1.006e-6 of the largest diagonal that
/// this start finds (and the direct path's factorisation confirms); so did
/// the sum of the two starts.
pub fn lowest_eigenvalue(
    m: &Hierarchy,
    deflate: &[Vec<f64>],
    iterations: usize,
    threshold: Option<f64>,
) -> f64 {
    let a = m.matrix();
    let n = 6 * a.rows;
    let scale = a.max_diagonal().max(f64::MIN_POSITIVE);
    // A smooth start (the lowest modes of a lattice are long waves).
    let mut x: Vec<f64> = (0..n)
        .map(|k| ((k / 6) as f64 * 0.37).sin() + 0.1 * ((k % 6) as f64))
        .collect();
    project_out(deflate, &mut x);
    let s = 1.0 / norm(&x);
    scale_by(&mut x, s);
    let mut ax = vec![0.0; n];
    a.apply(&x, &mut ax);
    let mut lambda = dot(&x, &ax);
    // The search direction and its image, once there is one.
    let mut previous: Option<(Vec<f64>, Vec<f64>)> = None;
    let mut r = vec![0.0; n];
    let mut scratch = Vec::new();
    for _ in 0..iterations {
        r.par_iter_mut()
            .zip(&ax)
            .zip(&x)
            .for_each(|((r, a), b)| *r = a - lambda * b);
        let residual = norm(&r);
        if residual < 1e-10 * scale {
            break;
        }
        if let Some(t) = threshold {
            if lambda < t || residual < 0.1 * (lambda - t) {
                break;
            }
        }
        let mut w = vec![0.0; n];
        m.precondition(&r, &mut w);
        project_out(deflate, &mut w);
        let s = 1.0 / norm(&w);
        scale_by(&mut w, s);
        // The one product of an iteration: the images of x and of the
        // direction are carried as the same combinations as the vectors
        // (as Knyazev's implementation does), instead of recomputing them
        // with three products.
        let mut aw = vec![0.0; n];
        a.apply(&w, &mut aw);
        // Rayleigh-Ritz on span{x, w, previous}: its Gram and stiffness
        // matrices in one pass over the basis and its images (each entry
        // summed in the order `dot` sums it: the same bits as one `dot`
        // each, without 18 passes over the vectors).
        let zero = vec![0.0; if previous.is_some() { 0 } else { n }];
        let (p_prev, ap_prev) = previous
            .as_ref()
            .map_or((&zero[..], &zero[..]), |(p, ap)| (&p[..], &ap[..]));
        let k = if previous.is_some() { 3 } else { 2 };
        let sums = ordered_sums(n, &mut scratch, |i| {
            let (b, im) = ([x[i], w[i], p_prev[i]], [ax[i], aw[i], ap_prev[i]]);
            [
                b[0] * b[0],
                b[0] * b[1],
                b[0] * b[2],
                b[1] * b[1],
                b[1] * b[2],
                b[2] * b[2],
                b[0] * im[0],
                b[0] * im[1],
                b[0] * im[2],
                b[1] * im[0],
                b[1] * im[1],
                b[1] * im[2],
                b[2] * im[0],
                b[2] * im[1],
                b[2] * im[2],
            ]
        });
        // Where the Gram matrix's entry (i, j) is among the six sums.
        const GRAM: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
        let gram = DMatrix::from_fn(k, k, |i, j| sums[GRAM[i][j]]);
        let stiff = DMatrix::from_fn(k, k, |i, j| sums[6 + 3 * i + j]);
        let Some(chol) = gram.cholesky() else {
            previous = None;
            continue;
        };
        let l_inv = chol
            .l()
            .try_inverse()
            .expect("triangular, positive diagonal");
        let reduced = &l_inv * &stiff * l_inv.transpose();
        let reduced = (&reduced + reduced.transpose()) * 0.5;
        let e = reduced.symmetric_eigen();
        let (imin, _) = e
            .eigenvalues
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (i, &v)| if v < b.1 { (i, v) } else { b },
            );
        let coeffs = l_inv.transpose() * e.eigenvectors.column(imin);
        // The new iterate, the new direction and their images in one pass,
        // each sum in the basis order (0 + c₀v₀ + c₁v₁ + c₂v₂; the
        // direction without x's term).
        let c = [coeffs[0], coeffs[1], if k == 3 { coeffs[2] } else { 0.0 }];
        let (mut xn, mut axn, mut p, mut ap) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        xn.par_chunks_mut(6)
            .zip(axn.par_chunks_mut(6))
            .zip(p.par_chunks_mut(6).zip(ap.par_chunks_mut(6)))
            .enumerate()
            .with_min_len(256)
            .for_each(|(row, ((xn, axn), (p, ap)))| {
                for d in 0..6 {
                    let i = 6 * row + d;
                    let (b, im) = ([x[i], w[i], p_prev[i]], [ax[i], aw[i], ap_prev[i]]);
                    let mut s = [0.0, 0.0, 0.0, 0.0];
                    for t in 0..k {
                        if t > 0 {
                            s[2] += c[t] * b[t];
                            s[3] += c[t] * im[t];
                        }
                        s[0] += c[t] * b[t];
                        s[1] += c[t] * im[t];
                    }
                    (xn[d], axn[d], p[d], ap[d]) = (s[0], s[1], s[2], s[3]);
                }
            });
        let s = 1.0 / norm(&xn);
        scale_by(&mut xn, s);
        scale_by(&mut axn, s);
        let s = 1.0 / norm(&p);
        scale_by(&mut p, s);
        scale_by(&mut ap, s);
        x = xn;
        ax = axn;
        lambda = dot(&x, &ax);
        previous = Some((p, ap));
    }
    lambda
}

/// The Euclidean norm (an ordered sum, as [`dot`]).
fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

/// v ← s v, unless s is not finite (a zero vector stays zero).
fn scale_by(v: &mut [f64], s: f64) {
    if s.is_finite() {
        v.par_iter_mut().for_each(|x| *x *= s);
    }
}
