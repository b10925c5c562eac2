//! Effect-first, model-free features: what each cause implies, measured on
//! the data themselves before any fit, each with its uncertainty from the
//! noise estimate. A cause is named only if its signature is significant
//! here *and* its extension explains it; a misfit without any signature is
//! a property of the lattice model (its geometric nonlinearity at a few per
//! cent, say), not a material cause.
//!
//! All fits are ordinary least squares with the stress noise σ as the
//! standard deviation of every point, so each estimate's σ is exact for
//! independent noise: σ²(XᵀX)⁻¹.

use super::data::{Dataset, Row};
use super::Cause;
use serde::Serialize;

/// A signature counts when it stands this many standard deviations from
/// its null value (1e-6 false alarms per feature for Gaussian noise).
pub const SIGNATURE_Z: f64 = 5.0;

/// One measured feature: its value, standard deviation and distance from
/// its null value in standard deviations (0 for descriptive features).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Measure {
    pub value: f64,
    pub sigma: f64,
    pub z: f64,
}

impl Measure {
    fn against(value: f64, sigma: f64, null: f64) -> Option<Measure> {
        let m = Measure {
            value,
            sigma,
            z: (value - null).abs() / sigma,
        };
        (value.is_finite() && sigma.is_finite() && sigma > 0.0).then_some(m)
    }

    /// A feature with no null value to test against (z = 0).
    fn descriptive(value: f64, sigma: f64) -> Option<Measure> {
        Measure::against(value, sigma, value)
    }

    /// Significant against its null value.
    pub fn significant(&self) -> bool {
        self.z >= SIGNATURE_Z
    }
}

/// The model-free features of a data set (None where the protocol does not
/// measure them).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Features {
    /// Tangent modulus at zero strain from the first tension loading
    /// (σ = a ε + b ε² over the strain range both signs share) \[Pa\].
    pub tangent_modulus_tension_pa: Option<Measure>,
    /// The same from the first compression loading \[Pa\].
    pub tangent_modulus_compression_pa: Option<Measure>,
    /// Compression over tension tangent modulus (null 1).
    pub compression_over_tension: Option<Measure>,
    /// Relative curvature of the first loading branch, b ε_max / a (null 0;
    /// < 0 softening, > 0 stiffening).
    pub loading_curvature: Option<Measure>,
    /// Area of the largest loading–unloading loop over peak stress × peak
    /// strain (null 0).
    pub loop_area_ratio: Option<Measure>,
    /// Strain where the last unloading reaches zero stress, over the peak
    /// strain (null 0), for a test unloaded to zero force.
    pub residual_strain_ratio: Option<Measure>,
    /// Stress at zero strain at the end of the last unloading, over the peak
    /// stress (null 0), for a test unloaded to zero strain.
    pub residual_stress_ratio: Option<Measure>,
    /// Secant modulus of the fastest test's first loading over the slowest's
    /// (null 1), for tests at different strain rates.
    pub fast_over_slow: Option<Measure>,
    /// Lateral ratio ν = −ε_lat/ε through the origin (descriptive).
    pub poisson_ratio: Option<Measure>,
    /// Change of ν(ε) over the loaded range, relative (null 0).
    pub poisson_drift: Option<Measure>,
}

/// Least squares through the origin on columns `x` (each a function of the
/// strain): coefficients and their standard deviations for noise `sigma`.
fn lsq(points: &[(f64, f64)], basis: &[fn(f64) -> f64], sigma: f64) -> Option<Vec<(f64, f64)>> {
    let k = basis.len();
    if points.len() < k + 2 {
        return None;
    }
    let mut a = nalgebra::DMatrix::<f64>::zeros(k, k);
    let mut rhs = nalgebra::DVector::<f64>::zeros(k);
    for &(e, s) in points {
        let row: Vec<f64> = basis.iter().map(|f| f(e)).collect();
        for i in 0..k {
            rhs[i] += row[i] * s;
            for j in 0..k {
                a[(i, j)] += row[i] * row[j];
            }
        }
    }
    let inv = a.try_inverse()?;
    let c = &inv * rhs;
    Some(
        (0..k)
            .map(|i| (c[i], sigma * inv[(i, i)].max(0.0).sqrt()))
            .collect(),
    )
}

/// The branches of one test: maximal runs in which |strain| grows (loading)
/// or shrinks (unloading), with their sign.
struct Branch<'a> {
    rows: Vec<&'a Row>,
    loading: bool,
}

fn branches(rows: &[Row]) -> Vec<Branch<'_>> {
    let mut out: Vec<Branch> = Vec::new();
    let mut prev = 0.0f64;
    for r in rows {
        let loading = r.strain.abs() >= prev.abs() && r.strain * prev >= 0.0;
        match out.last_mut() {
            Some(b) if b.loading == loading => b.rows.push(r),
            _ => out.push(Branch {
                rows: vec![r],
                loading,
            }),
        }
        prev = r.strain;
    }
    out
}

/// The first loading branch on each side of zero strain, over all tests.
fn first_loading(data: &Dataset, tension: bool) -> Vec<(f64, f64)> {
    for (_, rows) in &data.tests {
        for b in branches(rows) {
            let on_side = b
                .rows
                .iter()
                .all(|r| (r.strain > 0.0) == tension || r.strain == 0.0);
            if b.loading && on_side && b.rows.len() >= 4 {
                return b.rows.iter().map(|r| (r.strain, r.stress_pa)).collect();
            }
        }
    }
    Vec::new()
}

fn lin(e: f64) -> f64 {
    e
}
fn sq(e: f64) -> f64 {
    e * e
}

/// Measures the features of `data` with stress noise `noise_pa` and
/// lateral-strain noise `lateral_noise`.
pub fn measure(data: &Dataset, noise_pa: f64, lateral_noise: f64) -> Features {
    let mut f = Features::default();
    let tension = first_loading(data, true);
    let compression = first_loading(data, false);
    let reach = |p: &[(f64, f64)]| p.iter().map(|q| q.0.abs()).fold(0.0, f64::max);
    // Tangent moduli at zero strain from each side, over the range both
    // share (so that curvature does not pass for asymmetry).
    if !tension.is_empty() && !compression.is_empty() {
        let common = reach(&tension).min(reach(&compression));
        let within = |p: &[(f64, f64)]| -> Vec<(f64, f64)> {
            p.iter()
                .copied()
                .filter(|q| q.0.abs() <= common * (1.0 + 1e-9))
                .collect()
        };
        let (t, c) = (
            lsq(&within(&tension), &[lin, sq], noise_pa),
            lsq(&within(&compression), &[lin, sq], noise_pa),
        );
        if let (Some(t), Some(c)) = (t, c) {
            f.tangent_modulus_tension_pa = Measure::against(t[0].0, t[0].1, 0.0);
            f.tangent_modulus_compression_pa = Measure::against(c[0].0, c[0].1, 0.0);
            let ratio = c[0].0 / t[0].0;
            let sigma = ratio * ((t[0].1 / t[0].0).powi(2) + (c[0].1 / c[0].0).powi(2)).sqrt();
            f.compression_over_tension = Measure::against(ratio, sigma, 1.0);
        }
    }
    // Curvature of the first loading branch (tension if there is one).
    let first = if tension.is_empty() {
        &compression
    } else {
        &tension
    };
    if let Some(q) = lsq(first, &[lin, sq], noise_pa) {
        let (a, b) = (q[0], q[1]);
        let em = reach(first);
        let em_signed = first
            .iter()
            .map(|p| p.0)
            .fold(0.0, |m: f64, e| if e.abs() > m.abs() { e } else { m });
        let value = b.0 * em_signed / a.0;
        let sigma = (b.1 * em / a.0.abs()).hypot(value * a.1 / a.0.abs());
        f.loading_curvature = Measure::against(value, sigma, 0.0);
    }
    // Loops and what the last unloading leaves.
    let mut best_loop: Option<Measure> = None;
    for (_, rows) in &data.tests {
        let bs = branches(rows);
        let peak_strain = rows.iter().map(|r| r.strain.abs()).fold(0.0, f64::max);
        let peak_stress = rows.iter().map(|r| r.stress_pa.abs()).fold(0.0, f64::max);
        if peak_strain <= 0.0 || peak_stress <= 0.0 {
            continue;
        }
        // The loop of each loading branch with the unloading after it,
        // closed along the strain axis: ∮ σ dε by trapezoids.
        for w in bs.windows(2) {
            let (l, u) = (&w[0], &w[1]);
            if !l.loading || u.loading || u.rows.len() < 3 {
                continue;
            }
            let path: Vec<&Row> = l.rows.iter().chain(u.rows.iter()).copied().collect();
            let (mut area, mut var) = (0.0, 0.0);
            for k in 0..path.len() - 1 {
                let de = path[k + 1].strain - path[k].strain;
                area += 0.5 * (path[k].stress_pa + path[k + 1].stress_pa) * de;
            }
            for k in 0..path.len() {
                let before = if k > 0 {
                    path[k].strain - path[k - 1].strain
                } else {
                    0.0
                };
                let after = if k + 1 < path.len() {
                    path[k + 1].strain - path[k].strain
                } else {
                    0.0
                };
                var += (0.5 * (before + after) * noise_pa).powi(2);
            }
            let scale = peak_stress * peak_strain;
            if let Some(m) = Measure::against(area.abs() / scale, var.sqrt() / scale, 0.0) {
                if best_loop.is_none_or(|b| m.value > b.value) {
                    best_loop = Some(m);
                }
            }
        }
        // The last unloading: a line through its last points, read at zero
        // strain (ended at zero strain) or at zero stress (ended at zero
        // force).
        if let Some(u) = bs.last().filter(|b| !b.loading && b.rows.len() >= 4) {
            let tail: Vec<(f64, f64)> = u.rows[u.rows.len().saturating_sub(8)..]
                .iter()
                .map(|r| (r.strain, r.stress_pa))
                .collect();
            let one = |_: f64| 1.0;
            let Some(q) = lsq(&tail, &[one, lin], noise_pa) else {
                continue;
            };
            let (alpha, beta) = (q[0], q[1]);
            let end = u.rows.last().expect("non-empty");
            if end.strain.abs() <= 0.1 * peak_strain {
                f.residual_stress_ratio =
                    Measure::against(alpha.0 / peak_stress, alpha.1 / peak_stress, 0.0);
            } else if end.stress_pa.abs() <= 0.1 * peak_stress && beta.0.abs() > 0.0 {
                let er = -alpha.0 / beta.0;
                let sigma = (alpha.1 / beta.0).hypot(er * beta.1 / beta.0);
                f.residual_strain_ratio =
                    Measure::against(er / peak_strain, sigma / peak_strain, 0.0);
            }
        }
    }
    f.loop_area_ratio = best_loop;
    // Rate: secant moduli of the first loading of the fastest and slowest
    // tests over the strain range both reach.
    let rated: Vec<(f64, Vec<(f64, f64)>)> = data
        .tests
        .iter()
        .filter_map(|(_, rows)| {
            let rate = rows.first()?.strain_rate_per_s?;
            let b = branches(rows)
                .into_iter()
                .find(|b| b.loading && b.rows.len() >= 4)?;
            Some((
                rate,
                b.rows.iter().map(|r| (r.strain, r.stress_pa)).collect(),
            ))
        })
        .collect();
    let slow = rated.iter().min_by(|a, b| a.0.total_cmp(&b.0));
    let fast = rated.iter().max_by(|a, b| a.0.total_cmp(&b.0));
    if let (Some(s), Some(q)) = (slow, fast) {
        if q.0 > s.0 * (1.0 + 1e-9) {
            let common = reach(&s.1).min(reach(&q.1));
            let within = |p: &[(f64, f64)]| -> Vec<(f64, f64)> {
                p.iter()
                    .copied()
                    .filter(|x| x.0.abs() <= common * (1.0 + 1e-9))
                    .collect()
            };
            if let (Some(a), Some(b)) = (
                lsq(&within(&s.1), &[lin], noise_pa),
                lsq(&within(&q.1), &[lin], noise_pa),
            ) {
                let ratio = b[0].0 / a[0].0;
                let sigma = ratio * ((a[0].1 / a[0].0).powi(2) + (b[0].1 / b[0].0).powi(2)).sqrt();
                f.fast_over_slow = Measure::against(ratio, sigma, 1.0);
            }
        }
    }
    // Lateral strain: ν through the origin and its drift over the range.
    let lateral: Vec<(f64, f64)> = data
        .rows()
        .filter_map(|r| r.lateral_strain.map(|l| (r.strain, -l)))
        .filter(|p| p.0 != 0.0)
        .collect();
    if let Some(q) = lsq(&lateral, &[lin], lateral_noise) {
        f.poisson_ratio = Measure::descriptive(q[0].0, q[0].1);
    }
    if let Some(q) = lsq(&lateral, &[lin, sq], lateral_noise) {
        let em = lateral.iter().map(|p| p.0.abs()).fold(0.0, f64::max);
        let value = q[1].0 * em / q[0].0;
        let sigma = (q[1].1 * em / q[0].0.abs()).hypot(value * q[0].1 / q[0].0.abs());
        f.poisson_drift = Measure::against(value, sigma, 0.0);
    }
    f
}

impl Features {
    /// Whether the data carry `cause`'s signature (None: the protocol does
    /// not measure it, so a fit alone cannot name the cause either).
    pub fn signature(&self, cause: Cause) -> Option<bool> {
        let sig = |m: &Option<Measure>| m.map(|m| m.significant());
        match cause {
            Cause::None => Some(false),
            Cause::NonlinearElasticity => sig(&self.loading_curvature),
            Cause::TensionCompressionAsymmetry => sig(&self.compression_over_tension),
            Cause::RateDependence => sig(&self.fast_over_slow),
            // Mullins softening: a loop that closes at the origin.
            Cause::Hysteresis => {
                let set = self.residual_strain_ratio.or(self.residual_stress_ratio);
                sig(&self.loop_area_ratio).map(|l| l && !set.is_some_and(|s| s.significant()))
            }
            Cause::PermanentSet => match (self.residual_strain_ratio, self.residual_stress_ratio) {
                (None, None) => None,
                (a, b) => {
                    Some(a.is_some_and(|m| m.significant()) || b.is_some_and(|m| m.significant()))
                }
            },
            // Read from the lateral strain by the anisotropy test instead.
            Cause::Compressibility => None,
        }
    }

    /// The data's own estimate of `cause`'s main parameter, in the
    /// optimiser's coordinates (a start for the fit): the whole-bond
    /// compression ratio is the specimen's (ln r_c).
    pub fn estimate(&self, cause: Cause) -> Option<Vec<f64>> {
        match cause {
            Cause::TensionCompressionAsymmetry => self
                .compression_over_tension
                .filter(|m| m.value > 0.0)
                .map(|m| vec![m.value.ln()]),
            _ => None,
        }
    }

    /// The significant signatures, in words, for the summary.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        let mut put = |name: &str, m: &Option<Measure>| {
            if let Some(m) = m {
                parts.push(format!(
                    "{name} {:.4} ± {:.1e} ({:.1} σ){}",
                    m.value,
                    m.sigma,
                    m.z,
                    if m.significant() { " *" } else { "" }
                ));
            }
        };
        put(
            "compression/tension modulus",
            &self.compression_over_tension,
        );
        put("loading curvature", &self.loading_curvature);
        put("loop area", &self.loop_area_ratio);
        put("residual strain/peak", &self.residual_strain_ratio);
        put("residual stress/peak", &self.residual_stress_ratio);
        put("fast/slow modulus", &self.fast_over_slow);
        put("lateral ratio drift", &self.poisson_drift);
        if parts.is_empty() {
            "none measurable with this protocol".into()
        } else {
            parts.join("; ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dataset(tests: Vec<(&str, Vec<(f64, f64)>)>) -> Dataset {
        Dataset {
            tests: tests
                .into_iter()
                .map(|(n, pts)| {
                    (
                        n.to_string(),
                        pts.into_iter()
                            .enumerate()
                            .map(|(k, (e, s))| Row {
                                strain: e,
                                stress_pa: s,
                                lateral_strain: None,
                                strain_rate_per_s: None,
                                test: n.to_string(),
                                line: k + 2,
                            })
                            .collect(),
                    )
                })
                .collect(),
        }
    }

    /// Closed forms: bilinear branches give their ratio, a linear solid
    /// none; plasticity unloaded to zero force gives its residual strain.
    #[test]
    fn features_of_exact_curves_are_their_closed_forms() {
        let e = 1e7;
        let ramp = |to: f64, k: f64| {
            (1..=40)
                .map(move |i| to * i as f64 / 40.0)
                .map(move |x| (x, k * x))
        };
        let d = dataset(vec![
            ("t", ramp(0.05, e).collect()),
            ("c", ramp(-0.05, 1.4 * e).collect()),
        ]);
        let f = measure(&d, 1e3, 1e-5);
        let r = f.compression_over_tension.unwrap();
        assert!((r.value - 1.4).abs() < 1e-9 && r.significant(), "{r:?}");
        assert!(!f.loading_curvature.unwrap().significant());
        let lin = dataset(vec![
            ("t", ramp(0.05, e).collect()),
            ("c", ramp(-0.05, e).collect()),
        ]);
        assert!(!measure(&lin, 1e3, 1e-5)
            .compression_over_tension
            .unwrap()
            .significant());
        // Linear hardening: E to 2 %, H = E/5 to 8 %, unloaded at E to σ = 0.
        let (ey, h) = (0.02, 0.2 * e);
        let mut pts: Vec<(f64, f64)> = (1..=60)
            .map(|i| 0.08 * i as f64 / 60.0)
            .map(|x| {
                (
                    x,
                    if x <= ey {
                        e * x
                    } else {
                        e * ey + h * (x - ey)
                    },
                )
            })
            .collect();
        let smax = e * ey + h * 0.06;
        let er = 0.08 - smax / e;
        pts.extend(
            (1..=40)
                .map(|i| 0.08 - (0.08 - er) * i as f64 / 40.0)
                .map(|x| (x, smax - e * (0.08 - x))),
        );
        let f = measure(&dataset(vec![("cycle", pts)]), 1e3, 1e-5);
        let rs = f.residual_strain_ratio.unwrap();
        assert!(
            (rs.value - er / 0.08).abs() < 1e-9 && rs.significant(),
            "{rs:?}"
        );
        assert_eq!(f.signature(Cause::PermanentSet), Some(true));
        assert_eq!(f.signature(Cause::Hysteresis), Some(false));
    }
}
