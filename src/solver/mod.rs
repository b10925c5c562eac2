//! Solvers. [`System`] binds a specimen to a bond law and evaluates all
//! bonds for a [`State`]; [`statics`] finds equilibrium directly by Newton's
//! method on the energy, with the sparse factorisation of [`sparse`].

pub mod block_tangent;
pub mod buckets;
mod direct;
pub mod dynamics;
pub mod dynamics_options;
pub mod memory;
pub mod multigrid;
pub mod ordering;
mod parallel;
mod ratio;
pub mod sparse;
pub mod stability;
pub mod statics;
pub mod team;

pub use parallel::{ordered_sums, sum_chunks, with_threads, ORDERED_CHUNK};
pub use ratio::unbalanced_load;

use crate::law::star::{Star, StarTension, StarTerm};
use crate::law::{
    BondForces, BondKinematics, BondLaw, BondLoad, BondPhysics, BondRun, ParticleResponse,
};
use crate::specimen::Specimen;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which solver runs an experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SolverMethod {
    /// Implicit statics: Newton on the energy (exact equilibrium).
    #[default]
    Static,
    /// Explicit damped dynamics, as PFC, LAMMPS and YADE run it.
    Explicit,
}

/// How the static solver solves its linear systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolver {
    /// Direct where it is predicted faster and its factor fits in half the
    /// available memory (`memory::choose_linear`), else iterative.
    #[default]
    Auto,
    /// Sparse Cholesky (nested dissection): exact; time ~N^1.7 and memory
    /// ~N^4/3, the faster path up to ~8,000 spheres.
    Direct,
    /// Conjugate gradients preconditioned by smoothed-aggregation multigrid
    /// (`multigrid`): time and memory linear in the bonds.
    Cg,
}

/// Tolerances and parallelism of the solvers, in one place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[non_exhaustive]
pub struct SolverOptions {
    /// "static" (default) or "explicit".
    pub method: SolverMethod,
    /// Linear solver of the static path: "auto", "direct" or "cg".
    pub linear: LinearSolver,
    /// With `linear = "auto"`: free unknowns above which the direct path is
    /// never taken, whatever the prediction.
    pub direct_limit_dofs: usize,
    /// Options of the explicit solver (`[solver.dynamics]`).
    pub dynamics: dynamics::DynamicsOptions,
    /// Target unbalanced-force ratio: mean unbalanced force over the free
    /// particles / mean bond force (PFC's ratio; the paper used 1e-6).
    pub tolerance: f64,
    /// Newton iterations allowed per load step.
    pub max_iterations: usize,
    /// Length that scales rotations into the unknowns (ψ = ℓ θ) so that the
    /// tangent is well conditioned in any unit system \[m\]; 0 = particle radius.
    pub rotation_scale_m: f64,
    /// Worker threads (0 = all cores). Results do not depend on it, so it
    /// is not echoed with the inputs: a run's JSON states the threads it
    /// used under `metadata`.
    #[serde(skip_serializing)]
    pub threads: usize,
    /// Diagonal shift σ/max(diag K) that lets the tangent of a specimen with
    /// floppy (zero-energy) modes be factorised; Newton removes its effect.
    pub floppy_shift: f64,
    /// A converged state counts as stable if its tangent plus this shift
    /// (relative to max diag K) is positive definite: zero-energy modes that
    /// a prestress softens by less than this, and that the load does not
    /// excite, stay at rest as in a DEM run from rest; a real buckling mode
    /// is far stiffer in magnitude and is reported.
    pub stability_shift: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            method: SolverMethod::Static,
            linear: LinearSolver::Auto,
            direct_limit_dofs: 300_000,
            dynamics: dynamics::DynamicsOptions::default(),
            tolerance: 1e-10,
            max_iterations: 60,
            rotation_scale_m: 0.0,
            threads: 0,
            floppy_shift: 1e-8,
            stability_shift: 1e-6,
        }
    }
}

/// The most worker threads a run takes: 4 per core of this machine, at
/// least 8 (so that tests of thread-count independence run anywhere).
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (4 * cores).max(8)
}

impl SolverOptions {
    pub fn validate(&self) -> crate::Result<()> {
        // Every section is checked whichever solver runs: a bad field is a
        // bad field even where this run would not read it.
        self.dynamics.validate()?;
        let most = max_threads();
        if self.threads > most {
            return Err(crate::Error::invalid(
                "solver.threads (--threads)",
                self.threads,
                &format!("0 (all cores) to {most} (more threads than 4 per core only add their start-up)"),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(crate::Error::invalid(
                "solver.tolerance",
                self.tolerance,
                "(0, 1)",
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            return Err(crate::Error::invalid(
                "solver.max_iterations",
                self.max_iterations,
                "1 to 10000",
            ));
        }
        if !(self.rotation_scale_m.is_finite() && self.rotation_scale_m >= 0.0) {
            return Err(crate::Error::invalid(
                "solver.rotation_scale_m",
                self.rotation_scale_m,
                ">= 0 (0 = radius)",
            ));
        }
        if !(self.floppy_shift.is_finite() && self.floppy_shift > 0.0 && self.floppy_shift < 1e-2) {
            return Err(crate::Error::invalid(
                "solver.floppy_shift",
                self.floppy_shift,
                "(0, 1e-2)",
            ));
        }
        if !(self.stability_shift.is_finite()
            && self.stability_shift >= self.floppy_shift
            && self.stability_shift < 1e-2)
        {
            return Err(crate::Error::invalid(
                "solver.stability_shift",
                self.stability_shift,
                "[floppy_shift, 1e-2)",
            ));
        }
        Ok(())
    }
}

/// Positions and rotations of every particle, plus the displacement
/// gradient of a periodic box (zero for a finite specimen).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Particle displacements from the reference centres \[m\] (for a periodic
    /// cell, the fluctuation on top of the affine part).
    pub u: Vec<Vector3<f64>>,
    /// Particle rotations from the reference orientation.
    pub q: Vec<UnitQuaternion<f64>>,
    /// Displacement gradient H of the periodic box: r = (I + H) r0 + u_j − u_i.
    pub box_gradient: Matrix3<f64>,
}

impl State {
    pub fn reference(n: usize) -> Self {
        State {
            u: vec![Vector3::zeros(); n],
            q: vec![UnitQuaternion::identity(); n],
            box_gradient: Matrix3::zeros(),
        }
    }
}

/// The star tensions of one state and each bond's share of the stars'
/// energy: what every bond's response in that state shares.
pub(crate) struct StarContext {
    st: StarState,
    energies: Vec<Option<f64>>,
}

/// A specimen bound to a bond law, with per-bond physics and history.
pub struct System<'a> {
    pub specimen: &'a Specimen,
    pub law: &'a dyn BondLaw,
    pub physics: Vec<BondPhysics>,
    /// History variables, `law.state_len()` per bond.
    pub history: Vec<f64>,
    /// Each bond's two ends, reference branch vector and unit direction,
    /// one array each: what the explicit step's bond loop reads, in order.
    ends: Vec<[u32; 2]>,
    r0: Vec<Vector3<f64>>,
    directions: Vec<Vector3<f64>>,
    /// Time from the committed state to the state being evaluated \[s\]: the
    /// clock of rate-dependent laws (0 = no clock; see `BondKinematics::dt`).
    pub step_duration_s: f64,
    /// Bonds of each particle (bond index, particle is its `i`), CSR.
    incident: Vec<(u32, bool)>,
    incident_start: Vec<usize>,
    /// Reference stars (volume proxy and represented volume) of every
    /// particle, when the law has a star term.
    stars0: Vec<Star>,
    /// Mean kn L0 over the bonds [N]: the force scale of the ratio's floor.
    mean_kn_length0: f64,
}

/// The star term evaluated in one state: each bond's current length and
/// unit direction (i → j), each particle's star, each bond's added tension.
pub struct StarState {
    pub lengths: Vec<f64>,
    pub directions: Vec<Vector3<f64>>,
    pub stars: Vec<Star>,
    pub tensions: Vec<StarTension>,
}

/// One bond of a particle's star in the star coupling of the tangent:
/// K += sym(U Wᵀ) with U = Σ u_b g_b, W = Σ w_b g_b, g_b = ∂L_b/∂x.
#[derive(Debug, Clone, Copy)]
pub struct StarRow {
    pub bond: u32,
    /// ∂τ_b/∂V_p [N/m³].
    pub u: f64,
    /// ∂V_p/∂L_b = 3 L_b² \[m²\].
    pub w: f64,
}

impl<'a> System<'a> {
    pub fn new(specimen: &'a Specimen, law: &'a dyn BondLaw) -> Self {
        let physics = crate::physics::BondTable::of(specimen, law).per_bond;
        let n = specimen.len();
        let (incident_start, incident) = buckets::buckets(
            n,
            specimen.bonds.iter().enumerate().flat_map(|(k, b)| {
                [
                    (b.i.index(), (k as u32, true)),
                    (b.j.index(), (k as u32, false)),
                ]
            }),
        );
        let mut system = System {
            specimen,
            law,
            physics,
            history: vec![0.0; law.state_len() * specimen.bonds.len()],
            ends: specimen
                .bonds
                .iter()
                .map(|b| [b.i.index() as u32, b.j.index() as u32])
                .collect(),
            r0: specimen.bonds.iter().map(|b| b.r0).collect(),
            directions: specimen.bonds.iter().map(|b| b.r0.normalize()).collect(),
            step_duration_s: 0.0,
            incident,
            incident_start,
            stars0: Vec::new(),
            mean_kn_length0: 0.0,
        };
        let nb = specimen.bonds.len().max(1) as f64;
        system.mean_kn_length0 = system.physics.iter().map(|p| p.kn * p.length0).sum::<f64>() / nb;
        if law.star_term().is_some() {
            let lengths: Vec<f64> = specimen.bonds.iter().map(|b| b.length0()).collect();
            let v0 = system.star_volumes(&lengths);
            let vmax = v0.iter().cloned().fold(0.0f64, f64::max);
            // The volume a particle represents: the lattice's volume per
            // site (the periodic box's share), less at a surface in
            // proportion to the star it has kept.
            let omega = match specimen.periodic {
                Some(b) => b.x * b.y * b.z / n.max(1) as f64,
                None => specimen
                    .params
                    .packing
                    .volume_per_site(specimen.params.radius_m),
            };
            system.stars0 = v0
                .iter()
                .map(|&v| Star {
                    volume: v,
                    volume0: v,
                    omega: if vmax > 0.0 { omega * v / vmax } else { 0.0 },
                })
                .collect();
        }
        system
    }

    /// The bonds of particle `p`: (bond index, whether p is its `i`).
    pub fn bonds_of(&self, p: usize) -> &[(u32, bool)] {
        &self.incident[self.incident_start[p]..self.incident_start[p + 1]]
    }

    /// The other end of bond `b` seen from the particle that is its `i`
    /// (`is_i`) or its `j`.
    pub fn other_end(&self, b: u32, is_i: bool) -> usize {
        let bond = &self.specimen.bonds[b as usize];
        if is_i {
            bond.j.index()
        } else {
            bond.i.index()
        }
    }

    /// The particles bonded to `p`, in the order of its bonds.
    pub fn neighbours(&self, p: usize) -> impl Iterator<Item = usize> + '_ {
        self.bonds_of(p)
            .iter()
            .map(|&(b, is_i)| self.other_end(b, is_i))
    }

    /// Σ L_b³ over each particle's bonds, gathered per particle in bond
    /// order (the same bits for any thread count).
    fn star_volumes(&self, lengths: &[f64]) -> Vec<f64> {
        (0..self.specimen.len())
            .into_par_iter()
            .with_min_len(2048)
            .map(|p| {
                self.bonds_of(p)
                    .iter()
                    .map(|&(b, _)| lengths[b as usize].powi(3))
                    .sum()
            })
            .collect()
    }

    /// The star term in `state` (None if the law has none).
    pub fn star_state(&self, state: &State) -> Option<StarState> {
        self.star_state_at(&state.u, box_gradient_of(state))
    }

    /// As [`System::star_state`], from the displacements and the box
    /// gradient alone.
    fn star_state_at(&self, u: &[Vector3<f64>], h: Option<&Matrix3<f64>>) -> Option<StarState> {
        let term = self.law.star_term()?;
        let branch: Vec<Vector3<f64>> = (0..self.specimen.bonds.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|b| self.branch_at(u, h, b))
            .collect();
        let lengths: Vec<f64> = branch.iter().map(|r| r.norm()).collect();
        let directions = branch.iter().zip(&lengths).map(|(r, l)| r / *l).collect();
        let stars: Vec<Star> = self
            .star_volumes(&lengths)
            .into_iter()
            .zip(&self.stars0)
            .map(|(v, s0)| Star { volume: v, ..*s0 })
            .collect();
        let tensions = (0..self.specimen.bonds.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|b| {
                let bond = &self.specimen.bonds[b];
                term.tension(
                    lengths[b],
                    self.physics[b].length0,
                    [&stars[bond.i.index()], &stars[bond.j.index()]],
                )
            })
            .collect();
        Some(StarState {
            lengths,
            directions,
            stars,
            tensions,
        })
    }

    /// Each particle's star energy shared equally among its bonds, per bond
    /// (None where the term has no energy): so that sums of bond energies
    /// are the system's energy.
    fn star_energy_per_bond(&self, term: &dyn StarTerm, st: &StarState) -> Vec<Option<f64>> {
        let per_particle: Vec<Option<f64>> = (0..self.specimen.len())
            .map(|p| {
                let z = self.bonds_of(p).len();
                term.star_energy(&st.stars[p])
                    .map(|e| if z > 0 { e / z as f64 } else { 0.0 })
            })
            .collect();
        self.specimen
            .bonds
            .iter()
            .map(|b| Some(per_particle[b.i.index()]? + per_particle[b.j.index()]?))
            .collect()
    }

    /// The star coupling of particle `p` as vectors over its star's nodes:
    /// (nodes, U, W) with nodes\[0\] = p, then the other end of each bond in
    /// bond order; its tangent is sym(U Wᵀ) on the nodes' translations.
    pub fn star_vectors(
        &self,
        st: &StarState,
        rows: &[StarRow],
        p: usize,
    ) -> (Vec<usize>, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let mut nodes = vec![p];
        let mut u = vec![Vector3::zeros()];
        let mut w = vec![Vector3::zeros()];
        for (row, &(b, is_i)) in rows.iter().zip(self.bonds_of(p)) {
            // g_b = ∂L_b/∂x: −n on i, +n on j.
            let n = st.directions[b as usize];
            let at_p = if is_i { -n } else { n };
            let other = self.other_end(b, is_i);
            u[0] += row.u * at_p;
            w[0] += row.w * at_p;
            nodes.push(other);
            u.push(-row.u * at_p);
            w.push(-row.w * at_p);
        }
        (nodes, u, w)
    }

    /// The star coupling of the tangent, per particle (empty without a star
    /// term): the bonds of its star with u = ∂τ_b/∂V_p and w = ∂V_p/∂L_b.
    pub fn star_rows(&self, st: &StarState) -> Vec<Vec<StarRow>> {
        (0..self.specimen.len())
            .map(|p| {
                self.bonds_of(p)
                    .iter()
                    .map(|&(b, is_i)| {
                        let l = st.lengths[b as usize];
                        StarRow {
                            bond: b,
                            u: st.tensions[b as usize].d_volume[if is_i { 0 } else { 1 }],
                            w: 3.0 * l * l,
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn history_of(&self, b: usize) -> &[f64] {
        let m = self.law.state_len();
        &self.history[b * m..(b + 1) * m]
    }

    /// Branch vector x_j − x_i of bond `b` in `state` (with the periodic
    /// box's affine part).
    fn branch(&self, state: &State, b: usize) -> Vector3<f64> {
        self.branch_at(&state.u, box_gradient_of(state), b)
    }

    /// As [`System::branch`], from the displacements and the box gradient
    /// alone (the explicit step's team holds no whole `State`).
    fn branch_at(&self, u: &[Vector3<f64>], h: Option<&Matrix3<f64>>, b: usize) -> Vector3<f64> {
        let bond = &self.specimen.bonds[b];
        crate::law::branch_vector(&bond.r0, h, &u[bond.i.index()], &u[bond.j.index()])
    }

    /// Kinematics of bond `b` in `state`.
    pub fn kinematics(&self, state: &State, b: usize) -> BondKinematics {
        let bond = &self.specimen.bonds[b];
        let (i, j) = (bond.i.index(), bond.j.index());
        let r = self.branch(state, b);
        BondKinematics {
            dt: self.step_duration_s,
            ..BondKinematics::from_branch(&self.directions[b], r, &state.q[i], &state.q[j])
        }
    }

    /// Every bond's response, computed in parallel; the order of the output
    /// is the bond order, so results are identical for any thread count.
    /// With a star term, each bond also carries its star tension τ_b (and the
    /// explicit part ∂τ_b/∂L_b of the tangent); the star coupling is
    /// [`System::star_rows`].
    pub fn responses(&self, state: &State, with_tangent: bool) -> Vec<ParticleResponse> {
        self.map_responses(state, with_tangent, |r| r)
    }

    /// The forces and torques of every bond from its response (minus the
    /// energy gradient, star tensions included), 10 numbers per bond: the
    /// static solver's residual, from the same `evaluate` as the Hessian it
    /// is solved with (a law's explicit `loads` agree with it only to
    /// round-off), without holding 1.2 kB of response per bond.
    pub fn response_loads(&self, state: &State) -> Vec<BondLoad> {
        self.map_responses(state, false, |r| BondLoad {
            force_i: -r.grad.fixed_rows::<3>(0).into_owned(),
            torque_i: -r.grad.fixed_rows::<3>(3).into_owned(),
            torque_j: -r.grad.fixed_rows::<3>(9).into_owned(),
            energy: r.energy,
        })
    }

    /// Every bond's response, star tensions added, mapped by `f` as it is
    /// made (so a caller that keeps less than the response never holds
    /// them all), in parallel, in bond order.
    fn map_responses<T: Send>(
        &self,
        state: &State,
        with_tangent: bool,
        f: impl Fn(ParticleResponse) -> T + Sync,
    ) -> Vec<T> {
        let star = self.star_context(state);
        (0..self.specimen.bonds.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|b| f(self.bond_response(state, b, with_tangent, star.as_ref())))
            .collect()
    }

    /// What every bond's response in `state` shares: with a star term, the
    /// stars' tensions and each bond's share of their energy.
    pub(crate) fn star_context(&self, state: &State) -> Option<StarContext> {
        self.law
            .star_term()
            .zip(self.star_state(state))
            .map(|(term, st)| {
                let energies = self.star_energy_per_bond(term, &st);
                StarContext { st, energies }
            })
    }

    /// Bond `b`'s response in `state`, its star tension added (`star`, from
    /// [`Self::star_context`] of the same state). A pure function of the
    /// state: the iterative path's tangent evaluates each bond once from
    /// each end rather than holding every Hessian.
    pub(crate) fn bond_response(
        &self,
        state: &State,
        b: usize,
        with_tangent: bool,
        star: Option<&StarContext>,
    ) -> ParticleResponse {
        let kin = self.kinematics(state, b);
        let mut r =
            self.law
                .particle_response(&self.physics[b], &kin, self.history_of(b), with_tangent);
        if let Some(StarContext { st, energies }) = star {
            let (t, n, l) = (&st.tensions[b], st.directions[b], st.lengths[b]);
            for a in 0..3 {
                r.grad[a] -= t.tension * n[a];
                r.grad[6 + a] += t.tension * n[a];
            }
            if with_tangent {
                let nn = n * n.transpose();
                let h = t.d_length * nn + (t.tension / l) * (Matrix3::identity() - nn);
                for a in 0..3 {
                    for c in 0..3 {
                        r.hess[(a, c)] += h[(a, c)];
                        r.hess[(6 + a, 6 + c)] += h[(a, c)];
                        r.hess[(a, 6 + c)] -= h[(a, c)];
                        r.hess[(6 + a, c)] -= h[(a, c)];
                    }
                }
            }
            r.energy = r.energy.zip(energies[b]).map(|(a, e)| a + e);
        }
        r
    }

    /// Every bond's forces and torques (no tangent), in parallel, in bond order.
    pub fn bond_loads(&self, state: &State) -> Vec<BondLoad> {
        let mut out = Vec::new();
        self.bond_loads_into(state, &mut out);
        out
    }

    /// As [`System::bond_loads`], into `out` (resized to the bonds, its
    /// storage reused): the explicit step's bond loop, which allocates
    /// nothing for a law without a star term. Each bond reads its two
    /// particles and writes its own slot, so the bits do not depend on the
    /// thread count.
    pub fn bond_loads_into(&self, state: &State, out: &mut Vec<BondLoad>) {
        out.resize(self.specimen.bonds.len(), BondLoad::default());
        let h = box_gradient_of(state);
        out.par_chunks_mut(BOND_RUN)
            .enumerate()
            .with_min_len(2)
            .for_each(|(c, run)| self.bond_run_loads(&state.u, &state.q, h, c, run));
        self.add_star_loads(&state.u, h, out);
    }

    /// The loads of run `c` of [`BOND_RUN`] bonds, into `run`: one batch
    /// call of the law (without the star term, which needs every bond).
    pub fn bond_run_loads(
        &self,
        u: &[Vector3<f64>],
        q: &[UnitQuaternion<f64>],
        box_gradient: Option<&Matrix3<f64>>,
        c: usize,
        run: &mut [BondLoad],
    ) {
        let bonds = c * BOND_RUN..c * BOND_RUN + run.len();
        let m = self.law.state_len();
        let geometry = BondRun {
            ends: &self.ends[bonds.clone()],
            r0: &self.r0[bonds.clone()],
            n0: &self.directions[bonds.clone()],
            u,
            q,
            box_gradient,
            dt: self.step_duration_s,
        };
        self.law.loads_batch(
            &self.physics[bonds.clone()],
            &geometry,
            &self.history[bonds.start * m..bonds.end * m],
            run,
        );
    }

    /// Adds the star term's tensions (and energies) to every bond's loads,
    /// where the law has one.
    pub fn add_star_loads(
        &self,
        u: &[Vector3<f64>],
        box_gradient: Option<&Matrix3<f64>>,
        out: &mut [BondLoad],
    ) {
        if let (Some(term), Some(st)) = (self.law.star_term(), self.star_state_at(u, box_gradient))
        {
            let energies = self.star_energy_per_bond(term, &st);
            for (b, load) in out.iter_mut().enumerate() {
                // A tension pulls i towards j.
                let f = st.tensions[b].tension * st.directions[b];
                load.force_i += f;
                load.energy = load.energy.zip(energies[b]).map(|(a, e)| a + e);
            }
        }
    }

    /// Whether the law has a star term (a pass over every bond after the
    /// bond loop).
    pub fn has_star_term(&self) -> bool {
        self.law.star_term().is_some()
    }

    /// Total stored energy \[J\] (None if the law has no energy).
    pub fn energy(&self, state: &State) -> Option<f64> {
        self.bond_loads(state).iter().map(|r| r.energy).sum()
    }

    /// Net force and torque the bonds exert on each particle. Each particle
    /// gathers its own bonds in bond order, in parallel: the sums are the
    /// same bits for any thread count.
    pub fn particle_loads<T: BondForces>(
        &self,
        responses: &[T],
    ) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let mut out = Vec::new();
        self.particle_loads_into(responses, &mut out);
        out
    }

    /// As [`System::particle_loads`], into `out` (its storage reused).
    pub fn particle_loads_into<T: BondForces>(
        &self,
        responses: &[T],
        out: &mut Vec<(Vector3<f64>, Vector3<f64>)>,
    ) {
        out.resize(self.specimen.len(), (Vector3::zeros(), Vector3::zeros()));
        out.par_iter_mut()
            .enumerate()
            .with_min_len(2048)
            .for_each(|(p, load)| *load = self.particle_load(responses, p).0);
    }

    /// The net force and torque of particle `p`'s bonds (gathered in bond
    /// order), and Σ |f| over the bonds whose `i` end `p` is: summed over
    /// the particles that counts every bond once, which is how the explicit
    /// step gets the ratio's mean bond force without a pass of its own.
    #[inline]
    pub fn particle_load<T: BondForces>(
        &self,
        responses: &[T],
        p: usize,
    ) -> ((Vector3<f64>, Vector3<f64>), f64) {
        let (mut f, mut t, mut own) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        for &(b, is_i) in self.bonds_of(p) {
            let r = &responses[b as usize];
            if is_i {
                f += r.force_i();
                t += r.torque_i();
                own += r.force_j().norm();
            } else {
                f += r.force_j();
                t += r.torque_j();
            }
        }
        ((f, t), own)
    }

    /// The whole tangent ∂²E/∂q² as a dense 6n × 6n matrix (q = (u, ω) per
    /// particle, rotations unscaled), for checks on small specimens: the
    /// bonds' blocks plus the star coupling Σ_p U_p W_pᵀ, which is `exact`
    /// (not symmetrised; the Jacobian of the forces of a term without an
    /// energy) or its symmetric part, as the static solver uses it.
    pub fn dense_tangent(&self, state: &State, exact: bool) -> nalgebra::DMatrix<f64> {
        let n = self.specimen.len();
        let mut k = nalgebra::DMatrix::<f64>::zeros(6 * n, 6 * n);
        for (bond, r) in self.specimen.bonds.iter().zip(self.responses(state, true)) {
            let (i, j) = (bond.i.index(), bond.j.index());
            for a in 0..12 {
                for c in 0..12 {
                    let ga = if a < 6 { 6 * i + a } else { 6 * j + a - 6 };
                    let gc = if c < 6 { 6 * i + c } else { 6 * j + c - 6 };
                    k[(ga, gc)] += r.hess[(a, c)];
                }
            }
        }
        if let Some(st) = self.star_state(state) {
            for (p, rows) in self.star_rows(&st).iter().enumerate() {
                let (nodes, u, w) = self.star_vectors(&st, rows, p);
                for (x, &nx) in nodes.iter().enumerate() {
                    for (y, &ny) in nodes.iter().enumerate() {
                        for a in 0..3 {
                            for c in 0..3 {
                                k[(6 * nx + a, 6 * ny + c)] += if exact {
                                    u[x][a] * w[y][c]
                                } else {
                                    0.5 * (u[x][a] * w[y][c] + w[x][a] * u[y][c])
                                };
                            }
                        }
                    }
                }
            }
        }
        k
    }

    /// Commits the history of every bond once a load step has converged.
    /// The committed state is then "now": the clock restarts at 0, so that
    /// evaluating this same state again (a measurement) adds no time.
    pub fn commit(&mut self, state: &State) {
        let m = self.law.state_len();
        if m == 0 {
            return;
        }
        for b in 0..self.specimen.bonds.len() {
            let kin = self.kinematics(state, b);
            let phys = self.physics[b];
            self.law
                .commit(&phys, &kin, &mut self.history[b * m..(b + 1) * m]);
        }
        self.step_duration_s = 0.0;
    }
}

/// Bonds per call of [`BondLaw::loads_batch`] in the explicit step: one
/// virtual call and one lane scratch per 256 bonds (a law's lanes gather
/// 32 bonds at a time, about 7 KiB, which stays in the first-level cache).
pub const BOND_RUN: usize = 256;

/// The box gradient where it acts (None for a finite specimen: the branch
/// vectors then skip its product).
pub(super) fn box_gradient_of(state: &State) -> Option<&Matrix3<f64>> {
    (state.box_gradient != Matrix3::zeros()).then_some(&state.box_gradient)
}
