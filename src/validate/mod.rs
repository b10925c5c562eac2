//! The suite any bond law must pass before a simulation with it is trusted:
//! balance, objectivity, energy, tangent consistency (of one bond, and of a
//! small cluster through the engine, which is where a multibody term shows), the small-strain patch
//! test on the periodic lattices, two-particle dynamics, agreement of the
//! static and explicit solvers, and (where the law names an equivalent in
//! an established code) the peers. Every check compares with an independent
//! value: a conservation law, a symmetry, a finite difference, a closed form.

mod dynamics;
mod gates;
mod loops;
mod network;

use crate::experiment::{periodic, uniaxial, GripMode, TestParams};
use crate::law::{BondKinematics, BondLaw, ParticleResponse, Vector12};
use crate::physics::LatticeBond;
use crate::solver::dynamics::{DampingKind, DynamicsOptions, Explicit};
use crate::solver::{SolverMethod, SolverOptions, State, System};
use crate::specimen::{Bond, Packing, ParticleId, Specimen, SpecimenParams};
use dynamics::*;
use loops::*;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

pub use crate::verdict::Check;

/// The outcome of the suite for one law.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationReport {
    pub law: String,
    pub passed: bool,
    pub checks: Vec<Check>,
}

impl ValidationReport {
    pub fn passed(&self) -> bool {
        self.passed
    }
    /// The check named `name`, if it ran.
    pub fn check(&self, name: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.name == name)
    }
}

/// What to run (the slow checks can be left out).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct ValidateOptions {
    /// Random cases per pointwise check.
    pub cases: usize,
    /// Run the static-versus-explicit specimen check (seconds).
    pub solver_agreement: bool,
    /// Run the peers the law declares, where installed.
    pub peers: bool,
    pub seed: u64,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions {
            cases: 20,
            solver_agreement: true,
            peers: true,
            seed: 12345,
        }
    }
}

/// Deterministic pseudo-random numbers in [−1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn vec(&mut self, s: f64) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next()) * s
    }
}

const R: f64 = 3e-4;

/// A bond between spheres of radius R in a deformed, rotated state.
#[derive(Clone)]
struct Case {
    r0: Vector3<f64>,
    xi: Vector3<f64>,
    xj: Vector3<f64>,
    qi: UnitQuaternion<f64>,
    qj: UnitQuaternion<f64>,
}

impl Case {
    fn random(g: &mut Lcg, strain: f64, rot: f64) -> Case {
        let l0 = 2.0 * R;
        let r0 = g.vec(1.0).normalize() * l0;
        let xi = g.vec(1e-3);
        Case {
            r0,
            xi,
            xj: xi + r0 + g.vec(strain * l0),
            qi: UnitQuaternion::from_scaled_axis(g.vec(rot)),
            qj: UnitQuaternion::from_scaled_axis(g.vec(rot)),
        }
    }
    /// A bond in a random direction at its reference state (at rest).
    fn at_rest(g: &mut Lcg) -> Case {
        let r0 = g.vec(1.0).normalize() * 2.0 * R;
        Case {
            r0,
            xi: Vector3::zeros(),
            xj: r0,
            qi: UnitQuaternion::identity(),
            qj: UnitQuaternion::identity(),
        }
    }

    fn moved(&self, q: &Vector12) -> Case {
        let v = |k: usize| Vector3::new(q[k], q[k + 1], q[k + 2]);
        Case {
            r0: self.r0,
            xi: self.xi + v(0),
            xj: self.xj + v(6),
            qi: UnitQuaternion::from_scaled_axis(v(3)) * self.qi,
            qj: UnitQuaternion::from_scaled_axis(v(9)) * self.qj,
        }
    }
    fn response(&self, law: &dyn BondLaw, with_tangent: bool) -> ParticleResponse {
        let kin = BondKinematics::new(&self.r0, &self.xi, &self.xj, &self.qi, &self.qj);
        law.particle_response(
            &law.physics(R, self.r0.norm()),
            &kin,
            &vec![0.0; law.state_len()],
            with_tangent,
        )
    }
    fn energy(&self, law: &dyn BondLaw) -> Option<f64> {
        self.response(law, false).energy
    }
}

fn check(name: &str, value: f64, tolerance: f64, note: impl Into<String>) -> Check {
    Check::measured(name, value, tolerance, note)
}

fn skipped(name: &str, note: impl Into<String>) -> Check {
    Check::skipped(name, note)
}

/// Unknowns scaled so that translations (in units of R) and rotations (rad)
/// are comparable in finite differences.
fn scale(k: usize) -> f64 {
    if k % 6 < 3 {
        R
    } else {
        1.0
    }
}

fn balance(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    let mut worst = 0.0f64;
    for _ in 0..cases {
        let c = Case::random(g, 0.05, 1.0);
        let r = c.response(law, false);
        let f = r.force_i().norm().max(r.force_j().norm()).max(1e-300);
        let m = c.xi.cross(&r.force_i()) + c.xj.cross(&r.force_j()) + r.torque_i() + r.torque_j();
        worst = worst
            .max((r.force_i() + r.force_j()).norm() / f)
            .max(m.norm() / (f * c.r0.norm()));
    }
    check(
        "balance",
        worst,
        1e-10,
        "max |f_i + f_j|/|f| and |moment about the origin|/(|f| L0) over random states",
    )
}

/// The explicit step's force path ([`BondLaw::loads`], and
/// [`BondLaw::loads_batch`] over a run of all the cases) must give the
/// forces and torques of the full response, which the statics use: a law
/// that overrides either with a closed form is held to its own energy's
/// gradient. Value: the largest difference over the largest load.
fn force_paths(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    use crate::law::{BondLoad, BondRun};
    let cases: Vec<Case> = (0..cases.max(1))
        .map(|_| Case::random(g, 0.05, 1.0))
        .collect();
    let history = vec![0.0; law.state_len() * cases.len()];
    let phys: Vec<_> = cases.iter().map(|c| law.physics(R, c.r0.norm())).collect();
    let ends: Vec<[u32; 2]> = (0..cases.len() as u32)
        .map(|k| [2 * k, 2 * k + 1])
        .collect();
    let r0: Vec<Vector3<f64>> = cases.iter().map(|c| c.r0).collect();
    let n0: Vec<Vector3<f64>> = r0.iter().map(|r| r.normalize()).collect();
    let u: Vec<Vector3<f64>> = cases.iter().flat_map(|c| [c.xi, c.xj - c.r0]).collect();
    let q: Vec<UnitQuaternion<f64>> = cases.iter().flat_map(|c| [c.qi, c.qj]).collect();
    let run = BondRun {
        ends: &ends,
        r0: &r0,
        n0: &n0,
        u: &u,
        q: &q,
        box_gradient: None,
        dt: 0.0,
    };
    let mut batch = vec![BondLoad::default(); cases.len()];
    law.loads_batch(&phys, &run, &history, &mut batch);
    let mut worst = 0.0f64;
    for (k, c) in cases.iter().enumerate() {
        let full = c.response(law, false);
        let kin = BondKinematics::new(&c.r0, &c.xi, &c.xj, &c.qi, &c.qj);
        let single = law.loads(&phys[k], &kin, &history[..law.state_len()]);
        let scale = full
            .force_i()
            .norm()
            .max(full.torque_i().norm() / R)
            .max(1e-300);
        for load in [&single, &batch[k]] {
            let d = (load.force_i - full.force_i())
                .norm()
                .max((load.force_j() - full.force_j()).norm())
                .max((load.torque_i - full.torque_i()).norm() / R)
                .max((load.torque_j - full.torque_j()).norm() / R);
            worst = worst.max(if d.is_finite() {
                d / scale
            } else {
                f64::INFINITY
            });
        }
    }
    check(
        "force_paths",
        worst,
        1e-12,
        "the explicit step's loads (bond by bond and in a run) against the full response's forces and torques, over random states",
    )
}

fn objectivity(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    let mut worst = 0.0f64;
    for _ in 0..cases {
        let c = Case::random(g, 0.05, 0.5);
        let rot = UnitQuaternion::from_scaled_axis(
            g.vec(1.0).normalize() * std::f64::consts::FRAC_PI_2 * g.next().abs(),
        );
        let shift = g.vec(1e-2);
        let moved = Case {
            r0: c.r0,
            xi: rot * c.xi + shift,
            xj: rot * c.xj + shift,
            qi: rot * c.qi,
            qj: rot * c.qj,
        };
        let (a, b) = (c.response(law, false), moved.response(law, false));
        let f = a.force_i().norm().max(1e-300);
        worst = worst
            .max((rot * a.force_i() - b.force_i()).norm() / f)
            .max((rot * a.torque_i() - b.torque_i()).norm() / (f * c.r0.norm()))
            .max((a.force_i().norm() - b.force_i().norm()).abs() / f);
        // A rigid motion of the reference state carries no force.
        let rigid = Case {
            r0: c.r0,
            xi: shift,
            xj: shift + rot * c.r0,
            qi: rot,
            qj: rot,
        };
        let r = rigid.response(law, false);
        let kn = law.physics(R, c.r0.norm()).kn;
        worst = worst.max(r.force_i().norm() / (1e-2 * kn * c.r0.norm()));
    }
    check("objectivity", worst, 1e-9, "rotations up to 90° about random axes: rotated forces and torques, unchanged magnitudes; rigid motion from the reference gives no force")
}

fn energy(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Vec<Check> {
    let mut out = Vec::new();
    if law.is_elastic() {
        let (mut loop_err, mut grad_err, mut kinks, mut raw_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for _ in 0..cases.min(8) {
            let c = Case::random(g, 0.05, 0.5);
            let path = LoopPath::random(c.clone(), g);
            let (w, bound, raw) = loop_defect(law, &path);
            loop_err = loop_err.max(w.abs());
            kinks = kinks.max(bound);
            raw_max = raw_max.max(raw.abs());
            let r = c.response(law, false);
            let gmax = (0..12)
                .map(|k| (r.grad[k] * scale(k)).abs())
                .fold(0.0, f64::max);
            let h = 1e-5;
            for a in 0..12 {
                let mut e = Vector12::zeros();
                e[a] = h * scale(a);
                let (ep, em) = (c.moved(&e).energy(law), c.moved(&(-e)).energy(law));
                let fd = match (ep, em) {
                    (Some(p), Some(m)) => (p - m) / (2.0 * h),
                    _ => f64::NAN,
                };
                grad_err = grad_err.max((fd - r.grad[a] * scale(a)).abs() / gmax.max(1e-300));
            }
        }
        out.push(check(
            "energy_loop",
            loop_err,
            1e-10,
            format!(
                "|work of the bond forces around random closed loops| / Σ|increments|{}",
                if kinks > 1e-10 {
                    format!(" beyond a kink's quadrature error (bound up to {kinks:.1e}; raw work up to {raw_max:.1e})")
                } else {
                    format!(" (raw work up to {raw_max:.1e})")
                }
            ),
        ));
        out.push(check(
            "energy_gradient",
            grad_err,
            1e-7,
            "forces and torques vs central differences of the energy",
        ));
    } else {
        let (mut worst, mut kinks, mut raw_max) = (0.0f64, 0.0f64, f64::NEG_INFINITY);
        for _ in 0..cases.min(8) {
            let c = Case::random(g, 0.05, 0.5);
            let (w, bound, raw) = loop_defect(law, &LoopPath::random(c, g));
            // The work done *on* the bond (−work of its forces) must be ≥ 0.
            worst = worst.max(w);
            kinks = kinks.max(bound);
            raw_max = raw_max.max(raw);
        }
        out.push(check(
            "passivity",
            worst,
            1e-10,
            format!(
                "work of the bond forces around random closed loops must be <= 0 (energy dissipated >= 0){}",
                if kinks > 1e-10 {
                    format!(", beyond a kink's quadrature error (bound up to {kinks:.1e}; largest raw work {raw_max:.1e})")
                } else {
                    format!(" (largest raw work {raw_max:.1e})")
                }
            ),
        ));
    }
    out
}

fn tangent(law: &dyn BondLaw, g: &mut Lcg, cases: usize) -> Check {
    let mut worst = 0.0f64;
    let elastic = law.is_elastic();
    for _ in 0..cases.min(10) {
        let c = Case::random(g, 0.05, 0.6);
        let r = c.response(law, true);
        let hmax = (0..144)
            .map(|k| (r.hess[k] * scale(k % 12) * scale(k / 12)).abs())
            .fold(0.0, f64::max);
        let h = 1e-4;
        for a in 0..12 {
            let mut e = Vector12::zeros();
            e[a] = h * scale(a);
            for b in 0..12 {
                // Elastic laws: second differences of the energy (exact in the
                // chart). Others: differences of the force along translations.
                let fd = if elastic {
                    let mut f = Vector12::zeros();
                    f[b] = h * scale(b);
                    let en = |x: Vector12| c.moved(&x).energy(law).unwrap_or(f64::NAN);
                    (en(e + f) - en(e - f) - en(f - e) + en(-e - f)) / (4.0 * h * h)
                } else if b % 6 < 3 {
                    let mut f = Vector12::zeros();
                    f[b] = h * scale(b);
                    (c.moved(&f).response(law, false).grad[a]
                        - c.moved(&(-f)).response(law, false).grad[a])
                        * scale(a)
                        / (2.0 * h)
                } else {
                    continue;
                };
                let an = r.hess[(a, b)] * scale(a) * scale(b);
                worst = worst.max((fd - an).abs() / hmax.max(1e-300));
            }
        }
    }
    check(
        "tangent",
        worst,
        1e-6,
        "tangent vs finite differences (of the energy for elastic laws)",
    )
}

fn patch(law: &dyn BondLaw) -> Check {
    let mut worst = 0.0f64;
    let mut note = String::new();
    for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc] {
        let sp = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let (c11, c12, c44) = LatticeBond::of(law, &sp)
            .cubic(packing, packing.lattice_constant(sp.radius_m))
            .expect("cubic");
        match periodic::run(&sp, law, 2) {
            Ok(r) => {
                let c = r.stiffness.voigt;
                worst = worst
                    .max((c[(0, 0)] - c11).abs() / c11)
                    .max((c[(0, 1)] - c12).abs() / c11)
                    .max((c[(3, 3)] - c44).abs() / c11);
            }
            Err(e) => {
                worst = f64::INFINITY;
                note = format!("{packing}: {e}; ");
            }
        }
    }
    check("patch", worst, 1e-8, format!("{note}periodic SC, BCC, FCC stiffness vs the Cauchy–Born closed form from the law's small-strain kn, ks (and star term)"))
}

/// Explicit dynamics against statics on the 3 mm BCC cube at 0.5 %.
pub fn solver_agreement(law: &dyn BondLaw) -> Check {
    let s = match Specimen::build(&SpecimenParams {
        length_m: 3e-3,
        width_m: 3e-3,
        ..SpecimenParams::default()
    }) {
        Ok(s) => s,
        Err(e) => return check("solver_agreement", f64::INFINITY, 5e-3, e.to_string()),
    };
    let t = TestParams {
        strain: 0.005,
        steps: 1,
        unload: false,
        grips: GripMode::Clamped,
        measurement_sphere_diameter_m: 2e-3,
        breakpoints: Vec::new(),
        strain_rate_per_s: 0.0,
    };
    let ex = SolverOptions {
        method: SolverMethod::Explicit,
        dynamics: DynamicsOptions {
            // A law with history remembers the explicit load path's dynamic
            // overshoot (a Mullins bond at d = 0.3: 0.64 % softer at
            // 0.05 m/s, 0.15 % at 0.01 m/s); the check is of the
            // quasi-static equilibrium, so such laws are loaded 5× slower.
            grip_velocity_m_per_s: if law.state_len() > 0 { 0.01 } else { 0.05 },
            // The budget of this case: a sound law relaxes the 3 mm cube in
            // ~5e4 steps; 20× that is a failed check, not an hour's wait.
            max_steps: 1_000_000,
            ..DynamicsOptions::default()
        },
        ..SolverOptions::default()
    };
    match (
        uniaxial::run(&s, law, &t, &SolverOptions::default()),
        uniaxial::run(&s, law, &t, &ex),
    ) {
        (Ok(a), Ok(b)) => {
            let (a, b) = (a.result.summary, b.result.summary);
            let v = ((a.young_modulus_pa - b.young_modulus_pa) / a.young_modulus_pa)
                .abs()
                // ν relative, but not below 0.1 (a lattice with kn = ks has ν = 0).
                .max(((a.poisson_ratio - b.poisson_ratio) / a.poisson_ratio.abs().max(0.1)).abs());
            check(
                "solver_agreement",
                v,
                5e-3,
                format!(
                    "BCC 3 mm cube at 0.5 %: static E {:.5e} ν {:.5}, explicit E {:.5e} ν {:.5}",
                    a.young_modulus_pa, a.poisson_ratio, b.young_modulus_pa, b.poisson_ratio
                ),
            )
        }
        (Err(e), _) | (_, Err(e)) => check("solver_agreement", f64::INFINITY, 5e-3, e.to_string()),
    }
}

/// Builds the law's declared equivalents in the installed peers. (The E
/// and ν crosscheck of a whole specimen is the crosscheck harness's job.)
fn peers(law: &dyn BondLaw) -> Vec<Check> {
    let eq = crate::law::PeerModel::of(law);
    if eq.is_empty() {
        return vec![skipped(
            "peers",
            "the law declares no LAMMPS or YADE equivalent",
        )];
    }
    let spec = match Specimen::build(&SpecimenParams {
        length_m: 3e-3,
        width_m: 3e-3,
        ..SpecimenParams::default()
    }) {
        Ok(s) => s,
        Err(e) => return vec![check("peers", f64::INFINITY, 0.0, e.to_string())],
    };
    let mut out = Vec::new();
    // E and ν of a gripped cube in each installed equivalent.
    let mut exp = crate::io::Experiment {
        specimen: spec.params.clone(),
        ..crate::io::Experiment::default()
    };
    exp.test.strain = 1e-3;
    exp.test.steps = 1;
    exp.test.measurement_sphere_diameter_m = 2e-3;
    match crate::crosscheck::run_with_law(&exp, law, 0.01, std::time::Duration::from_secs(600)) {
        Ok(t) => {
            let compared = |r: &&crate::crosscheck::Row| {
                r.status != "reference" && !r.status.starts_with("theory")
            };
            for r in t.rows.iter().filter(compared) {
                let name = format!("crosscheck {}", r.code);
                out.push(if r.status.starts_with("not installed") {
                    skipped(&name, r.status.clone())
                } else {
                    let v = r
                        .rel_diff_e
                        .unwrap_or(f64::INFINITY)
                        .abs()
                        .max(r.rel_diff_nu.unwrap_or(f64::INFINITY).abs());
                    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.6e}"));
                    check(
                        &name,
                        v,
                        0.01,
                        format!(
                            "{}: E {} Pa, ν {} ({})",
                            r.case,
                            f(r.young_modulus_pa),
                            f(r.poisson_ratio),
                            r.status
                        ),
                    )
                });
            }
        }
        Err(e) => out.push(check("crosscheck", f64::INFINITY, 0.01, e.to_string())),
    }
    for model in eq {
        let cname = format!("peer_{}", model.id());
        out.push(match crate::peers::check_equivalent(model, &spec, law) {
            None if crate::peers::installed(model).is_none() => skipped(
                &cname,
                format!("not installed: {}", crate::peers::install_hint(model)),
            ),
            None => skipped(
                &cname,
                "no bond-level check for this model: the crosscheck rows above compare its E and ν",
            ),
            Some(Ok((v, note))) => check(&cname, v, 1e-12, note),
            Some(Err(e)) => check(&cname, f64::INFINITY, 1e-12, e.to_string()),
        });
    }
    out
}

/// Runs the suite on `law`.
pub fn validate_law(law: &dyn BondLaw, options: &ValidateOptions) -> ValidationReport {
    validate_law_observed(law, options, &mut |_| {})
}

/// [`validate_law`], calling `observer` with each check as it completes
/// (the CLI prints them: progress on a law under development). The cheap
/// per-bond checks run first; if the reference configuration is not in
/// equilibrium or the bond's stiffness is not positive, the checks that
/// drive the engine (which could not converge, or would run to their step
/// budget) are skipped naming that failure, so a verdict always comes in
/// seconds. Every engine check has a step budget derived from its case.
pub fn validate_law_observed(
    law: &dyn BondLaw,
    options: &ValidateOptions,
    observer: &mut dyn FnMut(&Check),
) -> ValidationReport {
    let mut g = Lcg(options.seed);
    let mut checks: Vec<Check> = Vec::new();
    let mut add = |c: Check, checks: &mut Vec<Check>| {
        observer(&c);
        checks.push(c);
    };
    for c in [
        gates::reference_equilibrium(law, &mut g, options.cases),
        gates::positive_stiffness(law, &mut g, options.cases),
        balance(law, &mut g, options.cases),
        force_paths(law, &mut g, options.cases),
        objectivity(law, &mut g, options.cases),
    ] {
        add(c, &mut checks);
    }
    for c in energy(law, &mut g, options.cases) {
        add(c, &mut checks);
    }
    add(tangent(law, &mut g, options.cases), &mut checks);
    add(
        gates::history_restarts(law, &mut g, options.cases),
        &mut checks,
    );
    let gate: Vec<String> = checks
        .iter()
        .filter(|c| {
            !c.passed && ["reference_equilibrium", "positive_stiffness"].contains(&c.name.as_str())
        })
        .map(|c| format!("{} failed: {}", c.name, c.note))
        .collect();
    let engine: [(&str, &dyn Fn() -> Vec<Check>); 5] = [
        ("network", &|| {
            network::checks(law, &mut Lcg(options.seed ^ 0x9e37))
        }),
        ("patch", &|| vec![patch(law)]),
        ("dynamics", &|| dynamics(law)),
        ("solver_agreement", &|| {
            vec![if options.solver_agreement {
                solver_agreement(law)
            } else {
                skipped("solver_agreement", "left out by the options")
            }]
        }),
        ("peers", &|| {
            if options.peers {
                peers(law)
            } else {
                vec![skipped("peers", "left out by the options")]
            }
        }),
    ];
    for (name, run) in engine {
        if gate.is_empty() {
            for c in run() {
                add(c, &mut checks);
            }
        } else {
            add(
                Check {
                    // Not run is not passed: the verdict stays "failed".
                    passed: false,
                    ..Check::skipped(
                        name,
                        format!(
                            "not run: the engine cannot test a law whose per-bond checks fail ({})",
                            gate.join("; ")
                        ),
                    )
                },
                &mut checks,
            );
        }
    }
    let passed = checks.iter().all(|c| c.passed);
    ValidationReport {
        law: law.name().to_string(),
        passed,
        checks,
    }
}
