//! "Can a bonded lattice be rubber?": what the linear contact bond can and
//! cannot reach. Rubber's defining property is ν → 0.5 in every direction
//! at finite E. For each packing and kn/ks this computes E and ν along
//! \[100\], \[110\] (both lateral directions) and \[111\], the Zener ratio and
//! K/G of the infinite lattice (exact theory, checked against the periodic
//! cell), and the best the packing can do: the largest ν that holds in all
//! directions at once.

use super::{Check, FigureId, Point, Series, SeriesKind, Sweep};
use crate::error::Result;
use crate::experiment::periodic::{self, check_lattice_stable};
use crate::law::{self, LawParams};
use crate::specimen::{Packing, SpecimenParams};
use crate::theory::Directional;
use serde::Serialize;
use std::time::Instant;

/// The directional constants of one lattice at one kn/ks.
pub fn directional(packing: Packing, kn_over_ks: f64) -> Result<Directional> {
    let spec = SpecimenParams {
        packing,
        ..SpecimenParams::default()
    };
    let law = law::build(&LawParams {
        kn_over_ks,
        ..LawParams::default()
    })?;
    check_lattice_stable(&spec, law.as_ref())?.directional()
}

/// The smallest of the four ν (the one a rubber-like solid must keep
/// near 0.5).
pub fn min_nu(d: &Directional) -> f64 {
    [
        d.along_100.poisson_ratio_1,
        d.along_100.poisson_ratio_2,
        d.along_110.poisson_ratio_1,
        d.along_110.poisson_ratio_2,
        d.along_111.poisson_ratio_1,
        d.along_111.poisson_ratio_2,
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
}

/// A packing's best case over kn/ks.
#[derive(Debug, Clone, Serialize)]
pub struct BestCase {
    pub packing: Packing,
    /// kn/ks at which the smallest directional ν is largest.
    pub kn_over_ks: f64,
    pub min_poisson_ratio: f64,
    pub directional: Directional,
    /// ν along \[100\] and E there, at kn/ks = 1000 (the near-central limit).
    pub nu_100_at_1000: f64,
    pub e_100_at_1000_pa: f64,
}

/// The study: a sweep of BCC's directional ν vs kn/ks, the best case of
/// every packing, and the checks against the periodic cell.
#[derive(Debug, Clone, Serialize)]
pub struct RubberLimit {
    pub sweep: Sweep,
    pub best: Vec<BestCase>,
}

pub fn study() -> Result<RubberLimit> {
    let start = Instant::now();
    let xs: Vec<f64> = (0..=30)
        .map(|k| 10f64.powf(3.0 * k as f64 / 30.0))
        .collect();
    let mut sweep = Sweep::new(
        FigureId::Rubber,
        "Can a bonded lattice be rubber? BCC's Poisson's ratios by direction vs kn/ks",
        "kn/ks [-]",
        1.0,
        "infinite lattices, exact theory (checked against the periodic cell); E* 20 MPa".into(),
    );
    sweep.log_x = true;
    // Labels start with the direction: one colour each.
    let mut series: Vec<(String, Vec<Point>)> = ["[100]", "[110]->[001]", "[110]->[1-10]", "[111]"]
        .iter()
        .map(|d| (format!("{d} BCC"), Vec::new()))
        .collect();
    for &x in &xs {
        let d = directional(Packing::Bcc, x)?;
        let nus = [
            d.along_100.poisson_ratio_1,
            d.along_110.poisson_ratio_1,
            d.along_110.poisson_ratio_2,
            d.along_111.poisson_ratio_1,
        ];
        let es = [
            d.along_100.young_modulus_pa,
            d.along_110.young_modulus_pa,
            d.along_110.young_modulus_pa,
            d.along_111.young_modulus_pa,
        ];
        for ((_, pts), (nu, e)) in series.iter_mut().zip(nus.iter().zip(es)) {
            pts.push(Point {
                x,
                poisson_ratio: Some(*nu),
                young_modulus_pa: Some(e),
                ..Point::default()
            });
        }
    }
    for (label, points) in series {
        sweep
            .series
            .push(Series::new(label, SeriesKind::Theory, points));
    }
    // The periodic cell's stiffness, from the law's own tangent, gives the
    // same directional constants.
    for (packing, x) in [
        (Packing::Bcc, 4.5),
        (Packing::Bcc, 100.0),
        (Packing::Fcc, 4.5),
        (Packing::Hcp, 4.5),
    ] {
        let spec = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let l = law::build(&LawParams {
            kn_over_ks: x,
            ..LawParams::default()
        })?;
        let p = periodic::run(&spec, l.as_ref(), periodic::periodic_cells(&spec))?
            .stiffness
            .directional()?;
        let t = directional(packing, x)?;
        let worst = [
            (p.along_111.poisson_ratio_1 - t.along_111.poisson_ratio_1).abs(),
            (p.along_110.poisson_ratio_1 - t.along_110.poisson_ratio_1).abs(),
            (p.along_110.poisson_ratio_2 - t.along_110.poisson_ratio_2).abs(),
            (p.zener_ratio / t.zener_ratio - 1.0).abs(),
            (p.bulk_over_shear / t.bulk_over_shear - 1.0).abs(),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        sweep.checks.push(Check::against(
            format!(
                "rubber: {} kn/ks {x}: periodic cell = theory for nu [110], [111], Zener, K/G",
                packing.name().to_uppercase()
            ),
            worst,
            0.0,
            1e-9,
        ));
    }
    let mut best = Vec::new();
    for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
        let mut top: Option<(f64, f64, Directional)> = None;
        for &x in &xs {
            let Ok(d) = directional(packing, x) else {
                continue;
            };
            let m = min_nu(&d);
            if top.as_ref().is_none_or(|t| m > t.1) {
                top = Some((x, m, d));
            }
        }
        let far = directional(packing, 1000.0)?;
        if let Some((x, m, d)) = top {
            best.push(BestCase {
                packing,
                kn_over_ks: x,
                min_poisson_ratio: m,
                directional: d,
                nu_100_at_1000: far.along_100.poisson_ratio_1,
                e_100_at_1000_pa: far.along_100.young_modulus_pa,
            });
        }
    }
    let bcc = best.iter().find(|b| b.packing == Packing::Bcc).cloned();
    let at = |x: f64| directional(Packing::Bcc, x).ok();
    if let (Some(b), Some(d49)) = (bcc, at(74.5)) {
        sweep.findings.push(format!(
            "BCC reaches nu = 0.49 along [100] at kn/ks = 74.5, where E along [100] has fallen to {:.3} MPa (E* 20 MPa) and the lattice is a near-mechanism: nu along [111] is {:.3}, under [110] loading the lateral ratios are {:.3} and {:.3}, Zener ratio {:.1}, K/G {:.1}.",
            1e-6 * d49.along_100.young_modulus_pa,
            d49.along_111.poisson_ratio_1,
            d49.along_110.poisson_ratio_1,
            d49.along_110.poisson_ratio_2,
            d49.zener_ratio,
            d49.bulk_over_shear
        ));
        sweep.findings.push(format!(
            "The largest Poisson's ratio BCC keeps in every direction at once is {:.3} (at kn/ks {:.2}, where BCC is isotropic and nu = 0; at any other kn/ks one lateral ratio under [110] loading is negative); no packing with normal and shear springs does better than {:.3} (see the table). Pair springs on an isotropic lattice obey the Cauchy relation and cannot exceed nu = 1/4. The paper's model cannot represent rubber's incompressibility; a volumetric (multi-body) bond term is needed (issue: rubber-like incompressibility).",
            b.min_poisson_ratio.max(0.0),
            b.kn_over_ks,
            best.iter().map(|b| b.min_poisson_ratio).fold(f64::NEG_INFINITY, f64::max)
        ));
    }
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(RubberLimit { sweep, best })
}
