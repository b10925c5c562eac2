//! SVG plots of the sweeps (plotters, SVG backend: text stays text, no
//! system fonts needed). One colour per source, the same in every figure
//! of the report, from Okabe & Ito's colour-blind-safe palette: exact
//! theory is a black line (continuous), rubberdem's periodic cell blue
//! hollow markers and its finite specimen vermillion filled markers
//! (discrete runs), LAMMPS bluish green, YADE orange, the paper's stated
//! values large reddish-purple rings, reconstructed data a thick grey line,
//! measured data small dark dots. Within a source, the marker's shape (and
//! a theory line's dash) tells the series apart — the packing, or loading
//! and unloading.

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
    /// A peer's E relative to rubberdem's.
    DifferenceE,
    /// A peer's ν relative to rubberdem's.
    DifferenceNu,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Quantity::YoungModulus => "E",
            Quantity::PoissonRatio => "nu",
            Quantity::Coordination => "coordination",
            Quantity::Stress => "stress",
            Quantity::DifferenceE => "dE",
            Quantity::DifferenceNu => "dnu",
        }
    }
    fn label(self) -> &'static str {
        match self {
            Quantity::YoungModulus => "E [MPa]",
            Quantity::PoissonRatio => "Poisson's ratio [-]",
            Quantity::Coordination => "mean coordination number [-]",
            Quantity::Stress => "axial stress [MPa]",
            Quantity::DifferenceE => "E vs rubberdem's [%]",
            Quantity::DifferenceNu => "nu vs rubberdem's [%]",
        }
    }
    fn of(self, p: &Point) -> Option<f64> {
        match self {
            Quantity::YoungModulus => p.young_modulus_pa.map(|v| 1e-6 * v),
            Quantity::PoissonRatio => p.poisson_ratio,
            Quantity::Coordination => p.coordination,
            Quantity::Stress => p.stress_pa.map(|v| 1e-6 * v),
            Quantity::DifferenceE => p.difference_e.map(|v| 100.0 * v),
            Quantity::DifferenceNu => p.difference_nu.map(|v| 100.0 * v),
        }
    }
}

/// The sources' colours (Okabe & Ito 2008, safe for the common colour
/// vision deficiencies).
pub const THEORY: RGBColor = RGBColor(0, 0, 0);
pub const PERIODIC: RGBColor = RGBColor(0, 114, 178);
pub const FINITE: RGBColor = RGBColor(213, 94, 0);
pub const LAMMPS: RGBColor = RGBColor(0, 158, 115);
pub const YADE: RGBColor = RGBColor(230, 159, 0);
pub const PAPER: RGBColor = RGBColor(204, 121, 167);
const REFERENCE: RGBColor = RGBColor(110, 110, 110);
const MEASURED: RGBColor = RGBColor(60, 60, 60);

/// The colour of a kind of series.
pub fn colour(kind: SeriesKind) -> RGBColor {
    match kind {
        SeriesKind::Periodic => PERIODIC,
        SeriesKind::Theory => THEORY,
        SeriesKind::Finite => FINITE,
        SeriesKind::Paper => PAPER,
        SeriesKind::Reference => REFERENCE,
        SeriesKind::Measured => MEASURED,
        SeriesKind::Lammps => LAMMPS,
        SeriesKind::Yade => YADE,
    }
}

/// A marker: circle, square, triangle, diamond, cross (by `shape`),
/// `size` pixels from its centre, at pixel `at` of `area`.
pub fn glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    shape: usize,
    size: i32,
    style: ShapeStyle,
) -> Result<(), Box<dyn std::error::Error + 'static>>
where
    DB::ErrorType: 'static,
{
    let (x, y) = at;
    match shape % 5 {
        0 => area.draw(&Circle::new(at, size, style))?,
        1 => area.draw(&Rectangle::new(
            [(x - size, y - size), (x + size, y + size)],
            style,
        ))?,
        2 | 3 => {
            let s = size + 1;
            let mut corners = if shape % 5 == 2 {
                vec![(x, y - s), (x + s, y + size), (x - s, y + size)]
            } else {
                vec![(x, y - s), (x + s, y), (x, y + s), (x - s, y)]
            };
            if style.filled {
                area.draw(&Polygon::new(corners, style))?;
            } else {
                // plotters fills every polygon: a hollow one is its outline.
                corners.push(corners[0]);
                area.draw(&PathElement::new(corners, style))?;
            }
        }
        _ => area.draw(&Cross::new(at, size + 1, style))?,
    }
    Ok(())
}

const WIDTH: u32 = 460;
const LEGEND: u32 = 280;
const HEIGHT: u32 = 340;
/// Characters of a legend line (11 px sans-serif in the legend's width).
const LEGEND_CHARS: usize = 40;

/// A legend label broken at spaces into lines of at most `LEGEND_CHARS`
/// (a word longer than that is a line of its own): the label is never cut.
fn legend_lines(label: &str) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in label.split(' ') {
        match lines.last_mut() {
            Some(line) if line.chars().count() + 1 + word.chars().count() <= LEGEND_CHARS => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Number formatting for ticks: short, no trailing zeros.
/// A tick label with as many decimals as the axis span needs to tell
/// neighbouring ticks apart (a narrow range far from zero, e.g. 20.00 …
/// 20.04 MPa, would otherwise repeat labels).
fn tick(v: f64, span: f64) -> String {
    let step = span / 8.0;
    // A tick at zero lands on a round-off residue (-2.2e-16): it is 0.
    if step > 0.0 && v.abs() < 1e-9 * step {
        return "0".into();
    }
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
    let xr = if sweep.x_categories.is_empty() {
        range(data.iter().flat_map(|(_, v)| v.iter().map(|p| p.0)))?
    } else {
        (0.5, sweep.x_categories.len() as f64 + 0.5)
    };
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
    let (left, _legend) = root.split_horizontally(WIDTH);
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
    // Log axes: one tick per decade; categories (cases) are labelled by
    // hand below, one per integer x, with no ticks between them.
    let categorical = !sweep.x_categories.is_empty();
    let x_ticks = if categorical {
        0
    } else if log_x {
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
    if categorical {
        let style = ("sans-serif", 12)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (k, name) in sweep.x_categories.iter().enumerate() {
            let (px, py) = chart.backend_coord(&((k + 1) as f64, yr.0));
            root.draw(&PathElement::new(vec![(px, py), (px, py + 4)], BLACK))?;
            root.draw(&Text::new(name.clone(), (px, py + 6), style.clone()))?;
        }
    }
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
    // Within a source, the series differ by marker shape (theory lines by
    // dash): by group (the packing, the first word of the label), and a
    // second series of one group (unloading after loading) hollow or dashed.
    let mut seen: Vec<(SeriesKind, String)> = Vec::new();
    let mut legend: Vec<(String, Look)> = Vec::new();
    for (k, pts) in data {
        let s = &sweep.series[*k];
        let g = group(&s.label).to_string();
        let mut groups: Vec<&String> = Vec::new();
        for (kind, name) in &seen {
            if *kind == s.kind && !groups.contains(&name) {
                groups.push(name);
            }
        }
        let shape = groups.iter().position(|n| **n == g).unwrap_or(groups.len());
        let variant = seen
            .iter()
            .filter(|(kind, n)| *kind == s.kind && *n == g)
            .count();
        seen.push((s.kind, g));
        let look = Look::of(s.kind, shape, variant);
        let pixels: Vec<(i32, i32)> = pts.iter().map(|p| chart.backend_coord(p)).collect();
        if let Some(width) = look.line {
            let style = look.colour.stroke_width(width);
            match look.dash {
                None => {
                    chart.draw_series(LineSeries::new(pts.clone(), style))?;
                }
                Some((on, off)) => {
                    chart.draw_series(DashedLineSeries::new(pts.clone(), on, off, style))?;
                }
            }
        }
        if let Some((shape, size, filled)) = look.marker {
            for &at in &pixels {
                glyph(root, at, shape, size, look.marker_style(filled))?;
                if look.ring {
                    root.draw(&Circle::new(at, 2, look.colour.filled()))?;
                }
            }
        }
        legend.push((s.label.clone(), look));
    }
    // Legend to the right of the plot, so it never hides data.
    let mut y = 24;
    for (label, look) in legend {
        let x0 = WIDTH as i32 + 8;
        if let Some(width) = look.line {
            let style = look.colour.stroke_width(width);
            let seg = vec![(x0, y), (x0 + 22, y)];
            match look.dash {
                None => root.draw(&PathElement::new(seg, style))?,
                Some(_) => {
                    for (a, b) in [(0, 6), (9, 15), (18, 22)] {
                        root.draw(&PathElement::new(vec![(x0 + a, y), (x0 + b, y)], style))?;
                    }
                }
            }
        }
        if let Some((shape, size, filled)) = look.marker {
            glyph(root, (x0 + 11, y), shape, size, look.marker_style(filled))?;
            if look.ring {
                root.draw(&Circle::new((x0 + 11, y), 2, look.colour.filled()))?;
            }
        }
        for line in legend_lines(&label) {
            root.draw(&Text::new(line, (x0 + 30, y - 6), ("sans-serif", 11)))?;
            y += 13;
        }
        y += 5;
    }
    Ok(())
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy)]
struct Look {
    colour: RGBColor,
    /// Line width, if the series is joined.
    line: Option<u32>,
    dash: Option<(u32, u32)>,
    /// (shape, size, filled), if the series has markers.
    marker: Option<(usize, i32, bool)>,
    /// The paper's ring with a dot in its centre.
    ring: bool,
}

impl Look {
    fn of(kind: SeriesKind, shape: usize, variant: usize) -> Look {
        let colour = colour(kind);
        let second = variant % 2 == 1;
        let base = Look {
            colour,
            line: None,
            dash: None,
            marker: None,
            ring: false,
        };
        match kind {
            // Continuous: a line, dashed per group.
            SeriesKind::Theory => Look {
                line: Some(2),
                dash: match shape % 3 {
                    0 => None,
                    1 => Some((7, 4)),
                    _ => Some((2, 3)),
                },
                ..base
            },
            // Discrete runs: markers.
            SeriesKind::Periodic => Look {
                marker: Some((shape, 4, second)),
                ..base
            },
            SeriesKind::Finite => Look {
                line: Some(1),
                dash: second.then_some((4, 3)),
                marker: Some((shape, 3, !second)),
                ..base
            },
            SeriesKind::Paper => Look {
                marker: Some((0, 7, false)),
                ring: true,
                ..base
            },
            SeriesKind::Reference => Look {
                line: Some(3),
                ..base
            },
            SeriesKind::Measured => Look {
                marker: Some((0, 2, true)),
                ..base
            },
            SeriesKind::Lammps => Look {
                marker: Some((shape, 4, !second)),
                ..base
            },
            // Always open and larger: where YADE and LAMMPS agree, LAMMPS's
            // dot shows inside YADE's outline (a second YADE series takes
            // the next shape instead of a fill).
            SeriesKind::Yade => Look {
                marker: Some((shape + usize::from(second), 7, false)),
                ..base
            },
        }
    }

    fn marker_style(&self, filled: bool) -> ShapeStyle {
        if filled {
            self.colour.filled()
        } else {
            self.colour.stroke_width(2)
        }
    }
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
                    PERIODIC.stroke_width(1),
                )
            }))?;
            chart.draw_series(field.points.iter().map(|p| {
                Circle::new(
                    (1e3 * (p[0] + magnify * p[2]), 1e3 * (p[1] + magnify * p[3])),
                    2,
                    PERIODIC.filled(),
                )
            }))?;
            root.present()?;
            Ok(())
        };
        draw().ok()?;
    }
    Some(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{FigureId, Series};

    fn sweep(label: &str, xs: &[f64]) -> Sweep {
        let mut s = Sweep::new(FigureId::Crosscheck, "t", "case", 1.0, String::new());
        let points = xs
            .iter()
            .map(|&x| Point {
                x,
                difference_e: Some(1e-4 * x),
                ..Point::default()
            })
            .collect();
        s.series
            .push(Series::new(label, SeriesKind::Finite, points));
        s
    }

    /// A long legend label is wrapped onto lines, every word drawn.
    #[test]
    fn legend_labels_are_wrapped_never_cut() {
        let label = "LAMMPS bpm/spring volume/factor (pair style bpm/spring with the volume factor, 22Jul2025)";
        let svg = panel(&sweep(label, &[1.0, 2.0]), Quantity::DifferenceE).unwrap();
        for word in label.split(' ') {
            assert!(svg.contains(&word.replace('&', "&amp;")), "{word} missing");
        }
        assert!(legend_lines(label)
            .iter()
            .all(|l| l.chars().count() <= LEGEND_CHARS));
        assert_eq!(legend_lines(label).join(" "), label);
    }

    /// The texts an SVG draws, trimmed.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                Some(
                    t.split_once('>')?
                        .1
                        .split_once("</text>")?
                        .0
                        .trim()
                        .to_string(),
                )
            })
            .collect()
    }

    /// Cases on the x axis are labelled 1, 2, 3 and nothing between them.
    #[test]
    fn a_categorical_axis_labels_only_its_categories() {
        let mut s = sweep("LAMMPS", &[1.0, 2.0, 3.0]);
        let between = |t: &[String]| {
            t.iter()
                .filter(|x| {
                    x.parse::<f64>()
                        .is_ok_and(|v| (1.0..=3.0).contains(&v) && v.fract() != 0.0)
                })
                .count()
        };
        let plain = texts(&panel(&s, Quantity::DifferenceE).unwrap());
        assert!(
            between(&plain) > 0,
            "a continuous axis has ticks between cases: {plain:?}"
        );
        s.x_categories = vec!["1".into(), "2".into(), "3".into()];
        let t = texts(&panel(&s, Quantity::DifferenceE).unwrap());
        assert_eq!(between(&t), 0, "{t:?}");
        for case in ["1", "2", "3"] {
            assert!(t.iter().any(|x| x == case), "{case} not drawn: {t:?}");
        }
    }
}
