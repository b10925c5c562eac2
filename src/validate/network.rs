//! The checks of the suite on a small bonded cluster, through the engine
//! (`System`) rather than one bond: what a multibody (star) term must pass
//! and a per-bond check cannot see, and the engine's own summation for any
//! law. A two-cell BCC cluster is deformed and rotated at random; every
//! check compares with a symmetry, a finite difference or a closed loop.

use super::{check, skipped, Check, Lcg};
use crate::law::BondLaw;
use crate::solver::{State, System};
use crate::specimen::{Specimen, SpecimenParams};
use nalgebra::{DVector, UnitQuaternion, Vector3};

const R: f64 = super::R;

fn cluster() -> Specimen {
    Specimen::build(&SpecimenParams {
        radius_m: R,
        // The smallest cube allowed (two cells and a diameter): surface and
        // bulk particles.
        length_m: 2.0 * 4.0 * R / 3f64.sqrt() + 2.2 * R,
        width_m: 2.0 * 4.0 * R / 3f64.sqrt() + 2.2 * R,
        ..SpecimenParams::default()
    })
    .expect("the validation cluster is valid")
}

/// A random state: displacements of `strain` × L0, rotations up to `rot`.
fn random_state(g: &mut Lcg, n: usize, strain: f64, rot: f64) -> State {
    let mut s = State::reference(n);
    for p in 0..n {
        s.u[p] = g.vec(strain * 2.0 * R);
        s.q[p] = UnitQuaternion::from_scaled_axis(g.vec(rot));
    }
    s
}

/// `state` moved by q (6 per particle, incremental rotations).
fn moved(state: &State, q: &DVector<f64>) -> State {
    let mut s = state.clone();
    for p in 0..s.u.len() {
        s.u[p] += Vector3::new(q[6 * p], q[6 * p + 1], q[6 * p + 2]);
        let w = Vector3::new(q[6 * p + 3], q[6 * p + 4], q[6 * p + 5]);
        s.q[p] = UnitQuaternion::from_scaled_axis(w) * s.q[p];
    }
    s
}

/// ∂E/∂q of the whole cluster (minus the particles' forces and torques),
/// with rotations in units of R so both halves are comparable.
fn gradient(system: &System, state: &State) -> DVector<f64> {
    let loads = system.particle_loads(&system.bond_loads(state));
    let mut g = DVector::zeros(6 * loads.len());
    for (p, (f, t)) in loads.iter().enumerate() {
        for a in 0..3 {
            g[6 * p + a] = -f[a];
            g[6 * p + 3 + a] = -t[a] / R;
        }
    }
    g
}

fn scaled(k: usize) -> f64 {
    if k % 6 < 3 {
        1.0
    } else {
        R
    }
}

/// The network checks of `law` (seeded by `g`).
pub fn checks(law: &dyn BondLaw, g: &mut Lcg) -> Vec<Check> {
    let sp = cluster();
    let n = sp.len();
    let system = System::new(&sp, law);
    let star = law.star_term().is_some();
    let states: Vec<State> = (0..3).map(|_| random_state(g, n, 0.02, 0.3)).collect();

    // Balance: net force and net moment of all internal forces vanish.
    let mut bal = 0.0f64;
    for s in &states {
        let loads = system.particle_loads(&system.bond_loads(s));
        let (mut f, mut m, mut scale) = (Vector3::zeros(), Vector3::zeros(), 0.0f64);
        for (p, (fp, tp)) in loads.iter().enumerate() {
            let x = sp.positions[p] + s.u[p];
            f += fp;
            m += x.cross(fp) + tp;
            scale = scale.max(fp.norm());
        }
        bal = bal.max(f.norm() / scale).max(m.norm() / (scale * 2.0 * R));
    }
    let mut out = vec![check(
        "network_balance",
        bal,
        1e-10,
        "BCC cluster in random states: |Σ f| / max|f| and |Σ (x × f + t)| / (max|f| L0)",
    )];

    // Objectivity: a rigid rotation of the deformed cluster rotates every
    // force and torque and leaves the energy alone.
    let mut obj = 0.0f64;
    for s in &states {
        let rot = UnitQuaternion::from_scaled_axis(g.vec(1.0).normalize() * 1.2);
        let mut r = s.clone();
        for p in 0..n {
            let x = rot * (sp.positions[p] + s.u[p]);
            r.u[p] = x - sp.positions[p];
            r.q[p] = rot * s.q[p];
        }
        let (a, b) = (
            system.particle_loads(&system.bond_loads(s)),
            system.particle_loads(&system.bond_loads(&r)),
        );
        let scale = a.iter().map(|(f, _)| f.norm()).fold(0.0, f64::max);
        for ((fa, ta), (fb, tb)) in a.iter().zip(&b) {
            obj = obj
                .max((rot * fa - fb).norm() / scale)
                .max((rot * ta - tb).norm() / (scale * 2.0 * R));
        }
        if let (Some(ea), Some(eb)) = (system.energy(s), system.energy(&r)) {
            obj = obj.max((ea - eb).abs() / ea.abs().max(1e-300));
        }
    }
    out.push(check(
        "network_objectivity",
        obj,
        1e-9,
        "BCC cluster: a rigid rotation by 1.2 rad of a deformed state rotates forces and torques, keeps the energy",
    ));

    // Gradient: the forces are minus the energy's derivative (laws with an
    // energy), by central differences of the cluster's total energy.
    let s0 = &states[0];
    let g0 = gradient(&system, s0);
    let gmax = g0.amax().max(1e-300);
    let h = 1e-7 * 2.0 * R;
    if system.energy(s0).is_some() {
        let mut worst = 0.0f64;
        for k in 0..6 * n {
            let mut e = DVector::zeros(6 * n);
            e[k] = h / scaled(k);
            let (p, m) = (
                system.energy(&moved(s0, &e)),
                system.energy(&moved(s0, &(-&e))),
            );
            let fd = (p.unwrap_or(f64::NAN) - m.unwrap_or(f64::NAN)) / (2.0 * h);
            worst = worst.max((fd - g0[k]).abs() / gmax);
        }
        out.push(check(
            "network_gradient",
            worst,
            1e-6,
            "BCC cluster: forces and torques vs central differences of the total energy",
        ));
    } else {
        out.push(skipped(
            "network_gradient",
            "the law has no energy (a force law)",
        ));
    }

    // Tangent: the assembled Jacobian (bonds and star coupling, exact) vs
    // central differences of the forces, both scaled (rotations × R).
    // Differences along a translation are exact in any chart; along a
    // rotation the chart itself turns, which adds an antisymmetric part to
    // the rotation–rotation block: there the symmetric parts are compared.
    let k = system.dense_tangent(s0, true);
    let nd = 6 * n;
    let ks = nalgebra::DMatrix::from_fn(nd, nd, |r, c| k[(r, c)] / (scaled(r) * scaled(c)));
    let mut fd = nalgebra::DMatrix::<f64>::zeros(nd, nd);
    for c in 0..nd {
        let mut e = DVector::zeros(nd);
        e[c] = h / scaled(c);
        let col =
            (gradient(&system, &moved(s0, &e)) - gradient(&system, &moved(s0, &(-&e)))) / (2.0 * h);
        fd.set_column(c, &col);
    }
    let kmax = ks.amax().max(1e-300);
    let rot = |k: usize| k % 6 >= 3;
    let mut worst = 0.0f64;
    for r in 0..nd {
        for c in 0..nd {
            let d = if rot(r) && rot(c) {
                0.5 * ((fd[(r, c)] + fd[(c, r)]) - (ks[(r, c)] + ks[(c, r)]))
            } else {
                fd[(r, c)] - ks[(r, c)]
            };
            worst = worst.max(d.abs() / kmax);
        }
    }
    let asym = (&ks - ks.transpose()).amax() / kmax;
    out.push(check(
        "network_tangent",
        worst,
        1e-6,
        format!("BCC cluster: assembled tangent (bonds + star coupling) vs central differences of the forces; asymmetry |K − Kᵀ|/|K| = {asym:.2e}"),
    ));

    // Closed loops: a star term must not let a cycle of deformation extract
    // work. Each particle moves on its own closed curve; the work of the
    // internal forces is integrated by the midpoint rule (spectrally
    // accurate for a smooth periodic integrand): zero for an energy.
    if star {
        let (w, scale) = cluster_loop(&system, g);
        out.push(check(
            "network_loop",
            w.abs() / scale,
            1e-8,
            format!("BCC cluster: |work of the internal forces around a closed loop| / Σ|increments| = {:.2e} (an energy gives 0)", w.abs() / scale),
        ));
    } else {
        out.push(skipped(
            "network_loop",
            "no star term: the two-particle loop covers the law",
        ));
    }
    out
}

/// Work of the internal forces around one closed loop of the whole
/// cluster, and Σ |increments| as its scale.
fn cluster_loop(system: &System, g: &mut Lcg) -> (f64, f64) {
    let n = system.specimen.len();
    let a: Vec<Vector3<f64>> = (0..n).map(|_| g.vec(0.01 * 2.0 * R)).collect();
    let b: Vec<Vector3<f64>> = (0..n).map(|_| g.vec(0.01 * 2.0 * R)).collect();
    let steps = 400;
    let tau = 2.0 * std::f64::consts::PI;
    let (mut work, mut scale) = (0.0, 0.0);
    for k in 0..steps {
        let t = tau * (k as f64 + 0.5) / steps as f64;
        let mut s = State::reference(n);
        for p in 0..n {
            s.u[p] = a[p] * t.sin() + b[p] * (1.0 - t.cos());
        }
        let loads = system.particle_loads(&system.bond_loads(&s));
        let dw: f64 = (0..n)
            .map(|p| loads[p].0.dot(&(a[p] * t.cos() + b[p] * t.sin())))
            .sum::<f64>()
            * tau
            / steps as f64;
        work += dw;
        scale += dw.abs();
    }
    (work, scale)
}
