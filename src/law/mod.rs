//! Bond laws behind one trait, split as YADE splits them:
//! - *geometry* ([`BondKinematics`]): positions and rotations → the bond's
//!   kinematic variables z = (r, ā), with r = x_j − x_i the branch vector
//!   and ā = Q̄ n0 the reference bond direction n0 carried by the *mean*
//!   rotation Q̄ of the two particles (the geodesic midpoint, i.e. the
//!   normalised sum of their quaternions);
//! - *physics* ([`BondPhysics`]): E*, kn/ks and the radius → kn, ks (the
//!   deformability method, eq. 1), computed once per bond;
//! - *law* ([`BondLaw::evaluate`]): z and the physics → energy, generalised
//!   force ∂E/∂z and its Jacobian.
//!
//! Why the mean rotation: the contact-point shear of PFC's linear contact
//! bond depends on θ_i + θ_j only, so counter-rotation of the two particles
//! (the "gear" motion of BCC and SC sub-lattices) costs nothing at any
//! configuration. Carrying n0 with each particle separately would give that
//! motion a second-order energy that a prestress can make negative (a
//! spurious instability); the midpoint rotation keeps it an exact mechanism
//! and stays objective.
//!
//! The chain rule from z to the particles' six degrees of freedom lives here
//! once ([`BondKinematics::to_particles`]), so a law never handles rotations.
//! A new law is one new file in this folder (a [`compose::Part`] of the linear
//! contact bond, or a whole [`BondLaw`]) plus one line in [`REGISTRY`].
//! A law whose energy depends on more than one bond (a particle's volume)
//! returns a [`star::StarTerm`] as well; the solvers do the rest.

pub mod asymmetric_bond;
pub mod bilinear_normal;
pub mod compose;
pub mod contract;
pub mod cubic_normal;
pub mod linear_contact;
pub mod maxwell_bond;
pub mod mullins_bond;
pub mod params;
pub mod plastic_bond;
pub mod registry;
pub mod softening_bond;
pub mod star;
pub mod volume_factor_bond;
pub mod volumetric_bond;

pub use contract::*;
pub use params::LawParams;
pub use registry::{build, REGISTRY};
