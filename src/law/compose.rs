//! Laws composed from parts, as MercuryDPM composes an interaction from
//! normal, friction and adhesive laws: every shipped extension is the
//! paper's linear contact bond (the base: kn, ks from eq. 1, its finite-
//! strain kinematics) plus one [`Part`] that changes its response: a normal
//! spring term (cubic, bilinear, elastoplastic), a whole-bond modifier of
//! the bond's energy (softening, Mullins damage) or force history
//! (Maxwell), or a multibody star term (volumetric). [`Composed`] is the
//! law; a new extension is one part in one file and one registry line.

use super::contract::{BondKinematics, BondLaw, BondPhysics, BondResponse, PeerModel};
use super::linear_contact::LinearContact;
use super::params::LawParams;
use super::star::StarTerm;
use crate::error::Result;

/// What a part changes in the linear contact bond. Every method but
/// [`Part::apply`] has the linear bond's own answer as its default.
pub trait Part: Send + Sync + std::fmt::Debug {
    /// Whether the composed law derives from an energy.
    fn is_elastic(&self) -> bool {
        true
    }

    /// History variables per bond.
    fn state_len(&self) -> usize {
        0
    }

    /// The bond's response, from the linear contact bond's response `base`
    /// in the same state (its tangent filled if `with_tangent`).
    fn apply(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        base: BondResponse,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse;

    /// Updates the history once a state has converged; `base` is the
    /// linear bond's response there (no tangent).
    fn commit(
        &self,
        _phys: &BondPhysics,
        _kin: &BondKinematics,
        _base: &BondResponse,
        _state: &mut [f64],
    ) {
    }

    /// Small-strain normal and shear stiffness of the composed bond.
    fn small_strain_stiffness(&self, phys: &BondPhysics) -> (f64, f64) {
        (phys.kn, phys.ks)
    }

    /// The peers' equivalents of the composed law (none by default).
    fn peer_equivalents(&self, _params: &LawParams) -> Vec<PeerModel> {
        Vec::new()
    }

    /// A multibody term the part adds (volumetric parts).
    fn star_term(&self) -> Option<&dyn StarTerm> {
        None
    }
}

/// The linear contact bond plus one part, registered under `name`.
#[derive(Debug)]
pub struct Composed<P: Part> {
    name: &'static str,
    base: LinearContact,
    pub part: P,
}

impl<P: Part> Composed<P> {
    /// The law `name`: `params` checked for the shared fields, `part` built
    /// by the law's entry from its own parameters.
    pub fn new(name: &'static str, params: &LawParams, part: P) -> Result<Self> {
        Ok(Composed {
            name,
            base: LinearContact::new(params)?,
            part,
        })
    }
}

impl<P: Part + 'static> BondLaw for Composed<P> {
    fn name(&self) -> &str {
        self.name
    }

    fn physics(&self, radius: f64, length0: f64) -> BondPhysics {
        self.base.physics(radius, length0)
    }

    fn is_elastic(&self) -> bool {
        self.part.is_elastic()
    }

    fn state_len(&self) -> usize {
        self.part.state_len()
    }

    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let base = self.base.evaluate(phys, kin, state, with_tangent);
        self.part.apply(phys, kin, base, state, with_tangent)
    }

    fn commit(&self, phys: &BondPhysics, kin: &BondKinematics, state: &mut [f64]) {
        let base = self.base.evaluate(phys, kin, state, false);
        self.part.commit(phys, kin, &base, state);
    }

    fn small_strain_stiffness(&self, phys: &BondPhysics) -> (f64, f64) {
        self.part.small_strain_stiffness(phys)
    }

    fn peer_equivalents(&self) -> Vec<PeerModel> {
        self.part.peer_equivalents(&self.base.params)
    }

    fn star_term(&self) -> Option<&dyn StarTerm> {
        self.part.star_term()
    }
}
