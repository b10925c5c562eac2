//! Explicit dynamics: the path PFC, LAMMPS and YADE take. Velocity Verlet
//! for translations and rotations (spheres: isotropic inertia, so the
//! spatial angular velocity is integrated directly and the orientation
//! updated by the exact exponential of ω dt, re-normalised), bond forces from
//! the same `BondLaw` as the static solver, and PFC's damping.

pub use super::dynamics_options::{DampingKind, DynamicsOptions};
pub use super::stability::{dashpot_bound, default_time_step, gershgorin_bound};
use super::team::{self, Pass, Shared};
use super::{State, System};
use crate::error::{Error, Result};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// FIRE's constants (Bitzek et al. 2006, Table 1): steps of positive power
/// before the step may grow, step growth and cut, α at a restart and its
/// decay. The step never exceeds the damped-free safe step (our dt is
/// already the stability limit × safety factor, where FIRE's dt_max is).
const FIRE_N_MIN: usize = 5;
const FIRE_F_INC: f64 = 1.1;
const FIRE_F_DEC: f64 = 0.5;
const FIRE_ALPHA_START: f64 = 0.1;
const FIRE_F_ALPHA: f64 = 0.99;

/// Sums the particle pass collects per chunk: Σ unbalanced load, the
/// particles counted, Σ |bond force|, FIRE's power and four squared norms.
const SUMS: usize = 8;

/// FIRE's velocity mixing, decided at the end of a step and applied at the
/// start of the next: v ← keep v + along_force F (and ω with the torque).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mix {
    keep: f64,
    along_force: f64,
    along_torque: f64,
}

impl Mix {
    const NONE: Mix = Mix {
        keep: 1.0,
        along_force: 0.0,
        along_torque: 0.0,
    };
}

/// Wall time spent in each phase of the explicit steps so far \[s\]: where
/// the time goes (`bench --dynamics-steps` prints it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// First half kick, drift and rotation update (per particle).
    pub integrate_s: f64,
    /// The bond loop: kinematics and law of every bond (with the dashpots),
    /// and the star term where the law has one.
    pub bonds_s: f64,
    /// Gather of each particle's bonds, the ratio's sums, second half kick
    /// and FIRE's sums.
    pub particles_s: f64,
}

/// The damping a half kick applies to a force, resolved once per pass.
#[derive(Debug, Clone, Copy)]
enum Damping {
    /// PFC's local damping with its α.
    Local(f64),
    /// Viscous damping: the rate 2 ζ ω_max [1/s].
    Viscous(f64),
    /// Nothing at the particles (none, FIRE, or dashpots in the bonds).
    Free,
}

impl Damping {
    fn of(options: &DynamicsOptions, lambda_max: f64) -> Self {
        match options.damping {
            DampingKind::Local => Damping::Local(options.local_damping),
            DampingKind::Viscous => {
                Damping::Viscous(2.0 * options.viscous_damping * lambda_max.sqrt())
            }
            DampingKind::Bond | DampingKind::None | DampingKind::Fire | DampingKind::Auto => {
                Damping::Free
            }
        }
    }

    /// The damped force on a degree of freedom of mass `m` moving at `v`.
    #[inline]
    fn apply(&self, f: &Vector3<f64>, v: &Vector3<f64>, m: f64) -> Vector3<f64> {
        match *self {
            Damping::Local(a) => Vector3::from_fn(|k, _| {
                f[k] - a * f[k].abs() * v[k].signum() * (v[k] != 0.0) as i32 as f64
            }),
            Damping::Viscous(rate) => f - rate * m * v,
            Damping::Free => *f,
        }
    }
}

/// The rotation `q` turned by the rotation vector φ (in the fixed frame):
/// exp(φ/2) q, renormalised. A step turns a particle by far less than 1e-2
/// rad, where the series of cos(θ/2) and sin(θ/2)/θ to θ⁴ is exact to
/// rounding (the next terms, θ⁶/46080 and θ⁶/322560, are below 2⁻⁵³) and
/// needs no square root or sine; larger turns take the sine and cosine.
/// The product is written out on plain numbers and the renormalisation of
/// a quaternion that is unit to rounding is one Newton step of 1/√s from
/// 1, 1.5 − s/2 (exact to (3/8)(s − 1)², far below rounding): no square
/// root, no division; anything further from unit takes the exact quotient.
#[inline(always)]
fn turned(q: &UnitQuaternion<f64>, phi: &Vector3<f64>) -> UnitQuaternion<f64> {
    let theta2 = phi.norm_squared();
    let (c, s_over_theta) = if theta2 < 1e-4 {
        let x2 = 0.25 * theta2;
        (
            1.0 - 0.5 * x2 + x2 * x2 * (1.0 / 24.0),
            0.5 * (1.0 - x2 * (1.0 / 6.0) + x2 * x2 * (1.0 / 120.0)),
        )
    } else {
        let theta = theta2.sqrt();
        let (sin, cos) = (0.5 * theta).sin_cos();
        (cos, sin / theta)
    };
    let (rx, ry, rz) = (
        phi.x * s_over_theta,
        phi.y * s_over_theta,
        phi.z * s_over_theta,
    );
    let (qw, qx, qy, qz) = (q.w, q.i, q.j, q.k);
    let w = c * qw - (rx * qx + ry * qy + rz * qz);
    let x = c * qx + rx * qw + (ry * qz - rz * qy);
    let y = c * qy + ry * qw + (rz * qx - rx * qz);
    let z = c * qz + rz * qw + (rx * qy - ry * qx);
    let s = w * w + x * x + y * y + z * z;
    let k = if (s - 1.0).abs() < 1e-8 {
        1.5 - 0.5 * s
    } else {
        1.0 / s.sqrt()
    };
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(k * w, k * x, k * y, k * z))
}

/// Half a kick of one particle: v += h F/m and ω += h T/I on the free
/// degrees of freedom (damped); fixed translations take their prescribed
/// velocity and fixed rotations stay at rest.
#[inline]
fn half_kick(
    v: &mut Vector3<f64>,
    w: &mut Vector3<f64>,
    (f, t): (&Vector3<f64>, &Vector3<f64>),
    fixed: &[bool],
    prescribed: &Vector3<f64>,
    kick: &Kick,
) {
    let fd = kick.damping.apply(f, v, kick.mass);
    let td = kick.damping.apply(t, w, kick.inertia);
    for a in 0..3 {
        if fixed[a] {
            v[a] = prescribed[a];
        } else {
            v[a] += kick.h_over_mass * fd[a];
        }
        if fixed[3 + a] {
            w[a] = 0.0;
        } else {
            w[a] += kick.h_over_inertia * td[a];
        }
    }
}

/// What a half kick needs, resolved once per pass: the damping, the masses
/// and h/m, h/I for the half step h (products where a division per degree
/// of freedom would cost more than the kick).
struct Kick {
    damping: Damping,
    mass: f64,
    inertia: f64,
    h_over_mass: f64,
    h_over_inertia: f64,
}

impl Kick {
    fn new(explicit: &Explicit, h: f64) -> Self {
        Kick {
            damping: Damping::of(&explicit.options, explicit.lambda_max),
            mass: explicit.mass,
            inertia: explicit.inertia,
            h_over_mass: h / explicit.mass,
            h_over_inertia: h / explicit.inertia,
        }
    }
}

/// FIRE's running state.
#[derive(Debug, Clone, Copy)]
struct FireState {
    alpha: f64,
    positive_steps: usize,
    dt_max: f64,
}

/// Masses, inertias and velocities of an explicit run.
pub struct Explicit {
    options: DynamicsOptions,
    pub mass: f64,
    pub inertia: f64,
    pub dt: f64,
    pub dt_critical: f64,
    fixed: Vec<bool>,
    pub v: Vec<Vector3<f64>>,
    pub w: Vec<Vector3<f64>>,
    /// Prescribed velocity of fixed translational DOFs (per particle).
    pub prescribed_v: Vec<Vector3<f64>>,
    pub steps: usize,
    loads: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Each bond's loads of the last step (kept: the step allocates nothing).
    bond_loads: Vec<crate::law::BondLoad>,
    /// Chunk sums of the particle pass.
    sums: Vec<[f64; SUMS]>,
    /// FIRE's mixing for the next step (`Mix::NONE` otherwise).
    fire_mix: Mix,
    /// Where the steps' time went.
    pub phases: PhaseTimes,
    /// Steps, ratio and time of the last progress report.
    last_report: Option<(usize, f64, Instant)>,
    /// The step a load step's loading started at, and when.
    loading_started: Option<(usize, Instant)>,
    pub ratio: f64,
    /// The ratio round-off alone leaves (`System::round_off_ratio`).
    round_off: f64,
    /// Largest eigenvalue bound of M⁻¹K (Gershgorin) [1/s²].
    lambda_max: f64,
    fire: FireState,
}

impl Explicit {
    /// Sets up masses and the time step; refuses a user time step above the
    /// critical one.
    pub fn new(system: &System, fixed: Vec<bool>, options: &DynamicsOptions) -> Result<Self> {
        options.validate()?;
        let mut resolved = options.clone();
        if resolved.damping == DampingKind::Auto {
            resolved.damping = if system.law.state_len() > 0 {
                DampingKind::Local
            } else {
                DampingKind::Fire
            };
        }
        let options = &resolved;
        let n = system.specimen.len();
        let mass = system.specimen.particle_mass() * options.density_scaling;
        let r = system.specimen.radius();
        let inertia = 0.4 * mass * r * r;
        let lambda_max = gershgorin_bound(system, mass, inertia);
        // Velocity-proportional damping C lowers the stability limit of the
        // explicit scheme: for a mode of frequency ω and damping rate
        // γ = c/m, dt < (√(4ω² + γ²) − γ)/ω² (= (2/ω)(√(1 + ζ²) − ζ),
        // ζ = γ/2ω), decreasing in both, so the bounds ω²_max (Gershgorin
        // of M⁻¹K) and γ_max (Gershgorin of M⁻¹C) give a safe step. Bond
        // dashpots act on rotations too, where the inertia is 0.4 m R², so
        // their γ_max is far above 2ζω of the translations alone.
        let gamma_max = match options.damping {
            DampingKind::Viscous => 2.0 * options.viscous_damping * lambda_max.sqrt(),
            DampingKind::Bond => dashpot_bound(system, mass, inertia, options.bond_damping),
            DampingKind::Local | DampingKind::None | DampingKind::Fire | DampingKind::Auto => 0.0,
        };
        if options.damping == DampingKind::Fire && system.law.state_len() > 0 {
            return Err(Error::invalid(
                "solver.dynamics.damping",
                "fire",
                &format!(
                    "local, viscous, bond or none for law `{}`, which keeps a history: FIRE is a minimiser, and the path it takes is not a load path",
                    system.law.name()
                ),
            ));
        }
        let dt_critical = if gamma_max > 0.0 {
            ((4.0 * lambda_max + gamma_max * gamma_max).sqrt() - gamma_max) / lambda_max
        } else {
            // The undamped limit 2/ω, the closed form's γ → 0 limit.
            2.0 / lambda_max.sqrt()
        };
        if !(dt_critical.is_finite() && dt_critical > 0.0) {
            return Err(Error::UnstableLattice(format!(
                "the explicit time step cannot be bounded: largest eigenvalue bound of M^-1 K = {lambda_max:e} 1/s^2 (a bond law with no stiffness, or a non-finite one)"
            )));
        }
        let dt = if options.time_step_s > 0.0 {
            if options.time_step_s > dt_critical {
                return Err(Error::invalid(
                    "solver.dynamics.time_step_s",
                    options.time_step_s,
                    &format!("<= the critical time step {dt_critical:.4e} s"),
                ));
            }
            options.time_step_s
        } else {
            options.safety_factor * dt_critical
        };
        Ok(Explicit {
            options: options.clone(),
            mass,
            inertia,
            dt,
            dt_critical,
            fixed,
            v: vec![Vector3::zeros(); n],
            w: vec![Vector3::zeros(); n],
            prescribed_v: vec![Vector3::zeros(); n],
            steps: 0,
            loads: Vec::new(),
            bond_loads: Vec::new(),
            sums: Vec::new(),
            fire_mix: Mix::NONE,
            phases: PhaseTimes::default(),
            last_report: None,
            loading_started: None,
            ratio: f64::INFINITY,
            round_off: 0.0,
            lambda_max,
            fire: FireState {
                alpha: FIRE_ALPHA_START,
                positive_steps: 0,
                dt_max: dt,
            },
        })
    }

    /// Forces the time step (tests of the stability limit).
    pub fn set_time_step_unchecked(&mut self, dt: f64) {
        self.dt = dt;
    }

    /// The force loop outside a step (before the first one and when a
    /// relaxation starts): loads and ratio, no kick.
    fn refresh_loads(&mut self, system: &System, state: &mut State) {
        self.passes(system, state, None);
    }

    /// FIRE's decision after a step's second half kick, from the power
    /// and the squared norms (velocities, forces) of translations and
    /// rotations: positive power turns the velocities towards the forces,
    /// v ← (1 − α) v + α |v| F/|F|, and after N_min such steps lets the
    /// step grow and α decay; else the free velocities stop, α restarts and
    /// the step is halved. The mixing itself is applied at the start of
    /// the next step, whose first half kick is the only reader of v (so it
    /// costs no pass of its own).
    fn fire_decide(&mut self, power: f64, (v2, f2): (f64, f64), (w2, t2): (f64, f64)) {
        let s = &mut self.fire;
        self.fire_mix = if power > 0.0 {
            let alpha = s.alpha;
            let c = |x2: f64, g2: f64| {
                if g2 > 0.0 {
                    alpha * (x2 / g2).sqrt()
                } else {
                    0.0
                }
            };
            s.positive_steps += 1;
            if s.positive_steps > FIRE_N_MIN {
                self.dt = (self.dt * FIRE_F_INC).min(s.dt_max);
                s.alpha *= FIRE_F_ALPHA;
            }
            Mix {
                keep: 1.0 - alpha,
                along_force: c(v2, f2),
                along_torque: c(w2, t2),
            }
        } else {
            self.dt *= FIRE_F_DEC;
            s.alpha = FIRE_ALPHA_START;
            s.positive_steps = 0;
            Mix {
                keep: 0.0,
                along_force: 0.0,
                along_torque: 0.0,
            }
        };
    }

    /// One velocity-Verlet step. A law with history is integrated with it:
    /// the forces at the new positions see the time step as the bond's
    /// clock (`System::step_duration_s`) and the history is committed after
    /// every step, as PFC, LAMMPS and YADE update their contact state.
    /// Fixed degrees of freedom move at their prescribed velocity
    /// (rotations of fixed particles stay put).
    pub fn step(&mut self, system: &mut System, state: &mut State) {
        let history = system.law.state_len() > 0;
        if history {
            system.step_duration_s = self.dt;
        }
        if self.loads.len() != state.u.len() {
            self.refresh_loads(system, state);
        }
        self.passes(system, state, Some(self.dt));
        if history {
            system.commit(state);
        }
        self.steps += 1;
    }

    /// A step's work, on one team of tasks (`team::run_passes`: one
    /// fork-join per step, not one per pass), in four passes that allocate
    /// nothing after the first step:
    /// 1. with `dt`, per chunk of particles: FIRE's pending mixing, the
    ///    first half kick and the drift, then the rotations;
    /// 2. per run of bonds: the law's loads (and the dashpots), each bond
    ///    its own slot;
    /// 3. the star term, where the law has one (it needs every bond);
    /// 4. per chunk of particles: the gather of each particle's bonds in
    ///    bond order, its share of the unbalanced-force ratio and, with
    ///    `dt`, the second half kick and FIRE's power and norms, summed per
    ///    chunk and added in chunk order after the team.
    ///
    /// So the bits do not depend on the thread count, and the ratio and
    /// FIRE cost no pass of their own.
    fn passes(&mut self, system: &System, state: &mut State, dt: Option<f64>) {
        let n = system.specimen.len();
        let chunk = super::ORDERED_CHUNK;
        let chunks = n.div_ceil(chunk);
        self.loads.resize(n, (Vector3::zeros(), Vector3::zeros()));
        self.bond_loads
            .resize(system.specimen.bonds.len(), crate::law::BondLoad::default());
        self.sums.resize(chunks, [0.0; SUMS]);
        let ell = system.specimen.radius();
        let fire = self.options.damping == DampingKind::Fire;
        // The same half step for both kicks.
        let kick = dt.map(|dt| Kick::new(self, 0.5 * dt));
        let mix = match dt {
            Some(_) => std::mem::replace(&mut self.fire_mix, Mix::NONE),
            None => Mix::NONE,
        };
        let dashpots = (self.options.damping == DampingKind::Bond)
            .then_some((self.options.bond_damping, 0.5 * self.mass));
        // A copy: the team's passes hold `state`'s vectors, not `state`.
        let box_gradient = super::box_gradient_of(state).copied();
        let h = box_gradient.as_ref();
        let Explicit {
            v,
            w,
            loads,
            bond_loads,
            fixed,
            prescribed_v,
            sums,
            ..
        } = self;
        let (us, qs) = (Shared::new(&mut state.u), Shared::new(&mut state.q));
        let (vs, ws) = (Shared::new(v), Shared::new(w));
        let (ls, bs, ss) = (
            Shared::new(loads),
            Shared::new(bond_loads),
            Shared::new(sums),
        );

        // Pass 1. Safety: chunk c of u, q, v and w is this call's alone (a
        // piece is claimed once), and no pass-1 call reads them whole; the
        // loads are only read in this pass.
        let integrate = |c: usize| {
            let (Some(kick), Some(dt)) = (&kick, dt) else {
                return;
            };
            let (uc, qc) = unsafe { (us.piece(c, chunk), qs.piece(c, chunk)) };
            let (vc, wc) = unsafe { (vs.piece(c, chunk), ws.piece(c, chunk)) };
            let lc = unsafe { &ls.whole()[c * chunk..c * chunk + uc.len()] };
            // Two loops: the kicks and drifts, then the rotations. A
            // rotation update is one long chain of dependent operations
            // (~75 cycles); alone in its loop, several particles' chains
            // overlap, where behind the kick they ran one after the other
            // (the rotations were 60 % of this pass).
            for (k, (((u, vp), wp), (f, t))) in uc
                .iter_mut()
                .zip(vc.iter_mut())
                .zip(wc.iter_mut())
                .zip(lc)
                .enumerate()
            {
                let p = c * chunk + k;
                let fx = &fixed[6 * p..6 * p + 6];
                if mix != Mix::NONE {
                    for a in 0..3 {
                        if !fx[a] {
                            vp[a] = mix.keep * vp[a] + mix.along_force * f[a];
                        }
                        if !fx[3 + a] {
                            wp[a] = mix.keep * wp[a] + mix.along_torque * t[a];
                        }
                    }
                }
                half_kick(vp, wp, (f, t), fx, &prescribed_v[p], kick);
                *u += dt * *vp;
            }
            for (q, wp) in qc.iter_mut().zip(wc.iter()) {
                if *wp != Vector3::zeros() {
                    *q = turned(q, &(*wp * dt));
                }
            }
        };

        // Pass 2. Safety: u, q, v and w are only read in this pass; run r
        // of the bond loads is this call's alone.
        let bonds = |r: usize| {
            let (u, q) = unsafe { (us.whole(), qs.whole()) };
            let run = unsafe { bs.piece(r, super::BOND_RUN) };
            system.bond_run_loads(u, q, h, r, run);
            let Some((zeta, m_red)) = dashpots else {
                return;
            };
            let (v, w) = unsafe { (vs.whole(), ws.whole()) };
            // Bond dashpots: forces on i and j from the relative velocity
            // at the contact point, v_c = (v_j − ω_j × r/2) − (v_i + ω_i × r/2).
            for (k, load) in run.iter_mut().enumerate() {
                let b = r * super::BOND_RUN + k;
                let bond = &system.specimen.bonds[b];
                let (i, j) = (bond.i.index(), bond.j.index());
                let branch = system.branch_at(u, h, b);
                let normal = branch.normalize();
                let half = 0.5 * branch;
                let vc = (v[j] - w[j].cross(&half)) - (v[i] + w[i].cross(&half));
                let vn = normal.dot(&vc) * normal;
                let phys = &system.physics[b];
                let f_i = 2.0
                    * zeta
                    * ((m_red * phys.kn).sqrt() * vn + (m_red * phys.ks).sqrt() * (vc - vn));
                load.force_i += f_i;
                load.torque_i += half.cross(&f_i);
                load.torque_j += half.cross(&f_i);
            }
        };

        // Pass 3 (one piece). Safety: u is only read in this pass, and the
        // bond loads are this call's alone.
        let star = |_: usize| {
            let all = unsafe { bs.piece(0, bs.len()) };
            system.add_star_loads(unsafe { us.whole() }, h, all);
        };

        // Pass 4. Safety: the bond loads are only read in this pass; chunk
        // c of the loads, v, w and slot c of the sums are this call's alone.
        let gather = |c: usize| {
            let bonds = unsafe { bs.whole() };
            let lc = unsafe { ls.piece(c, chunk) };
            let (vc, wc) = unsafe { (vs.piece(c, chunk), ws.piece(c, chunk)) };
            // Σ unbalanced, count, Σ |f_bond|, then FIRE's power
            // F·v + T·ω, |v|², |F|², |ω|², |T|².
            let mut acc = [0.0; SUMS];
            // The gathers first, then the kicks and sums: each loop's
            // chains of dependent operations are short enough for several
            // particles to overlap.
            for (k, load) in lc.iter_mut().enumerate() {
                let (gathered, own) = system.particle_load(bonds, c * chunk + k);
                *load = gathered;
                acc[2] += own;
            }
            for (k, ((load, vp), wp)) in lc.iter().zip(vc).zip(wc).enumerate() {
                let p = c * chunk + k;
                let (f, t) = *load;
                let fx = &fixed[6 * p..6 * p + 6];
                if let Some(u) = super::unbalanced_load(&f, &t, fx, ell) {
                    acc[0] += u;
                    acc[1] += 1.0;
                }
                let Some(kick) = &kick else { continue };
                half_kick(vp, wp, (&f, &t), fx, &prescribed_v[p], kick);
                if fire {
                    for a in 0..3 {
                        if !fx[a] {
                            acc[3] += f[a] * vp[a];
                            acc[4] += vp[a] * vp[a];
                            acc[5] += f[a] * f[a];
                        }
                        if !fx[3 + a] {
                            acc[3] += t[a] * wp[a];
                            acc[6] += wp[a] * wp[a];
                            acc[7] += t[a] * t[a];
                        }
                    }
                }
            }
            let slot = unsafe { ss.piece(c, 1) };
            slot[0] = acc;
        };

        let times = team::run_passes(&[
            Pass {
                pieces: if dt.is_some() { chunks } else { 0 },
                run: &integrate,
            },
            Pass {
                pieces: system.specimen.bonds.len().div_ceil(super::BOND_RUN),
                run: &bonds,
            },
            Pass {
                pieces: usize::from(system.has_star_term()),
                run: &star,
            },
            Pass {
                pieces: chunks,
                run: &gather,
            },
        ]);
        self.phases.integrate_s += times[0];
        self.phases.bonds_s += times[1] + times[2];
        self.phases.particles_s += times[3];
        let [unbalanced, count, bond_force, power, v2, f2, w2, t2] = super::sum_chunks(&self.sums);
        (self.ratio, self.round_off) = system.ratio_of_sums(unbalanced, count, bond_force);
        if fire && dt.is_some() {
            self.fire_decide(power, (v2, f2), (w2, t2));
        }
    }

    /// One step as the drivers take it: [`step`](Self::step), then a check
    /// that the run is still a run. The ratio is a sum over every particle,
    /// so a non-finite force anywhere shows in it at once; every 64 steps
    /// the velocities are checked too, and no particle may have moved
    /// further than the specimen is long (a quasi-static test never does).
    pub fn advance(&mut self, system: &mut System, state: &mut State) -> Result<()> {
        self.step(system, state);
        let blown = if !self.ratio.is_finite() {
            Some(format!("the unbalanced-force ratio is {}", self.ratio))
        } else if self.steps.is_multiple_of(64) {
            let size = system.specimen.extent();
            let bad_v = self
                .v
                .iter()
                .chain(&self.w)
                .any(|v| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()));
            let far = state.u.iter().map(|u| u.norm()).fold(0.0, f64::max);
            if bad_v {
                Some("a particle velocity is not finite".to_string())
            } else if far.is_nan() || far > size {
                Some(format!(
                    "a particle moved {far:.3e} m, more than the specimen's size {size:.3e} m"
                ))
            } else {
                None
            }
        } else {
            None
        };
        match blown {
            None => Ok(()),
            Some(what) => Err(self.diverged(&what)),
        }
    }

    /// The error of a run that blew up: where, with which step, and why it
    /// probably did.
    fn diverged(&self, what: &str) -> Error {
        let o = &self.options;
        let cause = if o.time_step_s > 0.0 {
            "the time step dynamics.time_step_s is too close to the limit for this law's stiffness at the current strain: lower it".to_string()
        } else {
            match o.damping {
                DampingKind::Bond => format!(
                    "bond dashpots (dynamics.bond_damping = {}) with a stiffness that grew beyond the reference tangent: lower dynamics.safety_factor or the damping ratio, or use damping = \"local\"",
                    o.bond_damping
                ),
                DampingKind::Viscous => format!(
                    "viscous damping (dynamics.viscous_damping = {}) with a stiffness that grew beyond the reference tangent: lower dynamics.safety_factor",
                    o.viscous_damping
                ),
                _ => "the bond law stiffened beyond its reference tangent (large strain, or a law whose tangent is not positive): lower dynamics.safety_factor".to_string(),
            }
        };
        Error::Solver(format!(
            "the explicit run diverged at step {} (time step {:.4e} s, critical {:.4e} s, safety factor {}): {what}; probable cause: {cause}",
            self.steps, self.dt, self.dt_critical, o.safety_factor
        ))
    }

    /// Kinetic energy \[J\] (full-step velocities; with FIRE, before the
    /// mixing the next step applies).
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.v.iter().map(|v| v.norm_squared()).sum::<f64>()
            + 0.5 * self.inertia * self.w.iter().map(|w| w.norm_squared()).sum::<f64>()
    }

    /// Relaxes with the grips at rest until the unbalanced-force ratio is
    /// met; errors after `max_steps`.
    pub fn relax(&mut self, system: &mut System, state: &mut State) -> Result<()> {
        self.prescribed_v
            .iter_mut()
            .for_each(|v| *v = Vector3::zeros());
        self.refresh_loads(system, state);
        let start = self.steps;
        // A NaN ratio is not converged (and `advance` stops on it).
        while self.ratio.is_nan() || self.ratio > self.tolerance() {
            if self.steps - start > self.options.max_steps {
                return Err(Error::Solver(format!(
                    "explicit relaxation did not reach the unbalanced-force ratio {:.1e} in {} steps (at {:.3e})",
                    self.options.tolerance, self.options.max_steps, self.ratio
                )));
            }
            self.advance(system, state)?;
            self.report_progress("relaxing");
        }
        Ok(())
    }

    /// Tells the options' observer where the run is, every 512 steps: the
    /// steps, the phase, the ratio and, while relaxing, the time to the
    /// next measurement, extrapolated from how fast ln(ratio) fell since
    /// the last report (the relaxation converges linearly).
    pub fn report_progress(&mut self, phase: &str) {
        if !self.steps.is_multiple_of(512) {
            return;
        }
        let now = (self.steps, self.ratio, Instant::now());
        let eta = match self.last_report {
            Some((steps, ratio, at)) if phase == "relaxing" && self.steps > steps => {
                let per_step = (now.2 - at).as_secs_f64() / (self.steps - steps) as f64;
                let fall = (ratio.ln() - self.ratio.ln()) / (self.steps - steps) as f64;
                let left = (self.ratio / self.tolerance()).ln().max(0.0);
                if fall > 0.0 && fall.is_finite() {
                    format!(
                        ", about {:.0} s to the next measurement",
                        left / fall * per_step
                    )
                } else {
                    ", the ratio is not falling yet".to_string()
                }
            }
            _ => String::new(),
        };
        self.last_report = Some(now);
        self.options.progress.get().status(&format!(
            "explicit: {} steps, {phase}, unbalanced-force ratio {:.2e}{eta}",
            self.steps, self.ratio
        ));
    }

    /// Tells the options' observer `line` at once (what a phase will take,
    /// before it starts).
    pub fn announce(&self, line: &str) {
        self.options.progress.get().status(line);
    }

    /// The loading's progress every 512 steps: the fraction of the grips'
    /// travel done since step `start` and the time left at the rate so far.
    pub fn report_loading(&mut self, done: f64, start: usize) {
        if !self.steps.is_multiple_of(512) {
            return;
        }
        let now = Instant::now();
        let eta = match self.loading_started {
            Some((steps, at)) if steps == start && done > 0.0 => {
                let elapsed = (now - at).as_secs_f64();
                format!(
                    ", about {:.0} s of loading left",
                    elapsed * (1.0 - done) / done
                )
            }
            _ => {
                self.loading_started = Some((start, now));
                String::new()
            }
        };
        self.options.progress.get().status(&format!(
            "explicit: {} steps, loading {:.0} % done, unbalanced-force ratio {:.2e}{eta}",
            self.steps,
            100.0 * done,
            self.ratio
        ));
    }

    /// The ratio a relaxation must reach: the tolerance, or the round-off
    /// floor of the current forces if that is higher (tiny strains).
    pub fn tolerance(&self) -> f64 {
        self.options.tolerance.max(self.round_off)
    }

    pub fn options(&self) -> &DynamicsOptions {
        &self.options
    }
}
