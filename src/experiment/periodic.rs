//! The periodic cell: the infinite lattice with no surfaces. Its 6×6
//! stiffness is computed from the bond law's own tangent (not from the
//! closed forms of `theory`, which it is tested against): the Hessian of the
//! cell's energy in the particles' displacements and rotations and the six
//! macroscopic strains, with the internal degrees of freedom condensed
//! (C = (K_εε − K_εq K_qq⁺ K_qε)/V), which is the internal relaxation HCP needs.

use crate::error::{Error, Result};
use crate::law::BondLaw;
use crate::physics::LatticeBond;
use crate::solver::{State, System};
use crate::specimen::{Specimen, SpecimenParams};
use crate::theory::{Stiffness, Uniaxial};
use nalgebra::{DMatrix, SMatrix};
use serde::Serialize;

/// E, ν and the stiffness of the infinite lattice.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodicResult {
    /// E along x \[Pa\].
    pub young_modulus_pa: f64,
    /// Mean of the two lateral Poisson's ratios for loading along x.
    pub poisson_ratio: f64,
    pub poisson_ratio_y: f64,
    pub poisson_ratio_z: f64,
    /// 6×6 stiffness, Voigt order (xx, yy, zz, yz, xz, xy), engineering shear \[Pa\].
    pub stiffness_voigt_pa: [[f64; 6]; 6],
    /// Particles and bonds of the periodic cell.
    pub particles: usize,
    pub bonds: usize,
    pub coordination: f64,
    /// Conventional cells per edge of the periodic box.
    pub cells: usize,
    #[serde(skip)]
    pub stiffness: Stiffness,
}

/// The infinite lattice's stiffness from the exact theory, with the law's
/// small-strain kn and ks; refuses a lattice with a zero-energy strain mode.
pub fn check_lattice_stable(params: &SpecimenParams, law: &dyn BondLaw) -> Result<Stiffness> {
    let lc = LatticeBond::of(law, params);
    let (kn, ks) = (lc.kn_total(), lc.ks);
    let (c, _) = lc.lattice(params);
    c.check_stable().map_err(|e| match e {
        Error::UnstableLattice(m) => Error::UnstableLattice(format!(
            "{} packing with kn = {kn:.4e} N/m, ks = {ks:.4e} N/m ({}): {m}",
            params.packing,
            crate::law::params::kn_over_ks_label(kn / ks)
        )),
        other => other,
    })?;
    Ok(c)
}

/// Stiffness of the periodic cell of `cells`³ conventional cells.
pub fn run(params: &SpecimenParams, law: &dyn BondLaw, cells: usize) -> Result<PeriodicResult> {
    let specimen = Specimen::build_periodic(params, cells)?;
    let system = System::new(&specimen, law);
    let n = specimen.len();
    let state = State::reference(n);
    let responses = system.responses(&state, true);
    let ell = specimen.radius();
    let nq = 6 * n;
    let mut k = Assembly::new(nq);
    for (bond, resp) in specimen.bonds.iter().zip(&responses) {
        let (i, j) = (bond.i.index(), bond.j.index());
        let d = bond.r0;
        // q_bond (12) → local unknowns (the two particles' 12, then the 6
        // macroscopic strains); the strain enters r = (I + ε) r0 + u_j − u_i
        // exactly as a displacement of j by ε r0.
        let mut t = SMatrix::<f64, 12, 18>::zeros();
        for a in 0..6 {
            let s = if a < 3 { 1.0 } else { 1.0 / ell };
            t[(a, a)] = s;
            t[(6 + a, 6 + a)] = s;
        }
        let be = strain_map(&d);
        for a in 0..3 {
            for c in 0..6 {
                t[(6 + a, 12 + c)] = be[(a, c)];
            }
        }
        let local = t.transpose() * resp.hess * t;
        let global = |l: usize| match l {
            0..=5 => 6 * i + l,
            6..=11 => 6 * j + l - 6,
            _ => nq + l - 12,
        };
        for a in 0..18 {
            for c in 0..18 {
                k.add(global(a), global(c), local[(a, c)]);
            }
        }
    }
    // The star coupling: sym(U Wᵀ) per particle, with each bond's length
    // gradient carrying the strain part ∂L/∂ε = beᵀ n.
    if let Some(st) = system.star_state(&state) {
        for (p, rows) in system.star_rows(&st).iter().enumerate() {
            let (mut u, mut w) = (Vec::new(), Vec::new());
            for (row, &(b, _)) in rows.iter().zip(system.bonds_of(p)) {
                let bond = &specimen.bonds[b as usize];
                let n = st.directions[b as usize];
                let ge = strain_map(&bond.r0).transpose() * n;
                let mut g: Vec<(usize, f64)> = Vec::with_capacity(12);
                for a in 0..3 {
                    g.push((6 * bond.i.index() + a, -n[a]));
                    g.push((6 * bond.j.index() + a, n[a]));
                }
                g.extend((0..6).map(|c| (nq + c, ge[c])));
                u.extend(g.iter().map(|&(k, v)| (k, row.u * v)));
                w.extend(g.iter().map(|&(k, v)| (k, row.w * v)));
            }
            for &(a, ua) in &u {
                for &(c, wc) in &w {
                    k.add(a, c, 0.5 * ua * wc);
                    k.add(c, a, 0.5 * ua * wc);
                }
            }
        }
    }
    let volume = {
        let s = specimen.periodic.expect("periodic specimen");
        s.x * s.y * s.z
    };
    let x = k.relaxation()?;
    let c = (&k.kee - k.kqe.transpose() * x) / volume;
    let voigt = SMatrix::<f64, 6, 6>::from_iterator(c.iter().cloned());
    let stiffness = Stiffness {
        voigt: 0.5 * (voigt + voigt.transpose()),
    };
    stiffness.check_stable().map_err(|e| match e {
        Error::UnstableLattice(m) => {
            Error::UnstableLattice(format!("{} periodic cell: {m}", params.packing))
        }
        other => other,
    })?;
    let Uniaxial {
        young_modulus_pa,
        poisson_ratio_1,
        poisson_ratio_2,
    } = stiffness.uniaxial_x()?;
    let mut arr = [[0.0; 6]; 6];
    for (a, row) in arr.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = stiffness.voigt[(a, b)];
        }
    }
    Ok(PeriodicResult {
        young_modulus_pa,
        poisson_ratio: 0.5 * (poisson_ratio_1 + poisson_ratio_2),
        poisson_ratio_y: poisson_ratio_1,
        poisson_ratio_z: poisson_ratio_2,
        stiffness_voigt_pa: arr,
        particles: n,
        bonds: specimen.bonds.len(),
        coordination: specimen.coordination(),
        cells,
        stiffness,
    })
}

/// The cell's Hessian in (q, ε): K_qq sparse (its lower triangle as
/// triplets), K_qε and K_εε dense (6 columns).
struct Assembly {
    nq: usize,
    triplets: Vec<(usize, usize, f64)>,
    kqe: DMatrix<f64>,
    kee: DMatrix<f64>,
}

impl Assembly {
    fn new(nq: usize) -> Self {
        Assembly {
            nq,
            triplets: Vec::new(),
            kqe: DMatrix::zeros(nq, 6),
            kee: DMatrix::zeros(6, 6),
        }
    }

    /// K[(a, c)] += v, for every (a, c) of the full symmetric matrix.
    fn add(&mut self, a: usize, c: usize, v: f64) {
        let nq = self.nq;
        match (a < nq, c < nq) {
            (true, true) if a >= c => self.triplets.push((a, c, v)),
            (true, true) => {}
            (true, false) => self.kqe[(a, c - nq)] += v,
            (false, true) => {}
            (false, false) => self.kee[(a - nq, c - nq)] += v,
        }
    }

    /// The internal relaxation X = K_qq⁺ K_qε (6 columns), by a sparse
    /// Cholesky factor of K_qq + σI (σ = 1e-10 × max diagonal) and
    /// iterative refinement against K_qq itself. K_qq is singular (rigid
    /// translations, BCC/SC gear rotations, HCP's sub-lattice slides at
    /// ks = 0), but K_qε's columns lie in its range (the whole K is
    /// positive semi-definite), so each refinement step removes a factor
    /// σ/(λ + σ) of the error in every stiff mode and leaves the null space
    /// unexcited: the pseudo-inverse solution to round-off, in O(nnz) memory
    /// instead of a dense eigen-decomposition (O((6n)³): a minute at 432
    /// particles).
    fn relaxation(&mut self) -> Result<DMatrix<f64>> {
        use crate::solver::sparse::{Factorizer, LowerPattern};
        let n = self.nq;
        // Sum the duplicates in a fixed order (sorted by column, row, then
        // the order of addition): the same bits for any thread count.
        self.triplets.sort_by_key(|&(r, c, _)| (c, r));
        let mut summed: Vec<(usize, usize, f64)> = Vec::with_capacity(self.triplets.len() / 4);
        for &(r, c, v) in &self.triplets {
            match summed.last_mut() {
                Some(last) if last.0 == r && last.1 == c => last.2 += v,
                _ => summed.push((r, c, v)),
            }
        }
        let entries: Vec<(usize, usize)> = summed
            .iter()
            .map(|&(r, c, _)| (r, c))
            .chain((0..n).map(|d| (d, d)))
            .collect();
        let pattern = LowerPattern::from_entries(n, entries);
        let mut values = vec![0.0; pattern.nnz()];
        for &(r, c, v) in &summed {
            values[pattern.slot(r, c)] = v;
        }
        let factorizer = Factorizer::new(&pattern, None, faer::Par::Seq)?;
        let factor = factorizer.factor(&pattern, &values, 1e-10)?;
        let mut x = DMatrix::<f64>::zeros(n, self.kqe.ncols());
        let mut ax = vec![0.0; n];
        for col in 0..self.kqe.ncols() {
            let b: Vec<f64> = self.kqe.column(col).iter().copied().collect();
            let mut xc = vec![0.0; n];
            for _ in 0..4 {
                pattern.sym_matvec(&values, 0.0, &xc, &mut ax);
                let mut r: Vec<f64> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
                factorizer.solve_in_place(&factor, &mut r);
                xc.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
            }
            x.column_mut(col).copy_from_slice(&xc);
        }
        Ok(x)
    }
}

/// The displacement of a bond's end j by the six macroscopic strains
/// (Voigt, engineering shear) for reference branch vector `d`: δr = B ε.
fn strain_map(d: &nalgebra::Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::new(
        d.x,
        0.0,
        0.0,
        0.0,
        0.5 * d.z,
        0.5 * d.y, //
        0.0,
        d.y,
        0.0,
        0.5 * d.z,
        0.0,
        0.5 * d.x, //
        0.0,
        0.0,
        d.z,
        0.5 * d.y,
        0.5 * d.x,
        0.0,
    )
}

/// The smallest periodic cell (≥ 2 conventional cells per edge) in which
/// every bond's two ends are distinct images: edge > 2 × bond cutoff.
pub fn periodic_cells(specimen: &SpecimenParams) -> usize {
    let cell = specimen.packing.cell(specimen.radius_m);
    let edge = cell.x.min(cell.y).min(cell.z);
    let mut n = 2;
    while n as f64 * edge <= 2.0 * specimen.cutoff() * (1.0 + 1e-9) {
        n += 1;
    }
    n
}

/// One station of a uniaxial stress path of the infinite lattice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathSample {
    /// Axial engineering strain [-].
    pub strain: f64,
    /// Nominal (engineering) axial stress, force / reference area \[Pa\].
    pub nominal_stress_pa: f64,
    /// Lateral engineering strain at zero lateral stress [-].
    pub lateral_strain: f64,
}

/// Uniaxial stress along x of the infinite Bravais lattice, station by
/// station: `stations` = (axial strain, time since the previous station
/// \[s\]) in time order. The sites stay affine (exact for SC, BCC, FCC by
/// symmetry, for any bond law of the bond vector); at each station the
/// lateral stretch is found for zero lateral stress (secant on the virial
/// stress), then the bonds' history is committed: any law, elastic,
/// rate-dependent or path-dependent, runs through the engine's `System`.
pub fn uniaxial_path(
    params: &SpecimenParams,
    law: &dyn BondLaw,
    stations: &[(f64, f64)],
) -> Result<Vec<PathSample>> {
    if params.packing == crate::specimen::Packing::Hcp {
        return Err(Error::invalid(
            "specimen.packing",
            "hcp",
            "a Bravais lattice (sc, bcc, fcc): HCP's basis relaxes internally",
        ));
    }
    let cell = Specimen::build_periodic(params, periodic_cells(params))?;
    let size = cell.periodic.expect("periodic specimen");
    let volume = size.x * size.y * size.z;
    let mut system = System::new(&cell, law);
    let mut state = State::reference(cell.len());
    // Kirchhoff stress τ = −(1/V0) Σ r ⊗ f_j (tension positive).
    let stress = |system: &System, state: &State| -> (f64, f64) {
        let loads = system.bond_loads(state);
        let (mut xx, mut yy) = (0.0, 0.0);
        for (b, l) in loads.iter().enumerate() {
            let r = system.kinematics(state, b).r;
            let f_j = l.force_j();
            xx -= r.x * f_j.x;
            yy -= 0.5 * (r.y * f_j.y + r.z * f_j.z);
        }
        (xx / volume, yy / volume)
    };
    let set = |state: &mut State, e: f64, l2: f64| {
        state.box_gradient =
            nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(e, l2 - 1.0, l2 - 1.0));
    };
    let mut out = Vec::with_capacity(stations.len());
    let mut l2 = 1.0;
    for &(strain, dt) in stations {
        system.step_duration_s = dt;
        // Secant on τ_yy(λ2) = 0 from the previous station's λ2.
        let (mut a, mut b) = (l2, l2 - 1e-4 * strain.abs().max(1e-4));
        set(&mut state, strain, a);
        let mut fa = stress(&system, &state).1;
        set(&mut state, strain, b);
        let mut fb = stress(&system, &state).1;
        let scale = {
            set(&mut state, strain.abs().max(1e-3), 1.0);
            stress(&system, &state).0.abs().max(1e-300)
        };
        for _ in 0..60 {
            if fb.abs() <= 1e-13 * scale || fb == fa {
                break;
            }
            let c = b - fb * (b - a) / (fb - fa);
            (a, fa) = (b, fb);
            b = c;
            set(&mut state, strain, b);
            fb = stress(&system, &state).1;
        }
        // NaN counts as not converged.
        let converged = |fb: f64| fb.abs() <= 1e-8 * scale;
        if !converged(fb) {
            // The secant can leave a curved branch: bracket the root by
            // stepping out from the previous λ2, then bisect (Illinois).
            let f = |state: &mut State, x: f64| {
                set(state, strain, x);
                stress(&system, state).1
            };
            let mut bracket = None;
            let mut step = 1e-3;
            while bracket.is_none() && step < 0.5 {
                let (lo, hi) = (l2 - step, l2 + step);
                let (flo, fhi) = (f(&mut state, lo), f(&mut state, hi));
                if flo * fhi <= 0.0 {
                    bracket = Some((lo, flo, hi, fhi));
                }
                step *= 2.0;
            }
            if let Some((mut lo, mut flo, mut hi, mut fhi)) = bracket {
                for _ in 0..200 {
                    let c = hi - fhi * (hi - lo) / (fhi - flo);
                    let fc = f(&mut state, c);
                    (b, fb) = (c, fc);
                    if fc.abs() <= 1e-13 * scale || (hi - lo).abs() < 1e-15 {
                        break;
                    }
                    if fc * fhi < 0.0 {
                        (lo, flo) = (hi, fhi);
                    } else {
                        flo *= 0.5;
                    }
                    (hi, fhi) = (c, fc);
                }
            }
        }
        if !converged(fb) {
            return Err(Error::Solver(format!(
                "periodic uniaxial path: no zero lateral stress at strain {strain} (the lattice may have lost stability)"
            )));
        }
        l2 = b;
        set(&mut state, strain, l2);
        let (xx, _) = stress(&system, &state);
        system.commit(&state);
        out.push(PathSample {
            strain,
            nominal_stress_pa: xx / (1.0 + strain),
            lateral_strain: l2 - 1.0,
        });
    }
    Ok(out)
}
