//! The validation suite: every registered law passes; deliberately broken
//! laws fail the check that targets their defect.

use nalgebra::Vector3;
use rubberdem::law::{
    self, linear_contact::LinearContact, BondKinematics, BondLaw, BondPhysics, BondResponse,
    LawParams,
};
use rubberdem::validate::{validate_law, ValidateOptions, ValidationReport};

fn quick() -> ValidateOptions {
    let mut o = ValidateOptions::default();
    o.solver_agreement = false;
    o.peers = false;
    o
}

fn failures(r: &ValidationReport) -> Vec<&rubberdem::validate::Check> {
    r.checks.iter().filter(|c| !c.passed).collect()
}

#[test]
fn every_registered_law_passes_at_its_defaults() {
    for entry in law::REGISTRY {
        let law = law::build(&LawParams {
            name: entry.name.into(),
            ..LawParams::default()
        })
        .unwrap();
        let mut o = ValidateOptions::default();
        o.peers = false; // the peers run in the crosscheck feature's tests
        let r = validate_law(law.as_ref(), &o);
        assert!(r.passed(), "{}: {:#?}", entry.name, failures(&r));
    }
}

/// At working parameters the extensions' effects are on (most are the
/// linear bond at their defaults). The one expected failure is a finding,
/// not a tolerance: LAMMPS's bpm/spring volume/factor force is not the
/// gradient of an energy, so a closed loop of a bonded cluster does work.
#[test]
fn every_registered_law_passes_at_its_working_parameters() {
    for entry in law::REGISTRY {
        let lp = entry.working_params();
        assert_eq!(lp.parameters.len(), entry.parameters.len());
        let law = law::build(&lp).unwrap();
        let mut o = ValidateOptions::default();
        o.peers = false;
        let r = validate_law(law.as_ref(), &o);
        let failed: Vec<&str> = failures(&r).iter().map(|c| c.name.as_str()).collect();
        if entry.name == "volume_factor_bond" {
            assert_eq!(failed, ["network_loop"], "{:#?}", failures(&r));
            let c = r.check("network_loop").unwrap();
            assert!(c.value > 1e-6, "{c:?}");
        } else {
            assert!(
                failed.is_empty(),
                "{} at {:?}: {:#?}",
                entry.name,
                lp.parameters,
                failures(&r)
            );
        }
    }
}

#[test]
fn a_nonlinear_law_passes_with_its_nonlinearity_on() {
    let mut lp = LawParams {
        name: "cubic_normal".into(),
        ..LawParams::default()
    };
    lp.parameters.insert("alpha".into(), 5.0);
    let law = law::build(&lp).unwrap();
    let r = validate_law(law.as_ref(), &quick());
    assert!(
        r.passed(),
        "{:#?}",
        r.checks.iter().filter(|c| !c.passed).collect::<Vec<_>>()
    );
}

/// A linear contact bond with one defect, named by `kind`.
#[derive(Debug)]
struct Broken {
    inner: LinearContact,
    kind: &'static str,
}

impl BondLaw for Broken {
    fn name(&self) -> &str {
        self.kind
    }
    fn physics(&self, radius: f64, length0: f64) -> BondPhysics {
        self.inner.physics(radius, length0)
    }
    fn is_elastic(&self) -> bool {
        self.kind != "energy_injecting"
    }
    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        match self.kind {
            // Shear force with the wrong sign; energy and tangent intact.
            "shear_sign" => {
                let full = self.inner.evaluate(phys, kin, state, with_tangent);
                let normal_only =
                    self.inner
                        .evaluate(&BondPhysics { ks: 0.0, ..*phys }, kin, state, false);
                let mut r = full;
                r.grad = 2.0 * normal_only.grad - full.grad;
                r
            }
            // The shear spring ignores particle rotation: no torque.
            "rotation_blind" => {
                let mut r = self.inner.evaluate(phys, kin, state, with_tangent);
                for k in 3..6 {
                    r.grad[k] = 0.0;
                }
                r
            }
            // Shear measured against a reference direction that is never
            // rotated (the lab's copy of n0, here x).
            "non_objective" => {
                let k = BondKinematics {
                    a: Vector3::x(),
                    ..*kin
                };
                let mut r = self.inner.evaluate(phys, &k, state, with_tangent);
                // The lab direction does not turn with the particles.
                for a in 3..6 {
                    r.grad[a] = 0.0;
                    for b in 0..6 {
                        r.hess[(a, b)] = 0.0;
                        r.hess[(b, a)] = 0.0;
                    }
                }
                r
            }
            // A non-conservative "damper" force that circulates work in.
            "energy_injecting" => {
                let mut r = self.inner.evaluate(phys, kin, state, with_tangent);
                let curl = 0.3 * phys.kn * Vector3::z().cross(&kin.r);
                for k in 0..3 {
                    r.grad[k] -= curl[k];
                }
                r.energy = None;
                r
            }
            // One wrong tangent entry, zero in the undeformed state.
            "wrong_tangent" => {
                let mut r = self.inner.evaluate(phys, kin, state, with_tangent);
                let stretch = kin.r.norm() - phys.length0;
                r.hess[(0, 1)] += 50.0 * phys.kn * stretch / phys.length0;
                r.hess[(1, 0)] += 50.0 * phys.kn * stretch / phys.length0;
                r
            }
            _ => unreachable!(),
        }
    }
}

fn broken(kind: &'static str) -> ValidationReport {
    let law = Broken {
        inner: LinearContact::new(&LawParams::default()).unwrap(),
        kind,
    };
    validate_law(&law, &quick())
}

fn failed(r: &ValidationReport) -> Vec<String> {
    r.checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name.clone())
        .collect()
}

#[test]
fn shear_sign_error_is_caught_by_the_energy_gradient_check() {
    let r = broken("shear_sign");
    let f = failed(&r);
    assert!(f.contains(&"energy_gradient".to_string()), "{f:?}");
    // Forces still balance, are objective and derive from *a* potential, and
    // the patch test uses the (correct) Hessian at the reference. (The
    // chart tangent mixes in the gradient, so it fails too.)
    for ok in ["balance", "objectivity", "energy_loop", "patch"] {
        assert!(r.check(ok).unwrap().passed, "{ok} should pass: {f:?}");
    }
}

#[test]
fn rotation_blind_shear_is_caught_by_the_balance_check() {
    let r = broken("rotation_blind");
    let f = failed(&r);
    assert!(f.contains(&"balance".to_string()), "{f:?}");
    for ok in ["objectivity", "patch"] {
        assert!(r.check(ok).unwrap().passed, "{ok} should pass: {f:?}");
    }
}

#[test]
fn unrotated_reference_direction_is_caught_by_the_objectivity_check() {
    let r = broken("non_objective");
    let f = failed(&r);
    assert!(f.contains(&"objectivity".to_string()), "{f:?}");
    // It is still a potential of r alone: closed loops do no work and the
    // tangent is its Hessian. (Not rotation-invariant, so by Noether the
    // pair's moment does not vanish either: balance fails too.)
    for ok in ["energy_loop", "energy_gradient", "tangent"] {
        assert!(r.check(ok).unwrap().passed, "{ok} should pass: {f:?}");
    }
}

#[test]
fn energy_injecting_force_is_caught_by_the_passivity_check() {
    let r = broken("energy_injecting");
    let f = failed(&r);
    assert!(f.contains(&"passivity".to_string()), "{f:?}");
    assert!(r.check("balance").is_some());
}

#[test]
fn wrong_tangent_entry_is_caught_by_the_tangent_checks_only() {
    // The one bond's tangent and the cluster's assembled tangent both see
    // it; forces, energy and symmetry checks do not.
    let r = broken("wrong_tangent");
    let f = failed(&r);
    assert_eq!(
        f,
        vec!["tangent".to_string(), "network_tangent".to_string()],
        "{:#?}",
        r.checks
    );
}
