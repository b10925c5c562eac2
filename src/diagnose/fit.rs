//! Fitting a candidate to the data: the periodic path's response, the objective, Nelder-Mead (argmin), the noise estimate and the finite-specimen confirmation.

use super::*;
use rayon::prelude::*;

/// Unit responses: (nominal stress per unit E* [-], lateral strain) at every
/// data point, by the engine.
pub(super) fn respond(
    stations: &[Vec<(f64, f64)>],
    spec: &SpecimenParams,
    c: &Candidate,
    theta: &[f64],
    ratio: f64,
) -> Option<Vec<(f64, f64)>> {
    let law = law::build(&law_params(c, theta, ratio, PROBE)).ok()?;
    let mut out = Vec::with_capacity(stations.iter().map(Vec::len).sum());
    for test in stations {
        let path = uniaxial_path(spec, law.as_ref(), test).ok()?;
        out.extend(
            path.iter()
                .map(|s| (s.nominal_stress_pa / PROBE, s.lateral_strain)),
        );
    }
    Some(out)
}

#[derive(Clone)]
pub(super) struct Problem<'a> {
    /// The data's rows and stations, derived once per fit (the objective
    /// runs thousands of times).
    pub(super) rows: &'a [&'a data::Row],
    pub(super) stations: &'a [Vec<(f64, f64)>],
    pub(super) spec: &'a SpecimenParams,
    pub(super) c: &'a Candidate,
    /// Fit kn/ks too (last θ entry, ln kn/ks) — only with lateral data.
    pub(super) fit_ratio: bool,
    pub(super) ratio: f64,
    pub(super) train: Vec<bool>,
    pub(super) noise: (f64, f64),
}

impl Problem<'_> {
    fn split(&self, x: &[f64]) -> (Vec<f64>, f64) {
        let k = self.c.params.len();
        let ratio = if self.fit_ratio {
            1.0 + x[k].exp()
        } else {
            self.c.kn_over_ks.unwrap_or(self.ratio)
        };
        (x[..k].to_vec(), ratio)
    }

    /// E* by least squares on the training points, and the objective.
    fn evaluate(&self, x: &[f64]) -> Option<Evaluation> {
        let (theta, ratio) = self.split(x);
        let g = respond(self.stations, self.spec, self.c, &theta, ratio)?;
        let ys = self.rows;
        let (mut num, mut den) = (0.0, 0.0);
        for ((r, p), &t) in ys.iter().zip(&g).zip(&self.train) {
            if t {
                num += r.stress_pa * p.0;
                den += p.0 * p.0;
            }
        }
        if den <= 0.0 {
            return None;
        }
        let estar = num / den;
        let mut j = 0.0;
        for ((r, p), &t) in ys.iter().zip(&g).zip(&self.train) {
            if t {
                j += ((r.stress_pa - estar * p.0) / self.noise.0).powi(2);
                if let Some(l) = r.lateral_strain {
                    j += ((l - p.1) / self.noise.1).powi(2);
                }
            }
        }
        let pred = g.iter().map(|p| (estar * p.0, p.1)).collect();
        Some((estar, j, pred))
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.evaluate(x).map_or(1e300, |v| v.1))
    }
}

/// Nelder–Mead stops when the objective's spread over the simplex falls
/// below this. The objective is χ² in noise units, where a change of 1 is
/// one standard deviation of the fit: 1e-3 is far below anything the data
/// can tell apart, and tighter only spends evaluations (each a run of the
/// lattice along the whole path).
const SD_TOLERANCE: f64 = 1e-3;

/// Nelder–Mead iterations from each start, then for the best of them.
const EXPLORE_ITERATIONS: u64 = 40;
const POLISH_ITERATIONS: u64 = 300;
/// Refit of each held-out fold, from the full fit.
const FOLD_ITERATIONS: u64 = 40;

/// Nelder–Mead from `x0` (simplex steps of 0.5 in θ), or x0 itself if
/// there is nothing to search.
pub(super) fn minimize(p: &Problem, x0: &[f64], iters: u64) -> Vec<f64> {
    if x0.is_empty() {
        return Vec::new();
    }
    let mut simplex = vec![x0.to_vec()];
    for k in 0..x0.len() {
        let mut v = x0.to_vec();
        v[k] += 0.5;
        simplex.push(v);
    }
    let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(SD_TOLERANCE) else {
        return x0.to_vec();
    };
    match Executor::new(p.clone(), solver)
        .configure(|s| s.max_iters(iters))
        .run()
    {
        Ok(r) => r
            .state()
            .get_best_param()
            .cloned()
            .unwrap_or_else(|| x0.to_vec()),
        Err(_) => x0.to_vec(),
    }
}

/// Noise of a series from second differences along each test, skipping
/// the turning points of the strain path.
pub(super) fn noise(data: &Dataset, value: impl Fn(&data::Row) -> Option<f64>) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (_, rows) in &data.tests {
        for w in rows.windows(3) {
            let (d1, d2) = (w[1].strain - w[0].strain, w[2].strain - w[1].strain);
            // Equal spacing in strain, no turning point: the second
            // difference of a smooth curve is ~0, of noise 6σ².
            if d1 * d2 <= 0.0 || (d1 - d2).abs() > 0.2 * d1.abs().max(d2.abs()) {
                continue;
            }
            if let (Some(a), Some(b), Some(c)) = (value(&w[0]), value(&w[1]), value(&w[2])) {
                sum += (a - 2.0 * b + c).powi(2);
                count += 1;
            }
        }
    }
    if count == 0 {
        return f64::NAN;
    }
    (sum / (6.0 * count as f64)).sqrt()
}

pub(super) fn fit_candidate(
    data: &Dataset,
    spec: &SpecimenParams,
    c: &Candidate,
    ratio0: f64,
    noise: (f64, f64),
    estimate: Option<Vec<f64>>,
) -> Result<Fit> {
    let n = data.len();
    let fit_ratio = data.has_lateral() && c.kn_over_ks.is_none();
    let mut x0: Vec<f64> = c.init.to_vec();
    if fit_ratio {
        x0.push((ratio0 - 1.0).max(1e-3).ln());
    }
    let all = vec![true; n];
    let rows: Vec<&data::Row> = data.rows().collect();
    let stations = data.stations();
    let problem = |train: &[bool]| -> Problem {
        Problem {
            rows: &rows,
            stations: &stations,
            spec,
            c,
            fit_ratio,
            ratio: ratio0,
            train: train.to_vec(),
            noise,
        }
    };
    // Full fit, from a few starts of the extension's main parameter.
    let full = problem(&all);
    let mut starts = vec![x0.clone()];
    if !c.params.is_empty() {
        for shift in [-2.0, 2.0] {
            let mut s = x0.clone();
            s[0] += shift;
            starts.push(s);
        }
        // The data's own estimate of the main parameter (features).
        if let Some(e) = estimate.filter(|e| e.len() <= x0.len()) {
            let mut s = x0.clone();
            s[..e.len()].copy_from_slice(&e);
            starts.push(s);
        }
    }
    // Explore from every start, then polish the best: a many-parameter
    // candidate is the long pole of the diagnosis, and its starts need only
    // find the right basin. Starts and folds run in parallel, each
    // independent and collected in order, so the result does not depend on
    // the thread count.
    let results: Vec<(Vec<f64>, f64)> = starts
        .par_iter()
        .map(|s| {
            let x = minimize(&full, s, EXPLORE_ITERATIONS);
            let cost = full.cost(&x).unwrap_or(1e300);
            (x, cost)
        })
        .collect();
    let (lo, hi) = results
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.1), b.max(r.1))
        });
    let start_spread = if lo > 0.0 && hi < 1e300 {
        (hi - lo) / lo
    } else {
        0.0
    };
    let explored = results
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|r| r.0.clone())
        .unwrap_or_default();
    let best = minimize(&full, &explored, POLISH_ITERATIONS);
    let (estar, _, predicted) = full
        .evaluate(&best)
        .ok_or_else(|| Error::Solver(format!("{}: the fitted law does not run", c.law)))?;
    let sse: f64 = rows
        .iter()
        .zip(&predicted)
        .map(|(r, p)| (r.stress_pa - p.0).powi(2))
        .sum();
    // Held-out: interleaved 5-fold, each fold refitted from the full fit.
    let folds: Vec<Vec<(f64, f64)>> = (0..5)
        .into_par_iter()
        .map(|fold| {
            let train: Vec<bool> = (0..n).map(|i| i % 5 != fold).collect();
            let p = problem(&train);
            let x = minimize(&p, &best, FOLD_ITERATIONS);
            p.evaluate(&x)
                .or_else(|| p.evaluate(&best))
                .map(|(_, _, pred)| pred)
                .ok_or_else(|| Error::Solver(format!("{}: held-out fit failed", c.law)))
        })
        .collect::<Result<_>>()?;
    let held: Vec<(f64, f64)> = (0..n).map(|i| folds[i % 5][i]).collect();
    let heldout = (rows
        .iter()
        .zip(&held)
        .map(|(r, p)| (r.stress_pa - p.0).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let heldout_lat = data.has_lateral().then(|| {
        (rows
            .iter()
            .zip(&held)
            .map(|(r, p)| (r.lateral_strain.unwrap_or(0.0) - p.1).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt()
    });
    let (theta, ratio) = full.split(&best);
    let lp = law_params(c, &theta, ratio, estar);
    // A fit is a law the engine accepts, or no fit: the optimiser may not
    // wander outside the law's own valid range (E* > 0, ranges of its
    // parameters), where `run` would refuse the same numbers.
    crate::law::build(&lp).map_err(|e| {
        Error::Solver(format!(
            "the {} fit left the law's valid range ({e})",
            c.law
        ))
    })?;
    let mut parameters: BTreeMap<String, f64> = lp.parameters.clone();
    parameters.insert("estar_pa".into(), estar);
    parameters.insert("kn_over_ks".into(), ratio);
    let k = c.params.len() + 1 + usize::from(fit_ratio);
    Ok(Fit {
        cause: c.cause,
        law: c.law,
        extension: c.what,
        parameters,
        train_rmse_pa: (sse / n as f64).sqrt(),
        heldout_rmse_pa: heldout,
        heldout_rmse_lateral: heldout_lat,
        aic: n as f64 * (sse / n as f64).max(1e-300).ln() + 2.0 * k as f64,
        gain: 1.0,
        starts: starts.len(),
        start_spread,
        predicted,
    })
}

/// The baseline on the finite specimen (sliding grips, a few strains of
/// the first test's loading) beside the periodic cell.
pub(super) fn confirm_finite(
    data: &Dataset,
    specimen: &SpecimenParams,
    base: &Fit,
) -> Result<Vec<(f64, f64, f64)>> {
    let first = &data.tests[0].1;
    let peak = first
        .iter()
        .map(|r| r.strain)
        .fold(0.0, |a: f64, e| if e.abs() > a.abs() { e } else { a });
    if peak == 0.0 {
        return Ok(Vec::new());
    }
    let lp = LawParams {
        estar_pa: base.parameters["estar_pa"],
        kn_over_ks: base.parameters["kn_over_ks"],
        ..LawParams::default()
    };
    let test = crate::experiment::TestParams {
        strain: peak,
        steps: 4,
        grips: crate::experiment::GripMode::Sliding,
        ..crate::experiment::TestParams::default()
    };
    let law = law::build(&lp)?;
    let s = crate::specimen::Specimen::build(specimen)?;
    let run = crate::experiment::uniaxial::run(
        &s,
        law.as_ref(),
        &test,
        &crate::solver::SolverOptions::default(),
    )?;
    // The same stations on the periodic cell, from rest.
    let stations: Vec<(f64, f64)> = run
        .result
        .path
        .iter()
        .map(|p| (p.measurement.strain, 0.0))
        .collect();
    let per = uniaxial_path(specimen, law.as_ref(), &stations)?;
    Ok(run
        .result
        .path
        .iter()
        .zip(&per)
        .map(|(p, q)| {
            (
                p.measurement.strain,
                p.measurement.stress_grip_occupied_pa,
                q.nominal_stress_pa,
            )
        })
        .collect())
}
