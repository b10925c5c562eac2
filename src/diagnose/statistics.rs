//! Residual statistics of the baseline, the lattice's anisotropy and identifiability: what the data say before a cause is named.

use super::*;

pub(super) fn anisotropy(
    specimen: &SpecimenParams,
    base: &Fit,
    lateral_noise: f64,
) -> Option<Anisotropy> {
    let ratio = base.parameters["kn_over_ks"];
    let lateral = base.heldout_rmse_lateral? / lateral_noise;
    let law = law::build(&LawParams {
        kn_over_ks: ratio,
        ..LawParams::default()
    })
    .ok()?;
    let d = crate::experiment::periodic::check_lattice_stable(specimen, law.as_ref())
        .and_then(|c| c.directional())
        .ok();
    let zener = d.as_ref().map_or(f64::INFINITY, |d| d.zener_ratio);
    Some(Anisotropy {
        baseline_kn_over_ks: ratio,
        baseline_zener: zener,
        baseline_nu_111: d.as_ref().map_or(f64::NAN, |d| d.along_111.poisson_ratio_1),
        baseline_nu_110: d.as_ref().map_or((f64::NAN, f64::NAN), |d| {
            (d.along_110.poisson_ratio_1, d.along_110.poisson_ratio_2)
        }),
        lateral_rmse_over_noise: lateral,
        extreme: zener > ZENER_BOUND || lateral > LATERAL_THRESHOLD,
    })
}

pub(super) fn statistics(data: &Dataset, base: &Fit, noise: (f64, f64)) -> ResidualStatistics {
    let rows: Vec<&data::Row> = data.rows().collect();
    let res: Vec<f64> = rows
        .iter()
        .zip(&base.predicted)
        .map(|(r, p)| r.stress_pa - p.0)
        .collect();
    let n = res.len() as f64;
    // Runs test on the signs.
    let (pos, neg) = (
        res.iter().filter(|r| **r > 0.0).count() as f64,
        res.iter().filter(|r| **r <= 0.0).count() as f64,
    );
    let runs = 1 + res
        .windows(2)
        .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
        .count();
    let mu = 2.0 * pos * neg / n + 1.0;
    let var = 2.0 * pos * neg * (2.0 * pos * neg - n) / (n * n * (n - 1.0));
    let runs_z = (runs as f64 - mu) / var.max(1e-300).sqrt();
    let e2: Vec<f64> = rows.iter().map(|r| r.strain * r.strain).collect();
    let corr = correlation(&e2, &res);
    // Loading/unloading from the sign of the strain increment within a test.
    let mut dirs = Vec::new();
    for (_, rs) in &data.tests {
        let mut last = 0.0;
        for r in rs {
            dirs.push((r.strain.abs() - f64::abs(last)) >= 0.0);
            last = r.strain;
        }
    }
    let mean_where = |f: &dyn Fn(usize) -> bool| {
        let v: Vec<f64> = (0..res.len()).filter(|&i| f(i)).map(|i| res[i]).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let diff = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some((a - b) / noise.0),
        _ => None,
    };
    let lu = diff(mean_where(&|i| dirs[i]), mean_where(&|i| !dirs[i]));
    let tc = diff(
        mean_where(&|i| rows[i].strain > 0.0),
        mean_where(&|i| rows[i].strain < 0.0),
    );
    let rates: Vec<f64> = rows.iter().filter_map(|r| r.strain_rate_per_s).collect();
    let fs = if rates.is_empty() {
        None
    } else {
        let (lo, hi) = rates
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(*r), b.max(*r)));
        if hi > 1.5 * lo {
            diff(
                mean_where(&|i| rows[i].strain_rate_per_s == Some(hi)),
                mean_where(&|i| rows[i].strain_rate_per_s == Some(lo)),
            )
        } else {
            None
        }
    };
    let last = data.tests.last().and_then(|t| t.1.last());
    let lateral = data.has_lateral().then(|| {
        let r: f64 = rows
            .iter()
            .zip(&base.predicted)
            .map(|(r, p)| (r.lateral_strain.unwrap_or(0.0) - p.1).powi(2))
            .sum();
        (r / n).sqrt() / noise.1
    });
    ResidualStatistics {
        noise_pa: noise.0,
        rmse_over_noise: base.train_rmse_pa / noise.0,
        runs_z,
        corr_strain_squared: corr,
        loading_minus_unloading: lu,
        tension_minus_compression: tc,
        fast_minus_slow: fs,
        stress_at_end_over_range: last
            .map_or(0.0, |r| r.stress_pa / data.stress_range().max(1e-300)),
        lateral_rmse_over_noise: lateral,
    }
}

pub(super) fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt().max(1e-300)
}

/// Whether the data's protocol can show a cause at all: path effects need
/// unloading, rate effects two rates, asymmetry both signs of strain. A
/// cause the protocol cannot reveal is not fitted (on loading alone,
/// plasticity and softening elasticity give the same curve).
pub(super) fn identifiable(data: &Dataset, cause: Cause) -> std::result::Result<(), String> {
    let rows: Vec<&data::Row> = data.rows().collect();
    let count = |f: &dyn Fn(&data::Row) -> bool| rows.iter().filter(|r| f(r)).count();
    match cause {
        Cause::Hysteresis | Cause::PermanentSet => {
            let mut unloading = 0;
            for (_, rs) in &data.tests {
                for w in rs.windows(2) {
                    if w[1].strain.abs() < w[0].strain.abs() {
                        unloading += 1;
                    }
                }
            }
            if unloading >= 5 {
                Ok(())
            } else {
                Err(format!(
                    "needs unloading data ({unloading} unloading points, at least 5)"
                ))
            }
        }
        Cause::RateDependence => {
            let mut rates: Vec<f64> = rows.iter().filter_map(|r| r.strain_rate_per_s).collect();
            rates.sort_by(f64::total_cmp);
            match (rates.first(), rates.last()) {
                (Some(lo), Some(hi)) if hi > &(1.5 * lo) => Ok(()),
                _ => {
                    Err("needs tests at two or more strain rates (column strain_rate_per_s)".into())
                }
            }
        }
        Cause::TensionCompressionAsymmetry => {
            let (t, c) = (count(&|r| r.strain > 0.0), count(&|r| r.strain < 0.0));
            if t >= 5 && c >= 5 {
                Ok(())
            } else {
                Err(format!(
                    "needs tension and compression data ({t} and {c} points, at least 5 each)"
                ))
            }
        }
        Cause::Compressibility => {
            if data.has_lateral() {
                Ok(())
            } else {
                Err("needs lateral strain (column lateral_strain)".into())
            }
        }
        Cause::None | Cause::NonlinearElasticity => Ok(()),
    }
}
