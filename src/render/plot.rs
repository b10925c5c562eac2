//! SVG plots of the sweeps (plotters, SVG backend: text stays text, no
//! system fonts needed). Line styles say where a series comes from:
//! periodic cell = line, exact theory = crosses on it, finite specimen =
//! line with filled markers, the paper's stated values = large hollow red
//! circles, reconstructed data = thick black line.

use crate::sweep::{MidPlane, Point, SeriesKind, Sweep};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// What a panel plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    YoungModulus,
    PoissonRatio,
    Coordination,
    Stress,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Quantity::YoungModulus => "E",
            Quantity::PoissonRatio => "nu",
            Quantity::Coordination => "coordination",
            Quantity::Stress => "stress",
        }
    }
    fn label(self) -> &'static str {
        match self {
            Quantity::YoungModulus => "E [MPa]",
            Quantity::PoissonRatio => "Poisson's ratio [-]",
            Quantity::Coordination => "mean coordination number [-]",
            Quantity::Stress => "axial stress [MPa]",
        }
    }
    fn of(self, p: &Point) -> Option<f64> {
        match self {
            Quantity::YoungModulus => p.young_modulus_pa.map(|v| 1e-6 * v),
            Quantity::PoissonRatio => p.poisson_ratio,
            Quantity::Coordination => p.coordination,
            Quantity::Stress => p.stress_pa.map(|v| 1e-6 * v),
        }
    }
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];
const PAPER: RGBColor = RGBColor(214, 39, 40);
const WIDTH: u32 = 400;
const LEGEND: u32 = 200;
const HEIGHT: u32 = 320;

/// Number formatting for ticks: short, no trailing zeros.
/// A tick label with as many decimals as the axis span needs to tell
/// neighbouring ticks apart (a narrow range far from zero, e.g. 20.00 …
/// 20.04 MPa, would otherwise repeat labels).
fn tick(v: f64, span: f64) -> String {
    let step = span / 8.0;
    if step <= 0.0 || !step.is_finite() || v.abs() < 0.01 * step {
        return short(v);
    }
    let decimals = (-step.log10()).ceil().max(0.0) as usize;
    if v.abs() >= 1.0 && decimals > 2 {
        format!("{v:.decimals$}")
    } else {
        short(v)
    }
}

pub fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else if a >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        0.05 * hi.abs().max(1e-3)
    };
    Some((lo - pad, hi + pad))
}

/// The first word of a label: series of one packing share a colour.
fn group(label: &str) -> &str {
    let label = label.strip_prefix("paper: ").unwrap_or(label);
    label.split([' ', ':', ',']).next().unwrap_or(label)
}

/// One panel of `sweep`, or None if no series has this quantity.
pub fn panel(sweep: &Sweep, q: Quantity) -> Option<String> {
    let tx = |x: f64| {
        let v = x * sweep.x_display;
        if sweep.log_x {
            v.log10()
        } else {
            v
        }
    };
    let data: Vec<(usize, Vec<(f64, f64)>)> = sweep
        .series
        .iter()
        .enumerate()
        .map(|(k, s)| {
            (
                k,
                s.points
                    .iter()
                    .filter_map(|p| Some((tx(p.x), q.of(p)?)))
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, v)| !v.is_empty())
        .collect();
    if data
        .iter()
        .all(|(k, _)| sweep.series[*k].kind == SeriesKind::Paper)
    {
        return None;
    }
    let xr = range(data.iter().flat_map(|(_, v)| v.iter().map(|p| p.0)))?;
    let yr = range(data.iter().flat_map(|(_, v)| v.iter().map(|p| p.1)))?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH + LEGEND, HEIGHT)).into_drawing_area();
        draw_panel(&root, sweep, q, &data, xr, yr).ok()?;
        root.present().ok()?;
    }
    Some(svg)
}

fn draw_panel(
    root: &DrawingArea<SVGBackend, Shift>,
    sweep: &Sweep,
    q: Quantity,
    data: &[(usize, Vec<(f64, f64)>)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<(), Box<dyn std::error::Error>> {
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(WIDTH);
    let log_x = sweep.log_x;
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("{}: {}", sweep.id, q.label()), ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(58)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let xfmt = move |v: &f64| {
        if log_x {
            short(10f64.powf(*v))
        } else {
            short(*v)
        }
    };
    // Log axes: one tick per decade.
    let x_ticks = if log_x {
        ((xr.1 - xr.0).ceil() as usize + 1).max(2)
    } else {
        10
    };
    chart
        .configure_mesh()
        .x_labels(x_ticks)
        .x_desc(sweep.x_label.as_str())
        .y_desc(q.label())
        .x_label_formatter(&xfmt)
        .y_label_formatter(&|v| tick(*v, yr.1 - yr.0))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    for (x, label) in &sweep.markers_x {
        let v = x * sweep.x_display;
        let v = if log_x { v.log10() } else { v };
        if v >= xr.0 && v <= xr.1 {
            chart.draw_series(DashedLineSeries::new(
                vec![(v, yr.0), (v, yr.1)],
                6,
                4,
                RGBColor(120, 120, 120).stroke_width(1),
            ))?;
            // Labels right of the line in the left half, left of it in the
            // right half, so they stay inside the plot.
            let h = if v > 0.5 * (xr.0 + xr.1) {
                HPos::Right
            } else {
                HPos::Left
            };
            let style = ("sans-serif", 11)
                .into_font()
                .color(&RGBColor(90, 90, 90))
                .pos(Pos::new(h, VPos::Top));
            chart.draw_series(std::iter::once(Text::new(
                format!(" {label} "),
                (v, yr.1 - 0.02 * (yr.1 - yr.0)),
                style,
            )))?;
        }
    }
    let mut groups: Vec<&str> = Vec::new();
    let mut legend: Vec<(String, RGBColor, SeriesKind, usize)> = Vec::new();
    let mut finite_in_group: Vec<(String, usize)> = Vec::new();
    for (k, pts) in data {
        let s = &sweep.series[*k];
        let g = group(&s.label);
        let ci = groups.iter().position(|x| *x == g).unwrap_or_else(|| {
            groups.push(g);
            groups.len() - 1
        });
        let color = PALETTE[ci % PALETTE.len()];
        let mut shape = 0;
        if s.kind == SeriesKind::Finite {
            match finite_in_group.iter_mut().find(|(n, _)| n == g) {
                Some((_, c)) => {
                    *c += 1;
                    shape = *c;
                }
                None => finite_in_group.push((g.to_string(), 0)),
            }
        }
        let pts = pts.clone();
        match s.kind {
            SeriesKind::Periodic => {
                chart.draw_series(LineSeries::new(pts, color.stroke_width(2)))?;
            }
            SeriesKind::Theory => {
                chart.draw_series(
                    pts.into_iter()
                        .map(|p| Cross::new(p, 4, color.stroke_width(1))),
                )?;
            }
            SeriesKind::Reference => {
                chart.draw_series(LineSeries::new(pts, BLACK.stroke_width(3)))?;
            }
            SeriesKind::Measured => {
                chart.draw_series(
                    pts.into_iter()
                        .map(|p| Circle::new(p, 2, RGBColor(90, 90, 90).filled())),
                )?;
            }
            SeriesKind::Paper => {
                // Hollow in the packing's colour with a red centre: "the
                // paper" at a glance, and whose value.
                chart.draw_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, 7, color.stroke_width(2))),
                )?;
                chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 2, PAPER.filled())))?;
            }
            SeriesKind::Finite => {
                chart.draw_series(LineSeries::new(pts.clone(), color.stroke_width(1)))?;
                draw_markers(&mut chart, &pts, color, shape)?;
            }
        }
        legend.push((s.label.clone(), color, s.kind, shape));
    }
    // Legend to the right of the plot, so it never hides data.
    let mut y = 24;
    for (label, color, kind, shape) in legend {
        let x0 = 8;
        match kind {
            SeriesKind::Periodic => right.draw(&PathElement::new(
                vec![(x0, y), (x0 + 22, y)],
                color.stroke_width(2),
            ))?,
            SeriesKind::Theory => {
                right.draw(&Cross::new((x0 + 11, y), 4, color.stroke_width(1)))?
            }
            SeriesKind::Reference => right.draw(&PathElement::new(
                vec![(x0, y), (x0 + 22, y)],
                BLACK.stroke_width(3),
            ))?,
            SeriesKind::Paper => {
                right.draw(&Circle::new((x0 + 11, y), 6, color.stroke_width(2)))?;
                right.draw(&Circle::new((x0 + 11, y), 2, PAPER.filled()))?;
            }
            SeriesKind::Measured => {
                right.draw(&Circle::new((x0 + 11, y), 2, RGBColor(90, 90, 90).filled()))?
            }
            SeriesKind::Finite => {
                right.draw(&PathElement::new(
                    vec![(x0, y), (x0 + 22, y)],
                    color.stroke_width(1),
                ))?;
                marker_at(&right, (x0 + 11, y), color, shape)?;
            }
        }
        let text: String = label.chars().take(34).collect();
        right.draw(&Text::new(text, (x0 + 30, y - 6), ("sans-serif", 11)))?;
        y += 18;
    }
    Ok(())
}

fn marker_at(
    area: &DrawingArea<SVGBackend, Shift>,
    at: (i32, i32),
    color: RGBColor,
    shape: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    match shape % 3 {
        0 => area.draw(&Circle::new(at, 3, color.filled()))?,
        1 => area.draw(&TriangleMarker::new(at, 4, color.filled()))?,
        _ => area.draw(&Rectangle::new(
            [(at.0 - 3, at.1 - 3), (at.0 + 3, at.1 + 3)],
            color.filled(),
        ))?,
    }
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_markers(
    chart: &mut Chart,
    pts: &[(f64, f64)],
    color: RGBColor,
    shape: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    match shape % 3 {
        0 => {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
        }
        1 => {
            chart.draw_series(
                pts.iter()
                    .map(|&p| TriangleMarker::new(p, 4, color.filled())),
            )?;
        }
        _ => {
            chart.draw_series(pts.iter().map(|&p| {
                EmptyElement::at(p) + Rectangle::new([(-3, -3), (3, 3)], color.filled())
            }))?;
        }
    }
    Ok(())
}

/// Fig. 7: the mid-plane particles at rest (grey) and their displacements
/// magnified `magnify` times (lines to the displaced positions).
pub fn midplane(field: &MidPlane, magnify: f64) -> Option<String> {
    let xs = || field.points.iter().map(|p| 1e3 * p[0]);
    let ys = || field.points.iter().map(|p| 1e3 * p[1]);
    let xr = range(xs().chain(field.points.iter().map(|p| 1e3 * (p[0] + magnify * p[2]))))?;
    let yr = range(ys().chain(field.points.iter().map(|p| 1e3 * (p[1] + magnify * p[3]))))?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (560, 560)).into_drawing_area();
        let draw = || -> Result<(), Box<dyn std::error::Error>> {
            root.fill(&WHITE)?;
            let title = format!(
                "fig7: mid-plane z = D0/2, {} {:.0} %, displacements x{magnify:.0}",
                if field.strain > 0.0 {
                    "tension"
                } else {
                    "compression"
                },
                100.0 * field.strain.abs()
            );
            let mut chart = ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 14))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
            chart
                .configure_mesh()
                .x_desc("x [mm] (loading axis)")
                .y_desc("y [mm]")
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            chart.draw_series(field.points.iter().map(|p| {
                Circle::new(
                    (1e3 * p[0], 1e3 * p[1]),
                    2,
                    RGBColor(170, 170, 170).filled(),
                )
            }))?;
            chart.draw_series(field.points.iter().map(|p| {
                PathElement::new(
                    vec![
                        (1e3 * p[0], 1e3 * p[1]),
                        (1e3 * (p[0] + magnify * p[2]), 1e3 * (p[1] + magnify * p[3])),
                    ],
                    PALETTE[0].stroke_width(1),
                )
            }))?;
            chart.draw_series(field.points.iter().map(|p| {
                Circle::new(
                    (1e3 * (p[0] + magnify * p[2]), 1e3 * (p[1] + magnify * p[3])),
                    2,
                    PALETTE[0].filled(),
                )
            }))?;
            root.present()?;
            Ok(())
        };
        draw().ok()?;
    }
    Some(svg)
}
