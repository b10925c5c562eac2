//! The linear contact bond of PFC (Table 1 of the paper): a normal spring kn
//! and a shear spring ks at the contact point, no moment stiffness,
//! unbreakable.
//!
//! Finite-strain form, derived from an energy so the law is hyperelastic and
//! objective:
//!
//! E = ½ kn (L − L0)² + ½ ks L0² |P_n ā|²,
//!
//! with L = |r|, n = r/L, P_n = I − n nᵀ, and ā the reference bond direction
//! carried by the particles' mean rotation (the shear is measured against
//! the rotated reference direction, as LAMMPS bpm/rotational does). For
//! small motions L0 P_n ā = −u_s, where u_s = P(u_j − u_i) − (θ_i + θ_j) ×
//! r0/2 is the tangential relative displacement at the contact point (the
//! midpoint), so E → ½kn δL² + ½ks |u_s|²: the contact-point spring. A
//! common rotation of r and ā leaves E unchanged (objectivity); twist and
//! counter-rotation (θ_i = −θ_j) cost no energy at any configuration, as for
//! the contact-point spring.

use super::contract::{
    BondKinematics, BondLaw, BondPhysics, BondResponse, LawEntry, Matrix6, PeerModel, Vector6,
};
use super::params::LawParams;
use crate::error::Result;
use nalgebra::Matrix3;

pub const NAME: &str = "linear_contact";

pub const ENTRY: LawEntry = LawEntry {
    name: NAME,
    summary: "PFC linear contact bond: normal kn and contact-point shear ks, no moment stiffness, unbreakable",
    parameters: &[],
    build: |p: &LawParams| {
        Ok(Box::new(LinearContact::new(p)?))
    },
};

/// The linear contact bond with kn from E* (eq. 1) and ks = kn/(kn/ks).
#[derive(Debug, Clone)]
pub struct LinearContact {
    pub params: LawParams,
}

impl LinearContact {
    pub fn new(params: &LawParams) -> Result<Self> {
        params.validate()?;
        Ok(LinearContact {
            params: params.clone(),
        })
    }
}

impl BondLaw for LinearContact {
    fn name(&self) -> &str {
        NAME
    }

    fn peer_equivalents(&self) -> Vec<PeerModel> {
        if self.params.kn_over_ks.is_infinite() {
            // ks = 0: also a plain harmonic bond network.
            vec![
                PeerModel::LammpsBpmRotational,
                PeerModel::YadeCohFrictMat,
                PeerModel::LammpsHarmonic,
            ]
        } else {
            vec![PeerModel::LammpsBpmRotational, PeerModel::YadeCohFrictMat]
        }
    }

    fn physics(&self, radius: f64, length0: f64) -> BondPhysics {
        let (kn, ks) = self.params.stiffness(radius);
        BondPhysics { kn, ks, length0 }
    }

    fn evaluate(
        &self,
        phys: &BondPhysics,
        kin: &BondKinematics,
        _state: &[f64],
        with_tangent: bool,
    ) -> BondResponse {
        let (kn, l0) = (phys.kn, phys.length0);
        let c = 0.5 * phys.ks * l0 * l0;
        let r = kin.r;
        let l = r.norm();
        let n = r / l;
        let a = kin.a;
        let beta = n.dot(&a);
        let t = a - beta * n;
        let id = Matrix3::identity();
        let p = id - n * n.transpose();
        let dl = l - l0;

        let energy = 0.5 * kn * dl * dl + c * t.norm_squared();
        let g_r = kn * dl * n - 2.0 * c * beta / l * t;
        let g_a = 2.0 * c * t;
        let mut grad = Vector6::zeros();
        grad.fixed_rows_mut::<3>(0).copy_from(&g_r);
        grad.fixed_rows_mut::<3>(3).copy_from(&g_a);
        if !with_tangent {
            return BondResponse {
                energy: Some(energy),
                grad,
                hess: Matrix6::zeros(),
            };
        }
        // Hessian of |P_n a|² = |a|² − (r·a)²/(r·r) in r, in r and a, in a.
        let h_rr = kn * n * n.transpose() + (kn * dl / l) * p
            - (2.0 * c / (l * l))
                * (a * a.transpose()
                    - 2.0 * beta * (a * n.transpose() + n * a.transpose())
                    - beta * beta * id
                    + 4.0 * beta * beta * n * n.transpose());
        let h_ra = -(2.0 * c / l) * (t * n.transpose() + beta * p);
        let h_aa = 2.0 * c * p;

        let mut hess = Matrix6::zeros();
        hess.fixed_view_mut::<3, 3>(0, 0).copy_from(&h_rr);
        hess.fixed_view_mut::<3, 3>(0, 3).copy_from(&h_ra);
        hess.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&h_ra.transpose());
        hess.fixed_view_mut::<3, 3>(3, 3).copy_from(&h_aa);
        BondResponse {
            energy: Some(energy),
            grad,
            hess,
        }
    }
}
