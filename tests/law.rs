//! The linear contact bond and its chain rule: gradient and tangent against
//! finite differences of the energy, balance, objectivity, and the
//! small-strain limit (the contact-point spring).

use nalgebra::{UnitQuaternion, Vector3};
use rubberdem::law::{self, BondKinematics, BondLaw, LawParams, Vector12};

fn law() -> Box<dyn BondLaw> {
    law::build(&LawParams::default()).unwrap()
}

/// Deterministic pseudo-random numbers in [−1, 1) (no rand dependency).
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

struct Case {
    r0: Vector3<f64>,
    xi: Vector3<f64>,
    xj: Vector3<f64>,
    qi: UnitQuaternion<f64>,
    qj: UnitQuaternion<f64>,
}

impl Case {
    fn random(g: &mut Lcg, rot: f64) -> Case {
        let l0 = 6e-4;
        let r0 = g.vec(1.0).normalize() * l0;
        let xi = g.vec(1e-3);
        let xj = xi + r0 + g.vec(0.05 * l0);
        Case {
            r0,
            xi,
            xj,
            qi: UnitQuaternion::from_scaled_axis(g.vec(rot)),
            qj: UnitQuaternion::from_scaled_axis(g.vec(rot)),
        }
    }
    /// Energy after incremental motion q = (dx_i, ω_i, dx_j, ω_j).
    fn energy(&self, law: &dyn BondLaw, q: &Vector12) -> f64 {
        let v = |k: usize| Vector3::new(q[k], q[k + 1], q[k + 2]);
        let qi = UnitQuaternion::from_scaled_axis(v(3)) * self.qi;
        let qj = UnitQuaternion::from_scaled_axis(v(9)) * self.qj;
        let kin = BondKinematics::new(&self.r0, &(self.xi + v(0)), &(self.xj + v(6)), &qi, &qj);
        let phys = law.physics(3e-4, self.r0.norm());
        law.evaluate(&phys, &kin, &[], true).energy.unwrap()
    }
    fn response(&self, law: &dyn BondLaw) -> rubberdem::law::ParticleResponse {
        let kin = BondKinematics::new(&self.r0, &self.xi, &self.xj, &self.qi, &self.qj);
        law.particle_response(&law.physics(3e-4, self.r0.norm()), &kin, &[], true)
    }
}

/// Unknowns scaled so rotations and translations are comparable: ω in rad,
/// x in units of R.
fn scale(k: usize) -> f64 {
    if k % 6 < 3 {
        3e-4
    } else {
        1.0
    }
}

#[test]
fn gradient_and_tangent_match_finite_differences_of_the_energy() {
    let law = law();
    let mut g = Lcg(7);
    for _ in 0..20 {
        let case = Case::random(&mut g, 0.6);
        let resp = case.response(law.as_ref());
        let h = 1e-4;
        let gmax = (0..12)
            .map(|k| (resp.grad[k] * scale(k)).abs())
            .fold(0.0, f64::max);
        let hmax = (0..144)
            .map(|k| (resp.hess[k] * scale(k % 12) * scale(k / 12)).abs())
            .fold(0.0, f64::max);
        for a in 0..12 {
            let mut e = Vector12::zeros();
            e[a] = h * scale(a);
            let fd = (case.energy(law.as_ref(), &e) - case.energy(law.as_ref(), &(-e))) / (2.0 * h);
            let err = (fd - resp.grad[a] * scale(a)).abs() / gmax;
            assert!(
                err < 1e-7,
                "gradient {a}: fd {fd:e} vs {:e}",
                resp.grad[a] * scale(a)
            );
            for b in 0..12 {
                let mut f = Vector12::zeros();
                f[b] = h * scale(b);
                let en = |x: Vector12| case.energy(law.as_ref(), &x);
                let fd2 = (en(e + f) - en(e - f) - en(f - e) + en(-e - f)) / (4.0 * h * h);
                let an = resp.hess[(a, b)] * scale(a) * scale(b);
                assert!(
                    (fd2 - an).abs() / hmax < 1e-6,
                    "hessian ({a},{b}): fd {fd2:e} vs {an:e}"
                );
            }
        }
    }
}

#[test]
fn forces_balance_and_moments_vanish() {
    let law = law();
    let mut g = Lcg(11);
    for _ in 0..50 {
        let c = Case::random(&mut g, 1.0);
        let r = c.response(law.as_ref());
        let (fi, fj) = (r.force_i(), r.force_j());
        let scale = fi.norm().max(1e-30);
        assert!((fi + fj).norm() / scale < 1e-12);
        // Moment about the origin of the force pair plus the torques.
        let m = c.xi.cross(&fi) + c.xj.cross(&fj) + r.torque_i() + r.torque_j();
        assert!(m.norm() / (scale * c.r0.norm()) < 1e-10, "moment {m:?}");
    }
}

#[test]
fn rigid_rotation_is_force_free_and_rotates_forces_with_the_body() {
    let law = law();
    let mut g = Lcg(3);
    for _ in 0..20 {
        let c = Case::random(&mut g, 0.5);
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
        let (a, b) = (c.response(law.as_ref()), moved.response(law.as_ref()));
        let s = a.force_i().norm();
        assert!((rot * a.force_i() - b.force_i()).norm() / s < 1e-10);
        assert!((rot * a.torque_i() - b.torque_i()).norm() / (s * c.r0.norm()) < 1e-10);
        assert!((a.energy.unwrap() - b.energy.unwrap()).abs() / a.energy.unwrap() < 1e-10);
        // A rigid motion of the reference bond.
        let rigid = Case {
            r0: c.r0,
            xi: shift,
            xj: shift + rot * c.r0,
            qi: rot,
            qj: rot,
        };
        let r = rigid.response(law.as_ref());
        assert!(r.force_i().norm() < 1e-9 * 9.4e3 * c.r0.norm());
        assert!(r.torque_i().norm() < 1e-9 * 9.4e3 * c.r0.norm() * c.r0.norm());
    }
}

#[test]
fn small_strain_limit_is_the_contact_point_spring_and_gears_are_free() {
    let law = law();
    let phys = law.physics(3e-4, 6e-4);
    let (kn, ks) = (phys.kn, phys.ks);
    let r0 = Vector3::new(1.0, 2.0, -0.5).normalize() * 6e-4;
    let n = r0.normalize();
    let eps = 1e-7;
    let du = Vector3::new(0.3, -0.7, 0.2) * eps * 6e-4;
    let (ti, tj) = (
        Vector3::new(0.1, 0.5, -0.4) * eps,
        Vector3::new(-0.6, 0.2, 0.3) * eps,
    );
    let kin = BondKinematics::new(
        &r0,
        &Vector3::zeros(),
        &(r0 + du),
        &UnitQuaternion::from_scaled_axis(ti),
        &UnitQuaternion::from_scaled_axis(tj),
    );
    let e = law.evaluate(&phys, &kin, &[], true).energy.unwrap();
    // Contact point at the midpoint: u_s = P(u_j − u_i) − (θ_i + θ_j) × r0/2.
    let un = n.dot(&du);
    let us = (du - un * n) - (ti + tj).cross(&(0.5 * r0));
    let expect = 0.5 * kn * un * un + 0.5 * ks * us.norm_squared();
    assert!((e - expect).abs() / expect < 1e-6, "{e:e} vs {expect:e}");
    // Counter-rotation (gear motion) of any size costs nothing.
    let w = Vector3::new(0.3, -0.2, 0.5);
    let gear = BondKinematics::new(
        &r0,
        &Vector3::zeros(),
        &r0,
        &UnitQuaternion::from_scaled_axis(w),
        &UnitQuaternion::from_scaled_axis(-w),
    );
    assert!(law.evaluate(&phys, &gear, &[], true).energy.unwrap() < 1e-20);
}
