//! `validate-law` on laws under development: copies of the linear contact
//! bond each with one defect, the way a user validates a law before
//! registering it. Each must get a verdict naming the defect, never an
//! endless run; the two defects that make equilibrium impossible (a
//! reference state that is not stress-free, a negative stiffness) skip the
//! engine checks, naming why.

use nalgebra::Vector3;
use rubberdem::law::linear_contact::LinearContact;
use rubberdem::law::{BondKinematics, BondLaw, BondPhysics, BondResponse, LawParams};
use rubberdem::validate::{validate_law, ValidateOptions, ValidationReport};

#[derive(Clone, Copy, PartialEq, Debug)]
enum Defect {
    /// Shear measured against the global x axis, which does not rotate
    /// with the particles: not objective, and stressed at rest.
    NotObjective,
    /// ks < 0.
    NegativeShear,
    /// The tangent carries an antisymmetric term the forces do not have.
    AsymmetricTangent,
    /// The stored energy is 10 % above the one the forces derive from.
    WrongEnergy,
    /// A history variable counts commits and scales the force.
    HistoryDoesNotRestart,
}

#[derive(Debug)]
struct Broken {
    base: LinearContact,
    defect: Defect,
}

impl BondLaw for Broken {
    fn name(&self) -> &str {
        "broken_linear_contact"
    }

    fn physics(&self, radius: f64, length0: f64) -> BondPhysics {
        let mut p = self.base.physics(radius, length0);
        if self.defect == Defect::NegativeShear {
            p.ks = -p.ks;
        }
        p
    }

    fn is_elastic(&self) -> bool {
        self.defect != Defect::HistoryDoesNotRestart
    }

    fn state_len(&self) -> usize {
        usize::from(self.defect == Defect::HistoryDoesNotRestart)
    }

    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let mut k = *kin;
        if self.defect == Defect::NotObjective {
            k.a = Vector3::x();
        }
        let mut r = self.base.evaluate(phys, &k, state, with_tangent);
        match self.defect {
            Defect::AsymmetricTangent if with_tangent => {
                let kn = phys.kn;
                r.hess[(0, 1)] += 0.3 * kn;
                r.hess[(1, 0)] -= 0.3 * kn;
            }
            Defect::WrongEnergy => r.energy = r.energy.map(|e| 1.1 * e),
            Defect::HistoryDoesNotRestart => {
                let s = 1.0 + state[0];
                r.grad *= s;
                r.hess *= s;
                r.energy = None;
            }
            _ => {}
        }
        r
    }

    fn commit(&self, _phys: &BondPhysics, _kin: &BondKinematics, state: &mut [f64]) {
        if self.defect == Defect::HistoryDoesNotRestart {
            state[0] += 0.1;
        }
    }
}

fn validate(defect: Defect) -> ValidationReport {
    let law = Broken {
        base: LinearContact::new(&LawParams::default()).unwrap(),
        defect,
    };
    let mut o = ValidateOptions::default();
    o.peers = false;
    o.solver_agreement = false;
    validate_law(&law, &o)
}

fn failed(r: &ValidationReport) -> Vec<&str> {
    r.checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name.as_str())
        .collect()
}

#[test]
fn a_law_that_is_not_objective_fails_at_rest_and_skips_the_engine() {
    let r = validate(Defect::NotObjective);
    assert!(!r.passed);
    let f = failed(&r);
    assert!(f.contains(&"reference_equilibrium"), "{f:?}");
    assert!(f.contains(&"objectivity"), "{f:?}");
    let patch = r.check("patch").expect("listed");
    assert!(
        patch.note.contains("not run") && patch.note.contains("reference_equilibrium"),
        "{}",
        patch.note
    );
}

#[test]
fn a_negative_shear_stiffness_is_named_and_skips_the_engine() {
    let r = validate(Defect::NegativeShear);
    assert!(!r.passed);
    let c = r.check("positive_stiffness").expect("listed");
    assert!(!c.passed && c.note.contains("N/m"), "{}", c.note);
    assert!(r
        .check("dynamics")
        .is_some_and(|c| c.note.contains("not run")));
}

#[test]
fn an_asymmetric_tangent_fails_the_tangent_check() {
    let r = validate(Defect::AsymmetricTangent);
    assert!(failed(&r).contains(&"tangent"), "{:?}", failed(&r));
}

#[test]
fn an_energy_that_does_not_match_the_force_fails() {
    let r = validate(Defect::WrongEnergy);
    assert!(failed(&r).contains(&"energy_gradient"), "{:?}", failed(&r));
}

#[test]
fn history_that_does_not_restart_at_commit_fails() {
    let r = validate(Defect::HistoryDoesNotRestart);
    let c = r.check("history_restarts").expect("listed");
    assert!(!c.passed, "{c:?}");
    // The sound law passes the same check (it has no history to restart).
    let sound = validate_law(&LinearContact::new(&LawParams::default()).unwrap(), &{
        let mut o = ValidateOptions::default();
        o.peers = false;
        o.solver_agreement = false;
        o
    });
    assert!(sound.passed, "{:?}", failed(&sound));
}
