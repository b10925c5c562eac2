//! The contract every bond law meets, split as YADE splits it: geometry
//! ([`BondKinematics`]), physics ([`BondPhysics`]) and the law
//! ([`BondLaw::evaluate`]), with the responses they exchange, the chain rule
//! to the particles' degrees of freedom, the helpers laws build on
//! ([`add_normal_force`], [`scale_by_energy`]) and a law's registration
//! ([`LawEntry`]). Law files import this and `params`, never the registry.

use super::params::LawParams;
use super::star;
use crate::error::Result;
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

pub type Vector6 = SVector<f64, 6>;
pub type Matrix6 = SMatrix<f64, 6, 6>;
pub type Vector12 = SVector<f64, 12>;
pub type Matrix12 = SMatrix<f64, 12, 12>;

/// Per-bond constants derived from the materials (YADE's "IPhys").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondPhysics {
    /// Normal stiffness [N/m].
    pub kn: f64,
    /// Shear stiffness [N/m].
    pub ks: f64,
    /// Reference centre distance δ0 \[m\].
    pub length0: f64,
}

/// The bond's kinematic variables z = (r, ā) (YADE's "IGeom"), with what
/// the chain rule needs to map derivatives back to the particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondKinematics {
    /// Branch vector x_j − x_i \[m\].
    pub r: Vector3<f64>,
    /// Reference direction n0 carried by the mean rotation of i and j.
    pub a: Vector3<f64>,
    /// Half relative rotation p = q_i q̄⁻¹ = (c, v) as a quaternion's scalar
    /// and vector parts (p = identity when both particles rotate alike).
    pub half_c: f64,
    pub half_v: Vector3<f64>,
    /// Time from the committed state to this one \[s\] (0 when no clock
    /// drives the test): what a rate-dependent law integrates over.
    pub dt: f64,
}

/// A law's answer for one bond, in the variables z = (r, ā).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondResponse {
    /// Stored energy \[J\]; None for a law that has none (dissipative).
    pub energy: Option<f64>,
    /// Generalised force ∂E/∂z (for non-elastic laws: the force law itself).
    pub grad: Vector6,
    /// Jacobian of `grad` with respect to z (the energy's Hessian if elastic).
    pub hess: Matrix6,
}

/// Forces and tangent of one bond in the particles' degrees of freedom
/// q = (x_i, ω_i, x_j, ω_j), with ω the incremental rotation vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleResponse {
    /// ∂E/∂q: minus the forces and torques the bond exerts on i and j.
    pub grad: Vector12,
    /// Tangent stiffness ∂²E/∂q² in the incremental-rotation chart.
    pub hess: Matrix12,
    pub energy: Option<f64>,
}

/// The forces and torques of one bond on its two particles, and its energy:
/// what explicit dynamics and measurements need (no tangent, 10 numbers).
/// The force on j is minus the force on i, by construction (a law's force
/// is ∂E/∂r with r = x_j − x_i), so it is not stored: the explicit step
/// writes each bond's load once and reads it twice, and 88 bytes instead of
/// 112 are a fifth of that traffic.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BondLoad {
    /// Force the bond exerts on particle i \[N\].
    pub force_i: Vector3<f64>,
    /// Torque the bond exerts on particle i [N m].
    pub torque_i: Vector3<f64>,
    /// Torque the bond exerts on particle j [N m].
    pub torque_j: Vector3<f64>,
    pub energy: Option<f64>,
}

impl BondLoad {
    /// Force the bond exerts on particle j \[N\]: −force_i.
    #[inline]
    pub fn force_j(&self) -> Vector3<f64> {
        -self.force_i
    }
}

/// The geometry of a run of consecutive bonds, as the explicit step hands
/// it to [`BondLaw::loads_batch`]: per bond of the run its two ends, its
/// reference branch vector and unit direction; the particles' displacements
/// and rotations; the periodic box's displacement gradient (None for a
/// finite specimen); and the clock of rate-dependent laws. A law gathers
/// what it needs itself, so that a lane kernel reads the particles straight
/// into its lanes.
pub struct BondRun<'a> {
    pub ends: &'a [[u32; 2]],
    pub r0: &'a [Vector3<f64>],
    pub n0: &'a [Vector3<f64>],
    pub u: &'a [Vector3<f64>],
    pub q: &'a [UnitQuaternion<f64>],
    pub box_gradient: Option<&'a Matrix3<f64>>,
    pub dt: f64,
}

impl BondRun<'_> {
    /// The current branch vector x_j − x_i of bond `k` of the run.
    #[inline(always)]
    pub fn branch(&self, k: usize) -> Vector3<f64> {
        let [i, j] = self.ends[k];
        branch_vector(
            &self.r0[k],
            self.box_gradient,
            &self.u[i as usize],
            &self.u[j as usize],
        )
    }

    /// The kinematics of bond `k` of the run.
    #[inline]
    pub fn kinematics(&self, k: usize) -> BondKinematics {
        let [i, j] = self.ends[k];
        BondKinematics {
            dt: self.dt,
            ..BondKinematics::from_branch(
                &self.n0[k],
                self.branch(k),
                &self.q[i as usize],
                &self.q[j as usize],
            )
        }
    }
}

/// The branch vector x_j − x_i = (I + H) r0 + u_j − u_i of a bond with
/// reference branch `r0` (H the periodic box's displacement gradient, None
/// for a finite specimen), in one order for every solver.
#[inline(always)]
pub fn branch_vector(
    r0: &Vector3<f64>,
    box_gradient: Option<&Matrix3<f64>>,
    u_i: &Vector3<f64>,
    u_j: &Vector3<f64>,
) -> Vector3<f64> {
    match box_gradient {
        Some(h) => r0 + h * r0 + u_j - u_i,
        None => r0 + u_j - u_i,
    }
}

/// Access to a bond's forces, shared by [`BondLoad`] and [`ParticleResponse`].
pub trait BondForces: Sync {
    fn force_i(&self) -> Vector3<f64>;
    fn torque_i(&self) -> Vector3<f64>;
    fn force_j(&self) -> Vector3<f64>;
    fn torque_j(&self) -> Vector3<f64>;
    fn energy(&self) -> Option<f64>;
}

impl BondForces for BondLoad {
    fn force_i(&self) -> Vector3<f64> {
        self.force_i
    }
    fn torque_i(&self) -> Vector3<f64> {
        self.torque_i
    }
    fn force_j(&self) -> Vector3<f64> {
        BondLoad::force_j(self)
    }
    fn torque_j(&self) -> Vector3<f64> {
        self.torque_j
    }
    fn energy(&self) -> Option<f64> {
        self.energy
    }
}

impl BondForces for ParticleResponse {
    fn force_i(&self) -> Vector3<f64> {
        ParticleResponse::force_i(self)
    }
    fn torque_i(&self) -> Vector3<f64> {
        ParticleResponse::torque_i(self)
    }
    fn force_j(&self) -> Vector3<f64> {
        ParticleResponse::force_j(self)
    }
    fn torque_j(&self) -> Vector3<f64> {
        ParticleResponse::torque_j(self)
    }
    fn energy(&self) -> Option<f64> {
        self.energy
    }
}

impl ParticleResponse {
    /// Force the bond exerts on particle i \[N\].
    pub fn force_i(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(0).into_owned()
    }
    /// Torque the bond exerts on particle i [N m].
    pub fn torque_i(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(3).into_owned()
    }
    /// Force the bond exerts on particle j \[N\].
    pub fn force_j(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(6).into_owned()
    }
    /// Torque the bond exerts on particle j [N m].
    pub fn torque_j(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(9).into_owned()
    }
}

/// Adds a central force along the bond to a response: `f` = ∂E/∂L \[N\]
/// (tension positive) and `df` = ∂f/∂L [N/m]. The laws that change only the
/// normal spring of `linear_contact` are this plus their own f(δ, history).
pub fn add_normal_force(
    resp: &mut BondResponse,
    kin: &BondKinematics,
    f: f64,
    df: f64,
    with_tangent: bool,
) {
    let l = kin.r.norm();
    let n = kin.r / l;
    for a in 0..3 {
        resp.grad[a] += f * n[a];
    }
    if with_tangent {
        let nn = n * n.transpose();
        let h = df * nn + (f / l) * (Matrix3::identity() - nn);
        for a in 0..3 {
            for b in 0..3 {
                resp.hess[(a, b)] += h[(a, b)];
            }
        }
    }
}

/// A response g(W) of the bond energy W of `base` (for laws that soften or
/// scale the whole bond, normal and shear alike): energy `energy`, force
/// g1 ∇W, tangent g1 H + g2 ∇W ∇Wᵀ. With g2 = ∂g1/∂W the law is
/// hyperelastic; damage laws pass the g2 of their own rule.
pub fn scale_by_energy(
    base: &BondResponse,
    energy: Option<f64>,
    g1: f64,
    g2: f64,
    with_tangent: bool,
) -> BondResponse {
    let mut r = *base;
    r.energy = energy;
    r.grad = g1 * base.grad;
    if with_tangent {
        r.hess = g1 * base.hess + g2 * base.grad * base.grad.transpose();
    }
    r
}

/// The kinematics and the first order of the chain rule on plain numbers
/// (`[f64; 3]`, quaternions as `[w, x, y, z]`), without branches or
/// library types: what [`BondKinematics::from_branch`] and
/// [`BondKinematics::loads_from_gradient`] compute, written so that a law's
/// lane loop (the linear contact bond's) vectorises across bonds and gives
/// the same bits as the bond-by-bond path, which calls the same code.
pub mod plain {
    #[inline(always)]
    pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[inline(always)]
    pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    /// The bond's carried reference direction ā and half relative rotation
    /// (c, v).
    pub struct Mean {
        pub a: [f64; 3],
        pub half_c: f64,
        pub half_v: [f64; 3],
    }

    /// With unit q_i, q_j and p = q_i q̄_j (q_j's sign chosen so that p's
    /// scalar q_i·q_j ≥ 0, the nearer of q and −q), the mean rotation is
    /// m/|m| with m = q_i + q_j, |m|² = 2(1 + p_w), and the half relative
    /// rotation q_i m̄/|m| = (1 + p_w, p_v)/|m|: one square root and two
    /// reciprocals, where normalising m, inverting it and taking the
    /// product would take eight divisions (the explicit step's dominant
    /// cost). ā = n0 + (2/|m|²)(m_w m_v × n0 + m_v × (m_v × n0)).
    #[inline(always)]
    pub fn mean_rotation(n0: [f64; 3], qi: [f64; 4], qj: [f64; 4]) -> Mean {
        let d = qi[0] * qj[0] + qi[1] * qj[1] + qi[2] * qj[2] + qi[3] * qj[3];
        // ±1: a multiplication, not a branch, so that lanes vectorise.
        let s = if d < 0.0 { -1.0 } else { 1.0 };
        let qj = [s * qj[0], s * qj[1], s * qj[2], s * qj[3]];
        let (vi, vj) = ([qi[1], qi[2], qi[3]], [qj[1], qj[2], qj[3]]);
        // p = q_i q̄_j: p_w = q_i·q_j, p_v = w_j v_i − w_i v_j − v_i × v_j.
        let p_w = s * d;
        let x = cross(vi, vj);
        let p_v = [
            qj[0] * vi[0] - qi[0] * vj[0] - x[0],
            qj[0] * vi[1] - qi[0] * vj[1] - x[1],
            qj[0] * vi[2] - qi[0] * vj[2] - x[2],
        ];
        let m_w = qi[0] + qj[0];
        let m_v = [vi[0] + vj[0], vi[1] + vj[1], vi[2] + vj[2]];
        let one_plus = 1.0 + p_w;
        let k = 1.0 / one_plus;
        let t = cross(m_v, n0);
        let u = cross(m_v, t);
        let inv_norm = 1.0 / (2.0 * one_plus).sqrt();
        Mean {
            a: [
                n0[0] + k * (m_w * t[0] + u[0]),
                n0[1] + k * (m_w * t[1] + u[1]),
                n0[2] + k * (m_w * t[2] + u[2]),
            ],
            half_c: one_plus * inv_norm,
            half_v: [p_v[0] * inv_norm, p_v[1] * inv_norm, p_v[2] * inv_norm],
        }
    }

    /// The torques on i and j of the generalised force ∂E/∂ā = `g_a`:
    /// with w = ā × g_a, A_iᵀ w = ½ w + v × w/(2c) and A_jᵀ w = ½ w − v ×
    /// w/(2c) (\[v\]×ᵀ = −\[v\]×), each torque minus that.
    #[inline(always)]
    pub fn torques(a: [f64; 3], g_a: [f64; 3], c: f64, v: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let w = cross(a, g_a);
        let vw = cross(v, w);
        let h = 0.5 / c;
        let (vw, w) = (
            [vw[0] * h, vw[1] * h, vw[2] * h],
            [0.5 * w[0], 0.5 * w[1], 0.5 * w[2]],
        );
        (
            [-(w[0] + vw[0]), -(w[1] + vw[1]), -(w[2] + vw[2])],
            [-(w[0] - vw[0]), -(w[1] - vw[1]), -(w[2] - vw[2])],
        )
    }
}

/// Skew matrix \[a\]× with \[a\]× v = a × v.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

impl BondKinematics {
    /// Geometry of a bond with reference branch vector `r0` between
    /// particles at `x_i`, `x_j` with rotations `q_i`, `q_j` from the reference.
    pub fn new(
        r0: &Vector3<f64>,
        x_i: &Vector3<f64>,
        x_j: &Vector3<f64>,
        q_i: &UnitQuaternion<f64>,
        q_j: &UnitQuaternion<f64>,
    ) -> Self {
        Self::from_branch(&r0.normalize(), x_j - x_i, q_i, q_j)
    }

    /// As [`BondKinematics::new`], from the current branch vector.
    /// `n0` is the unit reference direction r0/|r0|.
    #[inline]
    pub fn from_branch(
        n0: &Vector3<f64>,
        r: Vector3<f64>,
        q_i: &UnitQuaternion<f64>,
        q_j: &UnitQuaternion<f64>,
    ) -> Self {
        let q = |q: &UnitQuaternion<f64>| [q.w, q.i, q.j, q.k];
        let mean = plain::mean_rotation([n0.x, n0.y, n0.z], q(q_i), q(q_j));
        BondKinematics {
            r,
            a: mean.a.into(),
            half_c: mean.half_c,
            half_v: mean.half_v.into(),
            dt: 0.0,
        }
    }

    /// The undeformed state of a bond.
    pub fn reference(r0: &Vector3<f64>) -> Self {
        BondKinematics {
            r: *r0,
            a: r0.normalize(),
            half_c: 1.0,
            half_v: Vector3::zeros(),
            dt: 0.0,
        }
    }

    /// Forces and torques on the two particles from a law's response (the
    /// first-order part of [`BondKinematics::to_particles`]).
    pub fn loads(&self, resp: &BondResponse) -> BondLoad {
        self.loads_from_gradient(
            resp.energy,
            resp.grad.fixed_rows::<3>(0).into_owned(),
            resp.grad.fixed_rows::<3>(3).into_owned(),
        )
    }

    /// As [`BondKinematics::loads`], from the energy and the two halves of
    /// the generalised force ∂E/∂r and ∂E/∂ā: what a law's closed-form
    /// [`BondLaw::loads`] hands over without building a response.
    #[inline]
    pub fn loads_from_gradient(
        &self,
        energy: Option<f64>,
        g_r: Vector3<f64>,
        g_a: Vector3<f64>,
    ) -> BondLoad {
        let (torque_i, torque_j) =
            plain::torques(self.a.into(), g_a.into(), self.half_c, self.half_v.into());
        BondLoad {
            force_i: g_r,
            torque_i: torque_i.into(),
            torque_j: torque_j.into(),
            energy,
        }
    }

    /// Chain rule from z = (r, ā) to q = (x_i, ω_i, x_j, ω_j), where ω are
    /// incremental rotation vectors (Q ← exp(\[ω\]×) Q). The mean rotation
    /// turns by ψ = ψ1 + ψ2 + O(ω³) with, for p = (c, v) and d = ω_i − ω_j,
    ///   ψ1 = ½(ω_i + ω_j) + d × v/(2c),
    ///   ψ2 = −(|ω_i|² − |ω_j|²) v/(8c) + (c(ω_i + ω_j) + d × v)(d·v)/(8c²)
    /// (the normalised quaternion sum expanded to second order), and ā turns as
    /// exp(\[ψ\]×) ā = ā + ψ × ā + ½ ψ × (ψ × ā). Both second-order terms
    /// enter the tangent, which is therefore the exact Hessian of
    /// E(x, exp(ω)Q) at ω = 0.
    pub fn to_particles(&self, resp: &BondResponse, with_tangent: bool) -> ParticleResponse {
        let id: Matrix3<f64> = Matrix3::identity();
        let (c, v) = (self.half_c, self.half_v);
        let vx = skew(&v);
        // dψ = A_i ω_i + A_j ω_j to first order.
        let a_i = 0.5 * id - vx / (2.0 * c);
        let a_j = 0.5 * id + vx / (2.0 * c);
        let ax = skew(&self.a);
        let g_r = resp.grad.fixed_rows::<3>(0).into_owned();
        let g_a = resp.grad.fixed_rows::<3>(3).into_owned();
        // ∂E/∂ψ: dā = ψ × ā = −[ā]× ψ.
        let w = self.a.cross(&g_a);
        let mut grad = Vector12::zeros();
        grad.fixed_rows_mut::<3>(0).copy_from(&(-g_r));
        grad.fixed_rows_mut::<3>(3)
            .copy_from(&(a_i.transpose() * w));
        grad.fixed_rows_mut::<3>(6).copy_from(&g_r);
        grad.fixed_rows_mut::<3>(9)
            .copy_from(&(a_j.transpose() * w));
        if !with_tangent {
            return ParticleResponse {
                grad,
                hess: Matrix12::zeros(),
                energy: resp.energy,
            };
        }
        let h_rr = resp.hess.fixed_view::<3, 3>(0, 0).into_owned();
        let h_ra = resp.hess.fixed_view::<3, 3>(0, 3).into_owned();
        let h_aa = resp.hess.fixed_view::<3, 3>(3, 3).into_owned();
        let ja = [-ax * a_i, -ax * a_j];
        let amap = [a_i, a_j];
        // Curvature of ā(ψ) (½ ψ × (ψ × ā)), in ψ.
        let curv =
            0.5 * (g_a * self.a.transpose() + self.a * g_a.transpose()) - g_a.dot(&self.a) * id;
        let mut hess = Matrix12::zeros();
        let mut put = |r0: usize, c0: usize, m: Matrix3<f64>| {
            hess.fixed_view_mut::<3, 3>(r0, c0).copy_from(&m);
        };
        put(0, 0, h_rr);
        put(6, 6, h_rr);
        put(0, 6, -h_rr);
        put(6, 0, -h_rr);
        for (k, off) in [(0usize, 3usize), (1, 9)] {
            let x_w = h_ra * ja[k];
            put(6, off, x_w);
            put(off, 6, x_w.transpose());
            put(0, off, -x_w);
            put(off, 0, -x_w.transpose());
        }
        // ψ2 terms: w·ψ2 = −(w·v)(|ω_i|² − |ω_j|²)/(8c)
        //                + (α·ω)(β·ω), β = (v, −v),
        //   α = (c w/2 + (v × w)/2, c w/2 − (v × w)/2)/(4c²).
        let vw = v.cross(&w);
        let alpha = [
            (0.5 * c * w + 0.5 * vw) / (4.0 * c * c),
            (0.5 * c * w - 0.5 * vw) / (4.0 * c * c),
        ];
        let beta = [v, -v];
        let quad = -(w.dot(&v)) / (4.0 * c);
        for (k, ok) in [(0usize, 3usize), (1, 9)] {
            for (l, ol) in [(0usize, 3usize), (1, 9)] {
                let mut m = ja[k].transpose() * h_aa * ja[l] + amap[k].transpose() * curv * amap[l];
                m += alpha[k] * beta[l].transpose() + beta[k] * alpha[l].transpose();
                if k == l {
                    m += if k == 0 { quad } else { -quad } * id;
                }
                put(ok, ol, m);
            }
        }
        ParticleResponse {
            grad,
            hess,
            energy: resp.energy,
        }
    }
}

/// A bond model of an established code that reproduces a law exactly: what
/// a law declares, what the validation suite and the crosscheck run (the
/// `peers` module owns how each is found, installed and written).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PeerModel {
    /// LAMMPS `bond_style bpm/rotational` (BPM package): normal and
    /// contact-point shear springs, no moment stiffness.
    LammpsBpmRotational,
    /// LAMMPS `bond_style harmonic` (any LAMMPS): central bonds, ks = 0.
    LammpsHarmonic,
    /// LAMMPS `bond_style bpm/spring volume/factor yes`: central bonds plus
    /// the multibody volume term.
    LammpsBpmSpringVolume,
    /// YADE `CohFrictMat` with `Law2_ScGeom6D_CohFrictPhys_CohesionMoment`.
    YadeCohFrictMat,
}

impl PeerModel {
    /// Every model, in the order reports list them.
    pub const ALL: [PeerModel; 4] = [
        PeerModel::LammpsBpmRotational,
        PeerModel::LammpsHarmonic,
        PeerModel::LammpsBpmSpringVolume,
        PeerModel::YadeCohFrictMat,
    ];

    /// Its identifier in check names and JSON (snake case).
    pub fn id(self) -> &'static str {
        match self {
            PeerModel::LammpsBpmRotational => "lammps_bpm_rotational",
            PeerModel::LammpsHarmonic => "lammps_harmonic",
            PeerModel::LammpsBpmSpringVolume => "lammps_bpm_spring_volume",
            PeerModel::YadeCohFrictMat => "yade_cohfrictmat",
        }
    }

    /// The models `law` declares, in [`PeerModel::ALL`]'s order.
    pub fn of(law: &dyn BondLaw) -> Vec<PeerModel> {
        let eq = law.peer_equivalents();
        PeerModel::ALL
            .into_iter()
            .filter(|m| eq.contains(m))
            .collect()
    }

    /// How reports name its periodic-cell run.
    pub fn periodic_label(self) -> &'static str {
        match self {
            PeerModel::LammpsBpmRotational => "LAMMPS bpm/rotational (periodic)",
            PeerModel::LammpsHarmonic => "LAMMPS harmonic (periodic, central)",
            PeerModel::LammpsBpmSpringVolume => "LAMMPS bpm/spring volume/factor (periodic)",
            PeerModel::YadeCohFrictMat => "YADE CohFrictMat (periodic)",
        }
    }

    /// How reports name it.
    pub fn label(self) -> &'static str {
        match self {
            PeerModel::LammpsBpmRotational => "LAMMPS bpm/rotational",
            PeerModel::LammpsHarmonic => "LAMMPS harmonic (central)",
            PeerModel::LammpsBpmSpringVolume => "LAMMPS bpm/spring volume/factor",
            PeerModel::YadeCohFrictMat => "YADE CohFrictMat",
        }
    }
}

/// A bond law: forces and tangent of one bond from its kinematics.
///
/// Use for: any pairwise bond between two spheres with six degrees of
/// freedom each, transmitting force but no moment of its own (contact
/// bonds). Technical note: laws see only z = (r, ā), so a law is objective
/// if its energy is invariant under a common rotation of r and ā.
pub trait BondLaw: Send + Sync + std::fmt::Debug {
    /// Registered name.
    fn name(&self) -> &str;

    /// Per-bond constants for spheres of (grown) radius `radius` and a bond
    /// of reference length `length0`.
    fn physics(&self, radius: f64, length0: f64) -> BondPhysics;

    /// Whether the law derives from an energy (hyperelastic, no dissipation).
    fn is_elastic(&self) -> bool {
        true
    }

    /// Number of history variables stored per bond (0 for elastic laws).
    fn state_len(&self) -> usize {
        0
    }

    /// Energy, generalised force and (if `with_tangent`; else it may be
    /// left zero) its Jacobian for one bond.
    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse;

    /// Forces, torques and energy only: what each explicit step needs. The
    /// default goes through [`BondLaw::evaluate`] without a tangent; a law
    /// whose force has a short closed form overrides it so that the step
    /// neither builds nor copies the 6 × 6 Jacobian (the validation suite
    /// checks that both paths give the same forces).
    fn loads(&self, phys: &BondPhysics, kin: &BondKinematics, state: &[f64]) -> BondLoad {
        kin.loads(&self.evaluate(phys, kin, state, false))
    }

    /// [`BondLaw::loads`] of a run of consecutive bonds (`state` holds
    /// their histories, `state_len()` each): one virtual call per run
    /// instead of per bond, so that a law's loop is inlined and can run
    /// across bonds (the linear contact bond's runs in SIMD lanes). Laws
    /// override `loads`, rarely this; an override must give the same bits
    /// as `loads` bond by bond (tests/dynamics.rs checks the linear bond's).
    fn loads_batch(
        &self,
        phys: &[BondPhysics],
        run: &BondRun,
        state: &[f64],
        out: &mut [BondLoad],
    ) {
        let m = self.state_len();
        for (k, load) in out.iter_mut().enumerate() {
            *load = self.loads(&phys[k], &run.kinematics(k), &state[k * m..(k + 1) * m]);
        }
    }

    /// Updates the history variables once a load step has converged.
    fn commit(&self, _phys: &BondPhysics, _kin: &BondKinematics, _state: &mut [f64]) {}

    /// Normal and shear stiffness of the bond at the reference state, for
    /// the small-strain lattice theory and the patch test.
    fn small_strain_stiffness(&self, phys: &BondPhysics) -> (f64, f64) {
        (phys.kn, phys.ks)
    }

    /// Bond models of established codes that reproduce the law exactly,
    /// which the validation suite and the crosscheck run (none by default).
    fn peer_equivalents(&self) -> Vec<PeerModel> {
        Vec::new()
    }

    /// A multibody term on the particles' stars (volumetric laws), which
    /// the solvers add to the bonds' forces and tangent; None for a law
    /// whose bonds are independent.
    fn star_term(&self) -> Option<&dyn star::StarTerm> {
        None
    }

    /// The bond's response in particle degrees of freedom (the tangent is
    /// left zero unless `with_tangent`).
    fn particle_response(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        state: &[f64],
        with_tangent: bool,
    ) -> ParticleResponse {
        kin.to_particles(&self.evaluate(phys, kin, state, with_tangent), with_tangent)
    }
}

/// One registered law: its name, a one-line summary, its own parameters
/// and its constructor.
pub struct LawEntry {
    pub name: &'static str,
    pub summary: &'static str,
    /// The law's `[law.parameters]`; any other name is refused by
    /// `registry::build` before `build` is called.
    pub parameters: &'static [ParamSpec],
    pub build: fn(&LawParams) -> Result<Box<dyn BondLaw>>,
}

impl LawEntry {
    /// Table 1's shared fields with every parameter at its working value:
    /// the law with its effect plainly on, where the validation suite runs
    /// it (at its defaults most extensions are the linear bond).
    pub fn working_params(&self) -> LawParams {
        LawParams {
            name: self.name.to_string(),
            parameters: self
                .parameters
                .iter()
                .map(|p| (p.name.to_string(), p.working))
                .collect(),
            ..LawParams::default()
        }
    }
}

/// One law-specific parameter, as its law's registry entry declares it.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    pub name: &'static str,
    /// SI unit ("" for a ratio).
    pub unit: &'static str,
    /// The value when the file does not set it; for the extensions the
    /// neutral one (the law is then the linear contact bond).
    pub default: f64,
    /// Which values the law accepts (`inf` only where it has a meaning).
    pub valid: fn(f64) -> bool,
    /// `valid` in words, for the error message.
    pub allowed: &'static str,
    /// A value with the law's effect plainly on: the validation suite's
    /// working run and the docs' examples use it.
    pub working: f64,
    /// What the parameter does, one line.
    pub meaning: &'static str,
}
