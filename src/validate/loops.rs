//! The energy checks' closed loops: random loops in a pair's 12 degrees of freedom, their midpoint work, and the bound on a kink's quadrature error.

use super::*;

/// Work of the bond forces around a closed loop: each translation a closed
/// curve, each particle rotating back and forth about its own fixed axis.
/// The midpoint rule on a smooth periodic integrand is spectrally accurate.
/// A random closed loop in the 12 degrees of freedom of a bonded pair.
pub(super) struct LoopPath {
    pub(super) c: Case,
    pub(super) a: [Vector3<f64>; 4],
    pub(super) u: [Vector3<f64>; 2],
    pub(super) th: [f64; 2],
}

impl LoopPath {
    pub(super) fn random(c: Case, g: &mut Lcg) -> Self {
        let a = [0; 4].map(|_| g.vec(0.03 * R));
        let u = [0; 2].map(|_| g.vec(1.0).normalize());
        let th = [0; 2].map(|_| 0.05 * g.next());
        LoopPath { c, a, u, th }
    }

    /// The work of the bond's forces on each of `n` segments of the loop,
    /// by the midpoint rule with the path's exact velocity. For a smooth
    /// periodic integrand their sum converges faster than any power of
    /// 1/n; across a kink of the law (bilinear, yield) only as 1/n².
    pub(super) fn increments(&self, law: &dyn BondLaw, n: usize) -> Vec<f64> {
        let ([ai, bi, aj, bj], [ui, uj], [thi, thj]) = (self.a, self.u, self.th);
        let c = &self.c;
        let tau = 2.0 * std::f64::consts::PI;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let t = tau * (k as f64 + 0.5) / n as f64;
            let m = Case {
                r0: c.r0,
                xi: c.xi + ai * t.sin() + bi * (1.0 - t.cos()),
                xj: c.xj + aj * (2.0 * t).sin() + bj * (1.0 - t.cos()),
                qi: UnitQuaternion::from_scaled_axis(ui * thi * t.sin()) * c.qi,
                qj: UnitQuaternion::from_scaled_axis(uj * thj * (t.sin() + 0.5 * (2.0 * t).sin()))
                    * c.qj,
            };
            let r = m.response(law, false);
            let vi = (ai * t.cos() + bi * t.sin()) * tau;
            let vj = (aj * 2.0 * (2.0 * t).cos() + bj * t.sin()) * tau;
            let wi = ui * thi * t.cos() * tau;
            let wj = uj * thj * (t.cos() + (2.0 * t).cos()) * tau;
            let dw = (r.force_i().dot(&vi)
                + r.torque_i().dot(&wi)
                + r.force_j().dot(&vj)
                + r.torque_j().dot(&wj))
                / n as f64;
            out.push(dw);
        }
        out
    }
}

/// Segments of the loop quadrature.
pub(super) const LOOP_SEGMENTS: usize = 8000;

/// The work of the law's forces around `path`, relative to Σ|increments|,
/// beyond what the quadrature can explain, and that bound.
///
/// A smooth law's midpoint sum is exact to round-off. At a kink of the law
/// (bilinear, yield: the integrand's slope jumps by J within a segment of
/// length h) the midpoint rule errs by at most J h²/8, and the kink's part
/// of the increments' second differences sums to J h² over the ≤ 3
/// segments it touches. That part is the second difference less the mean
/// of those 3 segments away on either side (the smooth trend; for a smooth
/// integrand the remainder is ~h⁴ per segment, ~1e-11 in all at 8,000), so
/// Σ|Δ²_k − ½(Δ²_{k−3} + Δ²_{k+3})|/8 bounds every kink's error (counting
/// each about twice) and is negligible for a smooth law.
pub(super) fn loop_defect(law: &dyn BondLaw, path: &LoopPath) -> (f64, f64, f64) {
    let dw = path.increments(law, LOOP_SEGMENTS);
    let n = dw.len() as isize;
    let at = |k: isize| dw[k.rem_euclid(n) as usize];
    let scale = dw.iter().map(|w| w.abs()).sum::<f64>().max(1e-300);
    let work = dw.iter().sum::<f64>() / scale;
    let d2 = |k: isize| at(k + 1) - 2.0 * at(k) + at(k - 1);
    let bound = (0..n)
        .map(|k| (d2(k) - 0.5 * (d2(k - 3) + d2(k + 3))).abs())
        .sum::<f64>()
        / 8.0
        / scale;
    ((work.abs() - bound).max(0.0) * work.signum(), bound, work)
}
