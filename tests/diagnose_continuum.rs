//! The diagnosis on data rubberdem did not make: each data set comes from an
//! ordinary continuum model written here (linear branches with different
//! moduli, linear-hardening plasticity unloaded to zero force, a
//! tanh variant of Ogden–Roxburgh Mullins softening, a standard linear
//! solid at two rates, linear elasticity as the control), with parameters
//! drawn over the ranges real rubbers show and noise of 1 % of the stress
//! range, and `diagnose` sees only the CSV text. None of these models is a
//! bond law, so passing is not recognising ourselves.

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rubberdem::diagnose::{self, data::Dataset, Cause};
use rubberdem::law::LawParams;
use rubberdem::specimen::SpecimenParams;

mod common;

/// Young's modulus of the generated material [Pa] (a soft rubber).
const E: f64 = 11e6;

/// One test: name, (strain, stress) in time order, strain rate if any.
type Test = (&'static str, Vec<(f64, f64)>, Option<f64>);

fn ramp(from: f64, to: f64, n: usize) -> impl Iterator<Item = f64> {
    common::ramp(from, to, n).into_iter()
}

/// The CSV a lab would send: `noise` × the stress range on each stress.
fn csv(tests: &[Test], noise: f64, seed: u64) -> String {
    let all: Vec<f64> = tests.iter().flat_map(|t| t.1.iter().map(|p| p.1)).collect();
    let range = all.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - all.iter().cloned().fold(f64::INFINITY, f64::min);
    let n = Normal::new(0.0, noise * range).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let rated = tests.iter().any(|t| t.2.is_some());
    let mut s = format!(
        "# continuum model, {} % noise\nstrain,stress_pa,test{}\n",
        100.0 * noise,
        if rated { ",strain_rate_per_s" } else { "" }
    );
    for (name, pts, rate) in tests {
        for (e, sig) in pts {
            s += &format!("{e:.6},{:.6e},{name}", sig + n.sample(&mut rng));
            if let Some(r) = rate {
                s += &format!(",{r}");
            }
            s += "\n";
        }
    }
    s
}

fn diagnose(text: &str) -> diagnose::Diagnosis {
    let data = Dataset::parse(text).unwrap();
    diagnose::diagnose(&data, &SpecimenParams::default(), &LawParams::default()).unwrap()
}

fn draw(rng: &mut rand::rngs::StdRng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// Tension to +5 % and compression to −5 %, each linear.
fn branches(e_tension: f64, e_compression: f64) -> Vec<Test> {
    vec![
        (
            "tension",
            ramp(0.0, 0.05, 40).map(|x| (x, e_tension * x)).collect(),
            None,
        ),
        (
            "compression",
            ramp(0.0, -0.05, 40)
                .map(|x| (x, e_compression * x))
                .collect(),
            None,
        ),
    ]
}

#[test]
fn linear_elastic_controls_give_none() {
    for (seed, noise) in [(1, 0.005), (2, 0.01), (3, 0.02)] {
        let d = diagnose(&csv(&branches(E, E), noise, seed));
        assert_eq!(
            d.cause,
            Cause::None,
            "seed {seed}, noise {noise}: {}",
            d.summary
        );
        assert!(!d.features.compression_over_tension.unwrap().significant());
    }
}

#[test]
fn tension_compression_asymmetry_is_named_and_fits_to_the_noise() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    for seed in 0..3 {
        // Compression moduli 30–50 % above the tension one (rubbers'
        // engineering stress), and one softer in compression.
        let ratio = if seed == 2 {
            draw(&mut rng, 0.6, 0.8)
        } else {
            draw(&mut rng, 1.3, 1.5)
        };
        let d = diagnose(&csv(&branches(E, ratio * E), 0.01, 100 + seed));
        assert_eq!(
            d.cause,
            Cause::TensionCompressionAsymmetry,
            "ratio {ratio}: {}",
            d.summary
        );
        let f = d.features.compression_over_tension.unwrap();
        assert!(
            (f.value / ratio - 1.0).abs() < 0.1,
            "feature {f:?} vs {ratio}"
        );
        // An extension that explains the effect fits to the noise.
        assert!(
            d.extended_rmse_pa < 1.5 * d.statistics.noise_pa,
            "ratio {ratio}: extended RMSE {} vs noise {}",
            d.extended_rmse_pa,
            d.statistics.noise_pa
        );
    }
}

/// Linear-hardening plasticity (yield strain ey, hardening H) loaded to
/// `peak` and unloaded elastically to zero force.
fn plastic(ey: f64, h: f64, peak: f64) -> Vec<Test> {
    let load = |x: f64| {
        if x <= ey {
            E * x
        } else {
            E * ey + h * (x - ey)
        }
    };
    let smax = load(peak);
    let set = peak - smax / E;
    let mut pts: Vec<(f64, f64)> = ramp(0.0, peak, 60).map(|x| (x, load(x))).collect();
    pts.extend(ramp(peak, set, 40).map(|x| (x, smax - E * (peak - x))));
    vec![("cycle", pts, None)]
}

#[test]
fn permanent_set_is_named_from_the_zero_force_strain() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    for seed in 0..3 {
        let (ey, hr) = (draw(&mut rng, 0.01, 0.03), draw(&mut rng, 0.1, 0.3));
        let d = diagnose(&csv(&plastic(ey, hr * E, 0.08), 0.01, 200 + seed));
        assert_eq!(
            d.cause,
            Cause::PermanentSet,
            "ey {ey} H/E {hr}: {}",
            d.summary
        );
        let set = 0.08 - (E * ey + hr * E * (0.08 - ey)) / E;
        let f = d.features.residual_strain_ratio.unwrap();
        assert!(
            (f.value - set / 0.08).abs() < 0.1,
            "feature {f:?} vs {}",
            set / 0.08
        );
    }
}

/// Mullins softening, a tanh variant of Ogden–Roxburgh: virgin
/// σ = E ε (1 − c ε), unloading and reloading below the largest past
/// energy at η σ, η = 1 − r tanh((W_max − W)/(m W_max)); cycles to 4 % and
/// 8 %, each back to zero strain.
fn mullins(r: f64, m: f64) -> Vec<Test> {
    let c = 2.0;
    let virgin = |x: f64| E * x * (1.0 - c * x);
    let energy = |x: f64| E * (x * x / 2.0 - c * x * x * x / 3.0);
    let mut pts = Vec::new();
    let mut wmax = 0.0f64;
    for peak in [0.04, 0.08] {
        for x in ramp(0.0, peak, 30).chain(ramp(peak, 0.0, 30)) {
            let w = energy(x);
            let s = if w >= wmax {
                wmax = w;
                virgin(x)
            } else {
                (1.0 - r * ((wmax - w) / (m * wmax)).tanh()) * virgin(x)
            };
            pts.push((x, s));
        }
    }
    vec![("cycles", pts, None)]
}

#[test]
fn mullins_softening_is_named_hysteresis_not_set() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(31);
    for seed in 0..2 {
        let (r, m) = (draw(&mut rng, 0.3, 0.6), draw(&mut rng, 0.2, 0.5));
        let d = diagnose(&csv(&mullins(r, m), 0.01, 300 + seed));
        assert_eq!(d.cause, Cause::Hysteresis, "r {r} m {m}: {}", d.summary);
        let set = d.features.residual_stress_ratio.unwrap();
        assert!(!set.significant(), "Mullins returns to the origin: {set:?}");
    }
}

/// A standard linear solid (E∞ = E, a Maxwell arm E1, τ) pulled to 5 % at
/// two strain rates, integrated exactly for a constant rate.
fn sls(e1: f64, tau: f64, rates: [f64; 2]) -> Vec<Test> {
    rates
        .iter()
        .zip(["slow", "fast"])
        .map(|(&rate, name)| {
            let pts = ramp(0.0, 0.05, 40)
                .map(|x| {
                    let t = x / rate;
                    (x, E * x + e1 * rate * tau * (1.0 - (-t / tau).exp()))
                })
                .collect();
            (name, pts, Some(rate))
        })
        .collect()
}

#[test]
fn a_standard_linear_solid_at_two_rates_is_named_rate_dependence() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(41);
    for seed in 0..2 {
        let (ratio, tau) = (draw(&mut rng, 0.3, 0.8), draw(&mut rng, 0.5, 2.0));
        // Rates a decade either side of 1/τ's strain scale.
        let rates = [0.05 * 0.05 / tau, 5.0 * 0.05 / tau];
        let d = diagnose(&csv(&sls(ratio * E, tau, rates), 0.01, 400 + seed));
        assert_eq!(
            d.cause,
            Cause::RateDependence,
            "E1/E {ratio} tau {tau}: {}",
            d.summary
        );
        assert!(d.features.fast_over_slow.unwrap().significant());
    }
}

/// Mooney–Rivlin uniaxial tension to 20 %: nominal stress
/// 2 (C1 + C2/λ)(λ − λ⁻²), small-strain modulus 6 (C1 + C2) = E.
fn mooney_rivlin(c2_share: f64) -> Vec<Test> {
    let c = E / 6.0;
    let (c1, c2) = ((1.0 - c2_share) * c, c2_share * c);
    let p = |x: f64| {
        let l = 1.0 + x;
        2.0 * (c1 + c2 / l) * (l - 1.0 / (l * l))
    };
    vec![(
        "tension",
        ramp(0.0, 0.2, 50).map(|x| (x, p(x))).collect(),
        None,
    )]
}

#[test]
fn a_mooney_rivlin_curve_is_named_nonlinear_elasticity() {
    let d = diagnose(&csv(&mooney_rivlin(0.3), 0.01, 500));
    assert_eq!(d.cause, Cause::NonlinearElasticity, "{}", d.summary);
    assert!(d.features.loading_curvature.unwrap().significant());
}

/// The confusion matrix over 120 generated data sets (20 per hidden cause,
/// parameters and noise 0.5–2 % drawn per set): run with
/// `cargo test --release --test diagnose_continuum -- --ignored --nocapture`
/// (about 20 minutes on 2 cores); BENCHMARKS.md quotes it. Fails below the
/// issue's targets (right cause ≥ 95 %, `none` on ≥ 95 % of controls).
#[test]
#[ignore]
fn confusion_matrix_over_generated_datasets() {
    let causes = [
        Cause::None,
        Cause::NonlinearElasticity,
        Cause::TensionCompressionAsymmetry,
        Cause::RateDependence,
        Cause::Hysteresis,
        Cause::PermanentSet,
    ];
    let mut rng = rand::rngs::StdRng::seed_from_u64(2026);
    let mut matrix = vec![vec![0usize; causes.len() + 1]; causes.len()];
    let mut gains: Vec<Vec<f64>> = vec![Vec::new(); causes.len()];
    for (i, hidden) in causes.iter().enumerate() {
        for k in 0..20u64 {
            let noise = draw(&mut rng, 0.005, 0.02);
            let tests = match hidden {
                Cause::None => branches(E, E),
                Cause::NonlinearElasticity => mooney_rivlin(draw(&mut rng, 0.1, 0.5)),
                Cause::TensionCompressionAsymmetry => {
                    let r = if k % 3 == 0 {
                        draw(&mut rng, 0.5, 0.8)
                    } else {
                        draw(&mut rng, 1.25, 2.0)
                    };
                    branches(E, r * E)
                }
                Cause::RateDependence => {
                    let (ratio, tau) = (draw(&mut rng, 0.2, 0.8), draw(&mut rng, 0.5, 2.0));
                    sls(ratio * E, tau, [0.05 * 0.05 / tau, 5.0 * 0.05 / tau])
                }
                Cause::Hysteresis => mullins(draw(&mut rng, 0.2, 0.6), draw(&mut rng, 0.2, 0.5)),
                Cause::PermanentSet => plastic(
                    draw(&mut rng, 0.01, 0.04),
                    draw(&mut rng, 0.05, 0.3) * E,
                    0.08,
                ),
                Cause::Compressibility => unreachable!(),
            };
            let d = diagnose(&csv(&tests, noise, 1000 * i as u64 + k));
            let j = causes
                .iter()
                .position(|c| *c == d.cause)
                .unwrap_or(causes.len());
            matrix[i][j] += 1;
            gains[i].push(d.gain);
        }
    }
    println!(
        "hidden \\ named: {}",
        causes
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut right = 0;
    for (i, row) in matrix.iter().enumerate() {
        right += row[i];
        let mut g = gains[i].clone();
        g.sort_by(f64::total_cmp);
        println!(
            "{:<32} {:?} median gain {:.2}",
            causes[i].name(),
            row,
            g[g.len() / 2]
        );
    }
    let total = 20 * causes.len();
    println!("right cause {right}/{total}");
    assert!(matrix[0][0] >= 19, "controls: {:?}", matrix[0]);
    assert!(right * 100 >= 95 * total, "{right}/{total}");
}

/// Real rubber, not a model: Kawabata et al. (1981)'s isoprene vulcanizate
/// in uniaxial tension to 30 % (reference/). Its nominal stress softens the
/// way a neo-Hookean solid's does, P = G (λ − λ⁻²), and the one-parameter
/// neo-Hookean least-squares fit, computed here in closed form, is the
/// independent yardstick: the diagnosis must name the smooth nonlinearity
/// (the data have no unloading, no compression, one rate), and its
/// extended lattice must fit the stress about as well as that continuum
/// model, where the linear bond misses by several times more.
#[test]
fn real_rubber_kawabata_1981_is_named_nonlinear_and_fitted_as_well_as_neo_hooke() {
    let data = Dataset::parse(rubberdem::study::reference::KAWABATA1981_UNIAXIAL).unwrap();
    let rows: Vec<_> = data.rows().cloned().collect();
    assert_eq!(rows.len(), 10);
    let basis: Vec<f64> = rows
        .iter()
        .map(|r| {
            let l = 1.0 + r.strain;
            l - 1.0 / (l * l)
        })
        .collect();
    let g = basis
        .iter()
        .zip(&rows)
        .map(|(b, r)| b * r.stress_pa)
        .sum::<f64>()
        / basis.iter().map(|b| b * b).sum::<f64>();
    let neo_hooke_rmse = (basis
        .iter()
        .zip(&rows)
        .map(|(b, r)| (r.stress_pa - g * b).powi(2))
        .sum::<f64>()
        / rows.len() as f64)
        .sqrt();
    // The yardstick itself is a rubber's: shear modulus near 0.4 MPa.
    assert!((0.3e6..0.5e6).contains(&g), "neo-Hooke G = {g:.4e} Pa");
    let d = diagnose::diagnose(&data, &SpecimenParams::default(), &LawParams::default()).unwrap();
    assert_eq!(d.cause, Cause::NonlinearElasticity, "{}", d.summary);
    let curvature = d.features.loading_curvature.as_ref().expect("curvature");
    assert!(
        curvature.value < 0.0 && curvature.significant(),
        "softening expected: {}",
        d.features.describe()
    );
    let extended = d.fits.iter().find(|f| f.cause == d.cause).unwrap();
    assert!(
        extended.train_rmse_pa <= 1.5 * neo_hooke_rmse,
        "extended {:.0} Pa vs neo-Hooke {:.0} Pa",
        extended.train_rmse_pa,
        neo_hooke_rmse
    );
    assert!(
        d.baseline.train_rmse_pa >= 3.0 * neo_hooke_rmse,
        "baseline {:.0} Pa vs neo-Hooke {:.0} Pa",
        d.baseline.train_rmse_pa,
        neo_hooke_rmse
    );
}
