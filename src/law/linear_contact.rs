//! The linear contact bond of PFC (Table 1 of the paper): a normal spring kn
//! and a shear spring ks at the contact point, no moment stiffness,
//! unbreakable.
//!
//! Finite-strain form, derived from an energy so the law is hyperelastic and
//! objective:
//!
//! E = ½ kn (L − L0)² + ½ ks L0² |P_n ā|²,
//!
//! with L = |r|, n = r/L, P_n = I − n nᵀ, and ā the reference bond direction
//! carried by the particles' mean rotation (the shear is measured against
//! the rotated reference direction, as LAMMPS bpm/rotational does). For
//! small motions L0 P_n ā = −u_s, where u_s = P(u_j − u_i) − (θ_i + θ_j) ×
//! r0/2 is the tangential relative displacement at the contact point (the
//! midpoint), so E → ½kn δL² + ½ks |u_s|²: the contact-point spring. A
//! common rotation of r and ā leaves E unchanged (objectivity); twist and
//! counter-rotation (θ_i = −θ_j) cost no energy at any configuration, as for
//! the contact-point spring.

use super::contract::{
    plain, BondKinematics, BondLaw, BondLoad, BondPhysics, BondResponse, BondRun, LawEntry,
    Matrix6, PeerModel, Vector6,
};
use super::params::LawParams;
use crate::error::Result;
use nalgebra::{Matrix3, Vector3};

pub const NAME: &str = "linear_contact";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "PFC linear contact bond: normal kn and contact-point shear ks, no moment stiffness, unbreakable",
    parameters: &[],
    build: |p: &LawParams| {
        Ok(Box::new(LinearContact::new(p)?))
    },
};

/// The linear contact bond with kn from E* (eq. 1) and ks = kn/(kn/ks).
#[derive(Debug, Clone)]
pub struct LinearContact {
    pub params: LawParams,
}

impl LinearContact {
    pub fn new(params: &LawParams) -> Result<Self> {
        params.validate()?;
        Ok(LinearContact {
            params: params.clone(),
        })
    }
}

impl BondLaw for LinearContact {
    fn name(&self) -> &str {
        NAME
    }

    fn peer_equivalents(&self) -> Vec<PeerModel> {
        if self.params.kn_over_ks.is_infinite() {
            // ks = 0: also a plain harmonic bond network.
            vec![
                PeerModel::LammpsBpmRotational,
                PeerModel::YadeCohFrictMat,
                PeerModel::LammpsHarmonic,
            ]
        } else {
            vec![PeerModel::LammpsBpmRotational, PeerModel::YadeCohFrictMat]
        }
    }

    fn physics(&self, radius: f64, length0: f64) -> BondPhysics {
        let (kn, ks) = self.params.stiffness(radius);
        BondPhysics { kn, ks, length0 }
    }

    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        _state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let Terms {
            l,
            n,
            beta,
            t,
            dl,
            c,
            energy,
            g_r,
            g_a,
        } = Terms::of(phys, kin);
        let (kn, a) = (phys.kn, kin.a);
        let id = Matrix3::identity();
        let p = id - n * n.transpose();
        let mut grad = Vector6::zeros();
        grad.fixed_rows_mut::<3>(0).copy_from(&g_r);
        grad.fixed_rows_mut::<3>(3).copy_from(&g_a);
        if !with_tangent {
            return BondResponse {
                energy: Some(energy),
                grad,
                hess: Matrix6::zeros(),
            };
        }
        // Hessian of |P_n a|² = |a|² − (r·a)²/(r·r) in r, in r and a, in a.
        let h_rr = kn * n * n.transpose() + (kn * dl / l) * p
            - (2.0 * c / (l * l))
                * (a * a.transpose()
                    - 2.0 * beta * (a * n.transpose() + n * a.transpose())
                    - beta * beta * id
                    + 4.0 * beta * beta * n * n.transpose());
        let h_ra = -(2.0 * c / l) * (t * n.transpose() + beta * p);
        let h_aa = 2.0 * c * p;

        let mut hess = Matrix6::zeros();
        hess.fixed_view_mut::<3, 3>(0, 0).copy_from(&h_rr);
        hess.fixed_view_mut::<3, 3>(0, 3).copy_from(&h_ra);
        hess.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&h_ra.transpose());
        hess.fixed_view_mut::<3, 3>(3, 3).copy_from(&h_aa);
        BondResponse {
            energy: Some(energy),
            grad,
            hess,
        }
    }

    fn loads(&self, phys: &BondPhysics, kin: &BondKinematics, _state: &[f64]) -> BondLoad {
        let t = Terms::of(phys, kin);
        kin.loads_from_gradient(Some(t.energy), t.g_r, t.g_a)
    }

    fn loads_batch(
        &self,
        phys: &[BondPhysics],
        run: &BondRun,
        _state: &[f64],
        out: &mut [BondLoad],
    ) {
        // One scratch per run, not per lane pass: zeroing it per 32 bonds
        // was 3.5 % of the explicit step.
        let mut scratch = Lanes {
            x: [[0.0; LANES]; 17],
            y: [[0.0; LANES]; 10],
        };
        for chunk in 0..out.len().div_ceil(LANES) {
            let range = chunk * LANES..((chunk + 1) * LANES).min(out.len());
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2 (checked just above). AVX2
                // without FMA rounds every operation as SSE2 does, so both
                // paths give the same bits.
                unsafe { lanes_avx2(phys, run, range.start, &mut out[range], &mut scratch) };
                continue;
            }
            lanes(phys, run, range.start, &mut out[range], &mut scratch);
        }
    }
}

/// Bonds per lane pass of the explicit step's kernel.
const LANES: usize = 32;

/// The lanes' inputs (n0, r, q_i, q_j, kn, ks, l0: 17 per bond) and
/// outputs (force and torque on i, torque on j, energy: 10), one array per
/// component. Every lane is written before it is read.
struct Lanes {
    x: [[f64; LANES]; 17],
    y: [[f64; LANES]; 10],
}

/// [`lanes`] compiled for AVX2 (four bonds per instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lanes_avx2(
    phys: &[BondPhysics],
    run: &BondRun,
    first: usize,
    out: &mut [BondLoad],
    scratch: &mut Lanes,
) {
    lanes(phys, run, first, out, scratch)
}

/// The loads of up to [`LANES`] bonds (`run`'s bonds `first..`), computed
/// lane by lane with the very code of [`BondLaw::loads`]
/// (`BondKinematics::from_branch`, [`Terms::of`],
/// `loads_from_gradient`) so that the bits are the same: the inputs are
/// copied into one array per component, the loop over the lanes runs
/// every bond's arithmetic side by side (the compiler vectorises it across
/// bonds, square roots and divisions included), and the results are copied
/// back. Unused lanes hold a bond at rest.
#[inline(always)]
fn lanes(
    phys: &[BondPhysics],
    run: &BondRun,
    first: usize,
    out: &mut [BondLoad],
    scratch: &mut Lanes,
) {
    let n = out.len();
    let Lanes { x, y } = scratch;
    for k in 0..LANES {
        let (n0, r, qi, qj, ph) = if k < n {
            let b = first + k;
            let [i, j] = run.ends[b];
            (
                run.n0[b],
                run.branch(b),
                *run.q[i as usize].quaternion(),
                *run.q[j as usize].quaternion(),
                phys[b],
            )
        } else {
            let x = Vector3::x();
            let q = nalgebra::Quaternion::identity();
            let ph = BondPhysics {
                kn: 1.0,
                ks: 1.0,
                length0: 1.0,
            };
            (x, x, q, q, ph)
        };
        let v = [
            n0.x, n0.y, n0.z, r.x, r.y, r.z, qi.w, qi.i, qi.j, qi.k, qj.w, qj.i, qj.j, qj.k, ph.kn,
            ph.ks, ph.length0,
        ];
        for (c, v) in v.into_iter().enumerate() {
            x[c][k] = v;
        }
    }
    for k in 0..LANES {
        let n0 = [x[0][k], x[1][k], x[2][k]];
        let r = [x[3][k], x[4][k], x[5][k]];
        let qi = [x[6][k], x[7][k], x[8][k], x[9][k]];
        let qj = [x[10][k], x[11][k], x[12][k], x[13][k]];
        let ph = BondPhysics {
            kn: x[14][k],
            ks: x[15][k],
            length0: x[16][k],
        };
        let mean = plain::mean_rotation(n0, qi, qj);
        let t = plain_terms(r, mean.a, &ph);
        let (t_i, t_j) = plain::torques(mean.a, t.g_a, mean.half_c, mean.half_v);
        let v = [
            t.g_r[0], t.g_r[1], t.g_r[2], t_i[0], t_i[1], t_i[2], t_j[0], t_j[1], t_j[2], t.energy,
        ];
        for (c, v) in v.into_iter().enumerate() {
            y[c][k] = v;
        }
    }
    for (k, load) in out.iter_mut().enumerate() {
        let force_i = Vector3::new(y[0][k], y[1][k], y[2][k]);
        *load = BondLoad {
            force_i,
            torque_i: Vector3::new(y[3][k], y[4][k], y[5][k]),
            torque_j: Vector3::new(y[6][k], y[7][k], y[8][k]),
            energy: Some(y[9][k]),
        };
    }
}

/// The energy, its gradient and the intermediate terms the tangent reuses,
/// computed once for `evaluate` and the explicit step's `loads`.
struct Terms {
    /// Current length L [m], unit direction n and β = n·ā.
    l: f64,
    n: Vector3<f64>,
    beta: f64,
    /// t = P_n ā, the shear measure.
    t: Vector3<f64>,
    /// Normal extension L − L0 [m].
    dl: f64,
    /// ½ ks L0² [N m].
    c: f64,
    energy: f64,
    g_r: Vector3<f64>,
    g_a: Vector3<f64>,
}

impl Terms {
    #[inline(always)]
    fn of(phys: &BondPhysics, kin: &BondKinematics) -> Self {
        let t = plain_terms(kin.r.into(), kin.a.into(), phys);
        Terms {
            l: t.l,
            n: t.n.into(),
            beta: t.beta,
            t: t.t.into(),
            dl: t.dl,
            c: t.c,
            energy: t.energy,
            g_r: t.g_r.into(),
            g_a: t.g_a.into(),
        }
    }
}

/// [`Terms`] on plain numbers: the one place the law's force is written,
/// for the bond-by-bond path and the lanes alike.
struct PlainTerms {
    l: f64,
    n: [f64; 3],
    beta: f64,
    t: [f64; 3],
    dl: f64,
    c: f64,
    energy: f64,
    g_r: [f64; 3],
    g_a: [f64; 3],
}

#[inline(always)]
fn plain_terms(r: [f64; 3], a: [f64; 3], phys: &BondPhysics) -> PlainTerms {
    let (kn, l0) = (phys.kn, phys.length0);
    let c = 0.5 * phys.ks * l0 * l0;
    let l = plain::dot(r, r).sqrt();
    // One reciprocal where r / l and β / l would divide four times.
    let inv_l = 1.0 / l;
    let n = [r[0] * inv_l, r[1] * inv_l, r[2] * inv_l];
    let beta = plain::dot(n, a);
    let t = [a[0] - beta * n[0], a[1] - beta * n[1], a[2] - beta * n[2]];
    let dl = l - l0;
    let (kd, cb) = (kn * dl, 2.0 * c * beta * inv_l);
    PlainTerms {
        l,
        n,
        beta,
        t,
        dl,
        c,
        energy: 0.5 * kn * dl * dl + c * plain::dot(t, t),
        g_r: [
            kd * n[0] - cb * t[0],
            kd * n[1] - cb * t[1],
            kd * n[2] - cb * t[2],
        ],
        g_a: [2.0 * c * t[0], 2.0 * c * t[1], 2.0 * c * t[2]],
    }
}
