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
    /// Reference centre distance δ0 [m].
    pub length0: f64,
}

/// The bond's kinematic variables z = (r, ā) (YADE's "IGeom"), with what
/// the chain rule needs to map derivatives back to the particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondKinematics {
    /// Branch vector x_j − x_i [m].
    pub r: Vector3<f64>,
    /// Reference direction n0 carried by the mean rotation of i and j.
    pub a: Vector3<f64>,
    /// Half relative rotation p = q_i q̄⁻¹ = (c, v) as a quaternion's scalar
    /// and vector parts (p = identity when both particles rotate alike).
    pub half_c: f64,
    pub half_v: Vector3<f64>,
    /// Time from the committed state to this one [s] (0 when no clock
    /// drives the test): what a rate-dependent law integrates over.
    pub dt: f64,
}

/// A law's answer for one bond, in the variables z = (r, ā).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondResponse {
    /// Stored energy [J]; None for a law that has none (dissipative).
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
/// what explicit dynamics and measurements need (no tangent, 13 numbers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondLoad {
    pub force_i: Vector3<f64>,
    pub torque_i: Vector3<f64>,
    pub force_j: Vector3<f64>,
    pub torque_j: Vector3<f64>,
    pub energy: Option<f64>,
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
        self.force_j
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
    /// Force the bond exerts on particle i [N].
    pub fn force_i(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(0).into_owned()
    }
    /// Torque the bond exerts on particle i [N m].
    pub fn torque_i(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(3).into_owned()
    }
    /// Force the bond exerts on particle j [N].
    pub fn force_j(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(6).into_owned()
    }
    /// Torque the bond exerts on particle j [N m].
    pub fn torque_j(&self) -> Vector3<f64> {
        -self.grad.fixed_rows::<3>(9).into_owned()
    }
}

/// Adds a central force along the bond to a response: `f` = ∂E/∂L [N]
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

/// Skew matrix [a]× with [a]× v = a × v.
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
    pub fn from_branch(
        n0: &Vector3<f64>,
        r: Vector3<f64>,
        q_i: &UnitQuaternion<f64>,
        q_j: &UnitQuaternion<f64>,
    ) -> Self {
        let qi = q_i.quaternion();
        // q and −q are the same rotation: take the nearer representative.
        let qj = if qi.dot(q_j.quaternion()) < 0.0 {
            -q_j.quaternion()
        } else {
            *q_j.quaternion()
        };
        let mean = UnitQuaternion::new_normalize(qi + qj);
        let half = UnitQuaternion::new_unchecked(*qi) * mean.inverse();
        BondKinematics {
            r,
            a: mean * n0,
            half_c: half.w,
            half_v: half.imag(),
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
        let (c, v) = (self.half_c, self.half_v);
        let g_r = resp.grad.fixed_rows::<3>(0).into_owned();
        let w = self.a.cross(&resp.grad.fixed_rows::<3>(3).into_owned());
        // A_iᵀ w = ½w + (v × w)/(2c)... with [v]×ᵀ = −[v]×: A_iᵀ w = ½ w + v × w/(2c).
        let vw = v.cross(&w) / (2.0 * c);
        BondLoad {
            force_i: g_r,
            torque_i: -(0.5 * w + vw),
            force_j: -g_r,
            torque_j: -(0.5 * w - vw),
            energy: resp.energy,
        }
    }

    /// Chain rule from z = (r, ā) to q = (x_i, ω_i, x_j, ω_j), where ω are
    /// incremental rotation vectors (Q ← exp([ω]×) Q). The mean rotation
    /// turns by ψ = ψ1 + ψ2 + O(ω³) with, for p = (c, v) and d = ω_i − ω_j,
    ///   ψ1 = ½(ω_i + ω_j) + d × v/(2c),
    ///   ψ2 = −(|ω_i|² − |ω_j|²) v/(8c) + (c(ω_i + ω_j) + d × v)(d·v)/(8c²)
    /// (the normalised quaternion sum expanded to second order), and ā turns as
    /// exp([ψ]×) ā = ā + ψ × ā + ½ ψ × (ψ × ā). Both second-order terms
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
