//! Two-particle dynamics checks: the pair's normal and shear periods against the law's stiffness on each side, and energy conservation without damping.

use super::*;

pub(super) fn pair() -> Specimen {
    let r0 = Vector3::new(2.0 * R, 0.0, 0.0);
    Specimen {
        params: SpecimenParams::default(),
        positions: vec![Vector3::zeros(), r0],
        bonds: vec![Bond::new(ParticleId(0), ParticleId(1), r0)],
        periodic: None,
    }
}

pub(super) fn period(signal: &[f64], dt: f64) -> f64 {
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let cr: Vec<f64> = signal
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < mean && w[1] >= mean)
        .map(|(k, w)| (k as f64 + (mean - w[0]) / (w[1] - w[0])) * dt)
        .collect();
    if cr.len() < 2 {
        return f64::NAN;
    }
    (cr[cr.len() - 1] - cr[0]) / (cr.len() - 1) as f64
}

/// The stiffness the pair's relative motion along `axis` (0: normal, x;
/// 1: shear, y) sees at relative displacements ±a/2 and ±3a/2 (order
/// −3a/2, −a/2, a/2, 3a/2), with the
/// history the oscillation starts from committed: the tangent's diagonal
/// entry of particle 1 (the shear entry includes the rotations' coupling
/// only through the reference, so it is compared as a ratio).
pub(super) fn pair_stiffness(sys: &System, axis: usize, a: f64) -> [f64; 4] {
    [-1.5, -0.5, 0.5, 1.5].map(|f| {
        let mut st = State::reference(2);
        st.u[1][axis] = 0.5 * f * a;
        st.u[0][axis] = -0.5 * f * a;
        sys.dense_tangent(&st, true)[(6 + axis, 6 + axis)]
    })
}

pub(super) fn dynamics(law: &dyn BondLaw) -> Vec<Check> {
    let s = pair();
    let mut sys = System::new(&s, law);
    let (_, ks) = law.small_strain_stiffness(&sys.physics[0]);
    // The pair's normal stiffness, star term included (a pair's stars are
    // its one bond): the x–x entry of the reference tangent.
    let virgin = sys.dense_tangent(&State::reference(2), true);
    let (kn, ky) = (virgin[(6, 6)], virgin[(7, 7)]);
    let opts = DynamicsOptions {
        damping: DampingKind::None,
        ..DynamicsOptions::default()
    };
    let mut ex = match Explicit::new(&sys, vec![false; 12], &opts) {
        Ok(e) => e,
        Err(e) => {
            return vec![check(
                "dynamics_periods",
                f64::INFINITY,
                1e-4,
                e.to_string(),
            )]
        }
    };
    let m = ex.mass;
    let (wn, ws) = ((2.0 * kn / m).sqrt(), (7.0 * ks / m).sqrt());
    let dt = 2.0 * std::f64::consts::PI / wn.max(ws) / 4000.0;
    // Small amplitude: the check is of the small-strain stiffness.
    let a = 1e-6 * 2.0 * R;
    let history = sys.history.clone();
    // Per axis: (relative period error or None if the stiffness varies
    // over the oscillation, its variation, the largest energy gain or
    // None if the law gives no energy there).
    let mut run = |axis: usize, w_lin: f64, k_ref: f64| -> (Option<f64>, f64, Option<f64>) {
        sys.history.clone_from(&history);
        ex = Explicit::new(&sys, vec![false; 12], &opts).expect("built above");
        ex.set_time_step_unchecked(dt);
        let mut state = State::reference(2);
        state.u[1][axis] = a;
        state.u[0][axis] = -a;
        // What the oscillation sees: the history its start commits (a
        // Mullins bond is then on its softer curve), over one step's time.
        sys.commit(&state);
        sys.step_duration_s = dt;
        let k = pair_stiffness(&sys, axis, a);
        sys.step_duration_s = 0.0;
        // The oscillation spans ±2a. With the stiffness on each side taken
        // at its middle (the mean of the samples at a/2 and 3a/2) the period
        // is π/ω₊ + π/ω₋ exactly for a stiffness constant on each side
        // (linear, bilinear, a rate law over one step) and to second order
        // in its variation otherwise: a variation up to 1e-3 leaves ~1e-6.
        let variation = ((k[1] - k[0]).abs().max((k[3] - k[2]).abs())) / k_ref.abs();
        let predicted = (variation <= 1e-3).then(|| {
            let w = |kk: f64| w_lin * (kk / k_ref).sqrt();
            let (minus, plus) = (0.5 * (k[0] + k[1]), 0.5 * (k[2] + k[3]));
            std::f64::consts::PI / w(minus) + std::f64::consts::PI / w(plus)
        });
        let e0 = sys.energy(&state);
        let (mut sig, mut gain) = (Vec::new(), Some(0.0f64));
        for step in 0..100_000 {
            ex.step(&mut sys, &mut state);
            let rot = state.q[0].scaled_axis().z + state.q[1].scaled_axis().z;
            sig.push(if axis == 0 {
                state.u[1].x - state.u[0].x
            } else {
                state.u[1].y - state.u[0].y - 0.5 * rot * 2.0 * R
            });
            if step % 1000 == 999 {
                gain = match (gain, e0, sys.energy(&state)) {
                    (Some(g), Some(e0), Some(e)) => {
                        Some(g.max((e + ex.kinetic_energy() - e0) / e0))
                    }
                    _ => None,
                };
            }
        }
        let measured = period(&sig, dt);
        (
            predicted.map(|t| (measured / t - 1.0).abs()),
            variation,
            gain,
        )
    };
    let (pn, vn, gn) = run(0, wn, kn);
    let (ps, vs, gs) = run(1, ws, ky);
    let periods = match (pn, ps) {
        (Some(en), Some(es)) => check(
            "dynamics_periods",
            en.max(es),
            1e-4,
            "normal and shear periods of a bonded pair vs π/ω₊ + π/ω₋, ω = √(2kn/m) and √(7ks/m) scaled by the tangent on each side",
        ),
        _ => skipped(
            "dynamics_periods",
            format!(
                "the pair's stiffness varies over its oscillation (by {:.1e} normal, {:.1e} shear, relative; a history- or amplitude-dependent law): no one period to compare",
                vn, vs
            ),
        ),
    };
    let energy = match (gn, gs) {
        (Some(gn), Some(gs)) => check(
            "dynamics_energy",
            gn.max(gs),
            1e-6,
            "largest energy gain over 1e5 undamped steps, relative",
        ),
        _ => skipped(
            "dynamics_energy",
            "the law gives no energy on this path (below its history): nothing to conserve",
        ),
    };
    vec![periods, energy]
}
