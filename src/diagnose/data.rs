//! Measured data: a CSV with a header row, `#` comment lines, columns
//! `strain` and `stress_pa` (required), `lateral_strain`,
//! `strain_rate_per_s`, `test` (optional). Rows are in time order within a
//! test. Anything else is refused with its row and column named.

use crate::error::{Error, Result};

/// One measured point.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub strain: f64,
    pub stress_pa: f64,
    pub lateral_strain: Option<f64>,
    pub strain_rate_per_s: Option<f64>,
    pub test: String,
    /// 1-based line of the CSV it came from.
    pub line: usize,
}

/// The rows grouped by test, each in time order.
#[derive(Debug, Clone, Default)]
pub struct Dataset {
    pub tests: Vec<(String, Vec<Row>)>,
}

/// The most stations a diagnosis drives through the engine. Each costs a
/// periodic-cell solve per candidate and optimiser step, so beyond this the
/// data are thinned (see [`Dataset::thinned`]) and the cost no longer grows
/// with the row count (200 stations take about 20 s on 2 cores).
pub const MAX_STATIONS: usize = 400;

/// The largest |stress| accepted \[Pa\] (10 GPa: stiffer than any rubber by
/// a factor 100, and far from overflow in squared residuals).
pub const MAX_STRESS_PA: f64 = 1e10;

/// The smallest strain range that carries a stiffness: below it double
/// precision cannot resolve the stretch of a bond (see `MIN_STRAIN`).
pub const MIN_STRAIN_RANGE: f64 = 1e-6;

const COLUMNS: [&str; 5] = [
    "strain",
    "stress_pa",
    "lateral_strain",
    "strain_rate_per_s",
    "test",
];

fn bad(line: usize, column: &str, value: &str, allowed: &str) -> Error {
    Error::invalid(&format!("row {line}, column {column}"), value, allowed)
}

impl Dataset {
    /// Reads and checks a data file. Every fault of the file is an input
    /// fault (exit 2) naming it: missing, a folder, not UTF-8 (with the
    /// row), or a bad row.
    pub fn load(path: &std::path::Path) -> Result<Dataset> {
        let name = path.display().to_string();
        if path.is_dir() {
            return Err(Error::Parse {
                path: name,
                message: "is a folder, not a CSV file".into(),
            });
        }
        let bytes = std::fs::read(path).map_err(|source| Error::ReadFile {
            path: name.clone(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let row = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
            Error::Parse {
                path: name.clone(),
                message: format!(
                    "row {row}: byte 0x{:02x} is not UTF-8 (save the file as UTF-8)",
                    e.as_bytes()[at]
                ),
            }
        })?;
        Self::parse(&text).map_err(|e| match e {
            Error::InvalidInput {
                field,
                value,
                allowed,
            } => Error::Parse {
                path: name,
                message: format!("invalid value for `{field}`: {value} (allowed: {allowed})"),
            },
            other => other,
        })
    }

    /// Parses and checks the CSV text.
    pub fn parse(text: &str) -> Result<Dataset> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| Error::invalid("header row", e.to_string(), "a CSV header"))?
            .iter()
            .map(str::to_string)
            .collect();
        for h in &header {
            if !COLUMNS.contains(&h.as_str()) {
                return Err(Error::invalid(
                    "header row, column",
                    h,
                    &format!("one of {COLUMNS:?}"),
                ));
            }
        }
        let col = |name: &str| header.iter().position(|h| h == name);
        let (Some(ci), Some(si)) = (col("strain"), col("stress_pa")) else {
            return Err(Error::invalid(
                "header row",
                header.join(","),
                "must name the columns strain and stress_pa",
            ));
        };
        let (li, ri, ti) = (col("lateral_strain"), col("strain_rate_per_s"), col("test"));
        let mut tests: Vec<(String, Vec<Row>)> = Vec::new();
        for rec in reader.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line() as usize);
                Error::invalid(
                    &format!("row {line}"),
                    e.to_string(),
                    "a CSV record with one value per header column",
                )
            })?;
            let line = rec.position().map_or(0, |p| p.line() as usize);
            let num = |i: usize, name: &str| -> Result<f64> {
                let v = rec.get(i).unwrap_or("");
                match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(bad(line, name, v, "a finite number")),
                }
            };
            let rate = match ri {
                Some(i) if !rec.get(i).unwrap_or("").is_empty() => {
                    let r = num(i, "strain_rate_per_s")?;
                    if r <= 0.0 {
                        return Err(bad(
                            line,
                            "strain_rate_per_s",
                            &r.to_string(),
                            "> 0 [1/s] (a rate magnitude)",
                        ));
                    }
                    Some(r)
                }
                _ => None,
            };
            let row = Row {
                strain: num(ci, "strain")?,
                stress_pa: num(si, "stress_pa")?,
                lateral_strain: match li {
                    Some(i) if !rec.get(i).unwrap_or("").is_empty() => {
                        Some(num(i, "lateral_strain")?)
                    }
                    _ => None,
                },
                strain_rate_per_s: rate,
                test: ti.and_then(|i| rec.get(i)).unwrap_or("").to_string(),
                line,
            };
            if row.stress_pa.abs() > MAX_STRESS_PA {
                return Err(bad(
                    line,
                    "stress_pa",
                    &row.stress_pa.to_string(),
                    &format!("within ±{MAX_STRESS_PA:e} [Pa] (nominal stress, tension positive)"),
                ));
            }
            if row.strain.abs() >= 1.0 {
                return Err(bad(
                    line,
                    "strain",
                    &row.strain.to_string(),
                    "(-1, 1) (engineering strain as a fraction)",
                ));
            }
            match tests.iter_mut().find(|(t, _)| *t == row.test) {
                Some((_, rows)) => rows.push(row),
                None => tests.push((row.test.clone(), vec![row])),
            }
        }
        let n: usize = tests.iter().map(|t| t.1.len()).sum();
        if n < 5 {
            return Err(Error::invalid("rows", n, "at least 5 data points"));
        }
        let with_lateral = tests
            .iter()
            .flat_map(|t| &t.1)
            .filter(|r| r.lateral_strain.is_some())
            .count();
        if with_lateral != 0 && with_lateral != n {
            return Err(Error::invalid(
                "column lateral_strain",
                format!("{with_lateral} of {n} rows"),
                "on every row or on none",
            ));
        }
        let d = Dataset { tests };
        d.check_signal()?;
        Ok(d)
    }

    /// Refuses data that carry no measurable stiffness, saying what is
    /// missing: no strain range, no stress signal, or stress falling as
    /// strain grows (a negative modulus no bond law has).
    fn check_signal(&self) -> Result<()> {
        let (lo, hi) = self
            .rows()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.strain), b.max(r.strain))
            });
        if hi - lo < MIN_STRAIN_RANGE {
            return Err(Error::invalid(
                "column strain",
                format!("all values in [{lo:e}, {hi:e}]"),
                &format!("a strain range of at least {MIN_STRAIN_RANGE:e}: the data carry no stiffness without one"),
            ));
        }
        let peak = self.rows().map(|r| r.stress_pa.abs()).fold(0.0, f64::max);
        if peak == 0.0 || self.stress_range() <= 1e-9 * peak {
            return Err(Error::invalid(
                "column stress_pa",
                format!(
                    "every value is {}",
                    self.rows().next().map_or(0.0, |r| r.stress_pa)
                ),
                "a stress that changes with strain (no stress signal in the data)",
            ));
        }
        // The secant through the origin, Σσε/Σε²: a material pulled in
        // tension and pushed in compression stiffens positively.
        let (se, ee) = self.rows().fold((0.0, 0.0), |(a, b), r| {
            (a + r.stress_pa * r.strain, b + r.strain * r.strain)
        });
        if se <= 0.0 {
            return Err(Error::invalid(
                "column stress_pa",
                format!("modulus through the origin {:.4e} Pa", se / ee),
                "stress that grows with strain (tension positive in both columns): this one falls",
            ));
        }
        Ok(())
    }

    /// At most `max` rows: every k-th row of each test (k the smallest
    /// stride that fits), always keeping each test's first and last rows
    /// and its strain reversals (turning points), so that loops, unloading
    /// and the end of each test survive. The rows kept are raw points, so
    /// the noise read from them (second differences) is the noise of one
    /// point, as the residual statistics assume. Returns the data unchanged
    /// (and None) when they fit, else with the rule applied as text.
    pub fn thinned(&self, max: usize) -> (Dataset, Option<String>) {
        let n = self.len();
        if n <= max {
            return (self.clone(), None);
        }
        let mut stride = n.div_ceil(max);
        loop {
            let tests: Vec<(String, Vec<Row>)> = self
                .tests
                .iter()
                .map(|(name, rows)| {
                    let keep: Vec<Row> = rows
                        .iter()
                        .enumerate()
                        .filter(|&(k, _)| {
                            let turning = k > 0
                                && k + 1 < rows.len()
                                && (rows[k].strain - rows[k - 1].strain)
                                    * (rows[k + 1].strain - rows[k].strain)
                                    < 0.0;
                            k % stride == 0 || k + 1 == rows.len() || turning
                        })
                        .map(|(_, r)| r.clone())
                        .collect();
                    (name.clone(), keep)
                })
                .collect();
            let d = Dataset { tests };
            if d.len() <= max || stride >= n {
                let rule = format!(
                    "{} of {n} rows used: every {stride}th row of each test, with its first and last rows and its strain reversals (at most {max} stations)",
                    d.len()
                );
                return (d, Some(rule));
            }
            stride += 1;
        }
    }

    pub fn len(&self) -> usize {
        self.tests.iter().map(|t| t.1.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn has_lateral(&self) -> bool {
        self.rows().any(|r| r.lateral_strain.is_some())
    }

    pub fn rows(&self) -> impl Iterator<Item = &Row> {
        self.tests.iter().flat_map(|t| t.1.iter())
    }

    /// Stations (strain, time since the previous one) of each test: the
    /// time from |Δε| / rate (0 without a rate: no clock).
    pub fn stations(&self) -> Vec<Vec<(f64, f64)>> {
        self.tests
            .iter()
            .map(|(_, rows)| {
                let mut last = 0.0;
                rows.iter()
                    .map(|r| {
                        let dt = r
                            .strain_rate_per_s
                            .map_or(0.0, |rate| (r.strain - last).abs() / rate);
                        last = r.strain;
                        (r.strain, dt)
                    })
                    .collect()
            })
            .collect()
    }

    /// Range of the measured stress \[Pa\].
    pub fn stress_range(&self) -> f64 {
        let (lo, hi) = self
            .rows()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.stress_pa), b.max(r.stress_pa))
            });
        hi - lo
    }
}
