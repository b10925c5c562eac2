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
/// with the row count (BENCHMARKS.md, "The report and the diagnosis").
pub const MAX_STATIONS: usize = 400;

/// The largest |stress| accepted \[Pa\] (10 GPa: stiffer than any rubber by
/// a factor 100, and far from overflow in squared residuals).
pub const MAX_STRESS_PA: f64 = 1e10;

/// The smallest strain range that carries a stiffness: below it double
/// precision cannot resolve the stretch of a bond (see `MIN_STRAIN`).
pub const MIN_STRAIN_RANGE: f64 = 1e-6;

/// The softest modulus accepted \[Pa\]: 1 kPa, below the softest gels;
/// a stress in MPa written under a Pa header gives a modulus of a few Pa.
pub const MIN_MODULUS_PA: f64 = 1e3;

/// A test whose first row is at this fraction of its peak strain and of
/// its peak stress starts at its peak: refused (rows in reverse order).
const START_REFUSED: f64 = 0.5;
/// From this fraction on, where the test starts is said.
const START_NOTED: f64 = 0.1;
/// A step over this fraction of the strain range and this multiple of the
/// median step is a jump no test machine makes between two samples.
const JUMP_OF_RANGE: f64 = 0.25;
const JUMP_OF_MEDIAN: f64 = 5.0;
/// Reversals are counted once the strain has moved back by this fraction
/// of its range; more than one in every `SHUFFLE_ROWS_PER_TURN` rows (and
/// more than `SHUFFLE_MIN_TURNS`) is no load path: a half cycle needs at
/// least that many rows to be resolved, and shuffled rows reverse at
/// about two rows in three.
const TURN_OF_RANGE: f64 = 0.05;
const SHUFFLE_ROWS_PER_TURN: usize = 3;
const SHUFFLE_MIN_TURNS: usize = 20;

/// The turning points of a path: reversals by more than `band` from the
/// last extreme (small wiggles of noise are not reversals).
fn turning_points(path: impl Iterator<Item = f64>, band: f64) -> usize {
    let (mut turns, mut dir, mut extreme) = (0usize, 0.0f64, f64::NAN);
    for x in path {
        if extreme.is_nan() {
            extreme = x;
            continue;
        }
        let d = x - extreme;
        if dir == 0.0 {
            if d.abs() > band {
                dir = d.signum();
                extreme = x;
            }
        } else if d * dir > 0.0 {
            extreme = x;
        } else if d.abs() > band {
            turns += 1;
            dir = -dir;
            extreme = x;
        }
    }
    turns
}

/// The columns diagnose reads, each with the header spellings it accepts
/// (lower case, separators as spaces) and its units with their factor to
/// the column's SI unit.
struct ColumnKind {
    column: &'static str,
    names: &'static [&'static str],
    /// (spellings, factor to SI, the unit's name as printed).
    units: &'static [(&'static [&'static str], f64, &'static str)],
    /// The unit a header without one is read in.
    default_unit: &'static str,
}

const FRACTION: &[(&[&str], f64, &str)] = &[
    (
        &["", "-", "1", "mm/mm", "m/m", "in/in", "fraction"],
        1.0,
        "a fraction",
    ),
    (&["%", "percent", "pct"], 0.01, "%"),
];

const KINDS: [ColumnKind; 5] = [
    ColumnKind {
        column: "strain",
        names: &[
            "strain",
            "axial strain",
            "engineering strain",
            "eng strain",
            "nominal strain",
            "tensile strain",
            "eps",
            "epsilon",
            "ε",
        ],
        units: FRACTION,
        default_unit: "a fraction",
    },
    ColumnKind {
        column: "stress_pa",
        names: &[
            "stress",
            "axial stress",
            "engineering stress",
            "eng stress",
            "nominal stress",
            "tensile stress",
            "sigma",
            "σ",
        ],
        units: &[
            (&["pa", "n/m²", "n/m2", "n/m^2"], 1.0, "Pa"),
            (&["kpa"], 1e3, "kPa"),
            (&["mpa", "n/mm²", "n/mm2", "n/mm^2"], 1e6, "MPa"),
            (&["gpa"], 1e9, "GPa"),
            (&["psi"], 6_894.757_293_168, "psi"),
        ],
        default_unit: "Pa",
    },
    ColumnKind {
        column: "lateral_strain",
        names: &[
            "lateral strain",
            "transverse strain",
            "lateral",
            "transverse",
        ],
        units: FRACTION,
        default_unit: "a fraction",
    },
    ColumnKind {
        column: "strain_rate_per_s",
        names: &["strain rate", "rate"],
        units: &[
            (&["", "1/s", "/s", "s^-1", "s-1", "per s"], 1.0, "1/s"),
            (&["%/s"], 0.01, "%/s"),
            (&["1/min", "/min", "per min"], 1.0 / 60.0, "1/min"),
            (&["%/min"], 0.01 / 60.0, "%/min"),
        ],
        default_unit: "1/s",
    },
    ColumnKind {
        column: "test",
        names: &["test", "test id", "test name", "series", "specimen"],
        units: &[(&[""], 1.0, "")],
        default_unit: "",
    },
];

/// A header cell read: which column, the factor to SI, and the unit as
/// written ("" when none was).
#[derive(Debug, Clone, PartialEq)]
struct HeaderCell {
    column: &'static str,
    factor: f64,
    unit: String,
    unit_name: &'static str,
}

/// Reads one header cell: `stress [MPa]`, `Stress (kPa)`, `stress_pa`,
/// `strain in %`, `Strain_pct`, … `Ok(None)` for a column diagnose does
/// not read; an error for a known column with a unit it does not know.
fn header_cell(cell: &str) -> Result<Option<HeaderCell>> {
    let s = cell.trim().to_lowercase();
    let (name, mut unit) = match (s.rfind(['[', '(']), s.chars().last()) {
        (Some(open), Some(']' | ')')) => (
            s[..open].trim().to_string(),
            s[open + 1..s.len() - 1].trim().to_string(),
        ),
        _ => match s.rsplit_once(" in ") {
            Some((n, u)) => (n.trim().to_string(), u.trim().to_string()),
            None => (s.clone(), String::new()),
        },
    };
    let words = |t: &str| {
        t.split([' ', '_', '-', '.'])
            .filter(|w| !w.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut name = words(&name);
    let find = |n: &str| KINDS.iter().find(|k| k.names.contains(&n));
    let mut kind = find(&name);
    if kind.is_none() && unit.is_empty() {
        // A unit as the name's last word or two: `stress_mpa`, `strain_rate_per_s`.
        let w: Vec<&str> = name.split(' ').collect();
        for tail in [1, 2] {
            if w.len() > tail {
                let (head, last) = (w[..w.len() - tail].join(" "), w[w.len() - tail..].join(" "));
                if let Some(k) = find(&head)
                    .filter(|k| k.units.iter().any(|(u, _, _)| u.contains(&last.as_str())))
                {
                    kind = Some(k);
                    (name, unit) = (head, last);
                    break;
                }
            }
        }
    }
    let Some(kind) = kind else {
        return Ok(None);
    };
    let _ = name;
    match kind
        .units
        .iter()
        .find(|(u, _, _)| u.contains(&unit.as_str()))
    {
        Some((_, factor, unit_name)) => Ok(Some(HeaderCell {
            column: kind.column,
            factor: *factor,
            unit,
            unit_name,
        })),
        None if unit.is_empty() => Ok(Some(HeaderCell {
            column: kind.column,
            factor: 1.0,
            unit,
            unit_name: kind.default_unit,
        })),
        None => {
            let known: Vec<String> = kind
                .units
                .iter()
                .map(
                    |(spellings, _, name)| match spellings.iter().find(|u| u.contains('/')) {
                        Some(alt) if !name.contains('/') => format!("{name} ({alt})"),
                        _ => name.to_string(),
                    },
                )
                .collect();
            Err(Error::invalid(
                &format!("header `{}`, unit", cell.trim()),
                &unit,
                &format!("one of {} for {}", known.join(", "), kind.column),
            ))
        }
    }
}

/// A user's mapping of a file's header cells to the columns diagnose reads
/// (`--columns`): each entry is a spelling diagnose knows, with its unit
/// (`stress [MPa]`), and the file's header cell it stands for
/// (`Spannung`), matched without regard to case.
#[derive(Debug, Clone, Default)]
pub struct Columns(Vec<(HeaderCell, String)>);

impl Columns {
    /// Parses `known=header,known=header`, e.g.
    /// `strain [%]=Dehnung,stress [MPa]=Spannung`; `field` names the flag.
    pub fn parse(field: &str, text: &str) -> Result<Columns> {
        let mut out = Vec::new();
        for entry in text.split(',').filter(|e| !e.trim().is_empty()) {
            let Some((known, header)) = entry.split_once('=') else {
                return Err(Error::invalid(
                    field,
                    entry,
                    "entries `known=header`, e.g. `strain [%]=Dehnung,stress [MPa]=Spannung`",
                ));
            };
            let Some(cell) = header_cell(known)? else {
                return Err(Error::invalid(
                    field,
                    known.trim(),
                    "a column diagnose reads on the left of `=`: strain, stress, lateral strain, strain rate or test, with a unit if it has one",
                ));
            };
            out.push((cell, header.trim().to_lowercase()));
        }
        Ok(Columns(out))
    }

    fn get(&self, cell: &str) -> Option<HeaderCell> {
        let cell = cell.trim().to_lowercase();
        self.0
            .iter()
            .find(|(_, h)| *h == cell)
            .map(|(c, _)| c.clone())
    }
}

/// The delimiter of a CSV whose first line (after comments) is `header`:
/// a tab or a semicolon where one is there (as test machines in locales
/// with a decimal comma write), else a comma.
fn delimiter(header: &str) -> u8 {
    if header.contains('\t') {
        b'\t'
    } else if header.contains(';') {
        b';'
    } else {
        b','
    }
}

fn bad(line: usize, column: &str, value: &str, allowed: &str) -> Error {
    Error::invalid(&format!("row {line}, column {column}"), value, allowed)
}

impl Dataset {
    /// Reads and checks a data file. Every fault of the file is an input
    /// fault (exit 2) naming it: missing, a folder, not UTF-8 (with the
    /// row), or a bad row.
    pub fn load(path: &std::path::Path, columns: &Columns) -> Result<(Dataset, Vec<String>)> {
        let name = path.display().to_string();
        if path.is_dir() {
            return Err(Error::DataFile {
                path: name,
                message: "is a folder, not a CSV file".into(),
            });
        }
        let bytes = std::fs::read(path).map_err(|source| Error::DataFile {
            path: name.clone(),
            message: format!("cannot read it: {source}"),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let row = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
            Error::DataFile {
                path: name.clone(),
                message: format!(
                    "row {row}: byte 0x{:02x} is not UTF-8 (save the file as UTF-8)",
                    e.as_bytes()[at]
                ),
            }
        })?;
        Self::read_with(&text, columns).map_err(|e| match e {
            Error::InvalidInput {
                field,
                value,
                allowed,
            } => Error::DataFile {
                path: name,
                message: format!("invalid value for `{field}`: {value} (allowed: {allowed})"),
            },
            other => other,
        })
    }

    /// Parses and checks the CSV text.
    pub fn parse(text: &str) -> Result<Dataset> {
        Ok(Self::read(text)?.0)
    }

    /// Parses and checks the CSV text, and says how it was read: the
    /// delimiter and decimal mark found, each header's column and unit
    /// conversion, the columns ignored, where the load path starts.
    pub fn read(text: &str) -> Result<(Dataset, Vec<String>)> {
        Self::read_with(text, &Columns::default())
    }

    /// [`read`](Self::read) with the user's mapping of header cells.
    pub fn read_with(text: &str, columns: &Columns) -> Result<(Dataset, Vec<String>)> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))
            .unwrap_or("");
        let delim = delimiter(first);
        let mut notes = Vec::new();
        match delim {
            b'\t' => notes.push("columns separated by tabs".to_string()),
            b';' => notes.push("columns separated by semicolons".to_string()),
            _ => {}
        }
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .delimiter(delim)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| Error::invalid("header row", e.to_string(), "a CSV header"))?
            .iter()
            .map(str::to_string)
            .collect();
        // Column → (position, factor to SI).
        let mut map: Vec<(&'static str, usize, f64)> = Vec::new();
        for (i, cell) in header.iter().enumerate() {
            let mapped = columns.get(cell);
            let h = match mapped {
                Some(h) => Some(h),
                None => header_cell(cell)?,
            };
            let Some(h) = h else {
                notes.push(format!(
                    "column {} `{cell}` ignored (not one diagnose reads: strain, stress, lateral strain, strain rate, test; --columns maps a header to one)",
                    i + 1
                ));
                continue;
            };
            if let Some(&(_, j, _)) = map.iter().find(|m| m.0 == h.column) {
                return Err(Error::invalid(
                    "header row",
                    format!(
                        "`{}` (column {}) and `{cell}` (column {})",
                        header[j],
                        j + 1,
                        i + 1
                    ),
                    &format!("one column for {} (two name it)", h.column),
                ));
            }
            let unit = if h.unit.is_empty() {
                let kind = KINDS.iter().find(|k| k.column == h.column).expect("a kind");
                if kind.default_unit.is_empty() {
                    String::new()
                } else {
                    format!(" (no unit given: read in {})", kind.default_unit)
                }
            } else if h.factor != 1.0 {
                format!(" in {}, × {:e}", h.unit_name, h.factor)
            } else {
                String::new()
            };
            if cell.as_str() != h.column {
                notes.push(format!(
                    "column {} `{cell}` read as {}{unit}",
                    i + 1,
                    h.column
                ));
            }
            map.push((h.column, i, h.factor));
        }
        let col = |name: &str| map.iter().find(|m| m.0 == name).map(|m| (m.1, m.2));
        let (Some(ci), Some(si)) = (col("strain"), col("stress_pa")) else {
            return Err(Error::invalid(
                "header row",
                header.join(","),
                "must name a strain and a stress column, e.g. `strain,stress_pa` or `strain [%];stress [MPa]` (or map the file's own headers with --columns \"strain [%]=Dehnung,stress [MPa]=Spannung\")",
            ));
        };
        let (li, ri, ti) = (
            col("lateral_strain"),
            col("strain_rate_per_s"),
            col("test").map(|c| c.0),
        );
        let mut decimal_comma = false;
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
            let mut num = |(i, factor): (usize, f64), name: &str| -> Result<f64> {
                let v = rec.get(i).unwrap_or("");
                // A decimal comma, where the columns are not comma-separated.
                let point = if delim != b',' && v.contains(',') && !v.contains('.') {
                    decimal_comma = true;
                    v.replace(',', ".")
                } else {
                    v.to_string()
                };
                match point.parse::<f64>() {
                    Ok(x) if x.is_finite() && (x * factor).is_finite() => Ok(x * factor),
                    _ => Err(bad(line, name, v, "a finite number")),
                }
            };
            let rate = match ri {
                Some(i) if !rec.get(i.0).unwrap_or("").is_empty() => {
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
                    Some(i) if !rec.get(i.0).unwrap_or("").is_empty() => {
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
                    "(-1, 1) (engineering strain as a fraction; a strain in % says so in its header: `strain [%]`)",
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
        if decimal_comma {
            notes.push("decimal commas read as decimal points".to_string());
        }
        let d = Dataset { tests };
        d.check_signal()?;
        notes.extend(d.check_path()?);
        Ok((d, notes))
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
        let modulus = se / ee;
        if modulus < MIN_MODULUS_PA {
            return Err(Error::invalid(
                "column stress_pa",
                format!("modulus through the origin {} Pa", crate::error::num(modulus)),
                &format!(
                    "a modulus of at least {MIN_MODULUS_PA:e} Pa, softer than any rubber or gel: the stress is almost certainly in MPa or kPa, not Pa; say its unit in the header, e.g. `stress [MPa]`"
                ),
            ));
        }
        Ok(())
    }

    /// Checks that each test's rows are a load path in time order and
    /// returns what is worth saying about it. Refused: a path that starts
    /// at its peak (rows in reverse order), a strain that jumps across
    /// most of its range in one row where the path otherwise moves in
    /// small steps (two tests pasted into one), and a strain that reverses
    /// direction at most rows (rows shuffled). Noted: a start away from
    /// rest, rows that repeat their predecessor.
    fn check_path(&self) -> Result<Vec<String>> {
        let mut notes = Vec::new();
        for (name, rows) in &self.tests {
            let label = if name.is_empty() {
                "the data".to_string()
            } else {
                format!("test `{name}`")
            };
            let peak = |f: fn(&Row) -> f64| rows.iter().map(|r| f(r).abs()).fold(0.0, f64::max);
            let (peak_e, peak_s) = (peak(|r| r.strain), peak(|r| r.stress_pa));
            let r0 = &rows[0];
            let (fe, fs) = (
                r0.strain.abs() / peak_e.max(f64::MIN_POSITIVE),
                r0.stress_pa.abs() / peak_s.max(f64::MIN_POSITIVE),
            );
            if fe >= START_REFUSED && fs >= START_REFUSED {
                return Err(Error::invalid(
                    &format!("{label}, row {}", r0.line),
                    format!("strain {}, stress {} Pa", r0.strain, crate::error::num(r0.stress_pa)),
                    &format!(
                        "a load path that starts from rest: this one starts at {:.0} % of its peak strain and {:.0} % of its peak stress (rows in reverse time order? rows run from the start of the test to its end)",
                        100.0 * fe,
                        100.0 * fs
                    ),
                ));
            }
            if fe >= START_NOTED && fs >= START_NOTED {
                notes.push(format!(
                    "{label} starts at strain {}, stress {} Pa (row {}), not from rest: the model is loaded from rest to it",
                    r0.strain,
                    crate::error::num(r0.stress_pa),
                    r0.line
                ));
            }
            let steps: Vec<f64> = rows.windows(2).map(|w| w[1].strain - w[0].strain).collect();
            let (lo, hi) = rows
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                    (a.min(r.strain), b.max(r.strain))
                });
            let range = hi - lo;
            let mut sizes: Vec<f64> = steps.iter().map(|d| d.abs()).filter(|d| *d > 0.0).collect();
            sizes.sort_by(f64::total_cmp);
            let median = sizes.get(sizes.len() / 2).copied().unwrap_or(0.0);
            if let Some(k) = steps
                .iter()
                .position(|d| d.abs() > JUMP_OF_RANGE * range && d.abs() > JUMP_OF_MEDIAN * median)
            {
                let (a, b) = (&rows[k], &rows[k + 1]);
                return Err(Error::invalid(
                    &format!("{label}, row {}", b.line),
                    format!("strain {} after {} (row {})", b.strain, a.strain, a.line),
                    &format!(
                        "a load path that moves in steps: this one jumps {:.0} % of its strain range in one row, {:.0} times its median step (rows out of time order, or two tests pasted into one: give each its own `test` label)",
                        100.0 * (b.strain - a.strain).abs() / range,
                        (b.strain - a.strain).abs() / median
                    ),
                ));
            }
            let turns = turning_points(rows.iter().map(|r| r.strain), TURN_OF_RANGE * range);
            if turns > SHUFFLE_MIN_TURNS && turns * SHUFFLE_ROWS_PER_TURN > rows.len() {
                return Err(Error::invalid(
                    &label,
                    format!("the strain reverses {turns} times in {} rows", rows.len()),
                    "rows in time order: a load path reverses only at the ends of its cycles (are the rows sorted or shuffled?)",
                ));
            }
            let repeats = rows
                .windows(2)
                .filter(|w| w[0].strain == w[1].strain && w[0].stress_pa == w[1].stress_pa)
                .count();
            if repeats > 0 {
                let first = rows
                    .windows(2)
                    .find(|w| w[0].strain == w[1].strain && w[0].stress_pa == w[1].stress_pa)
                    .map_or(0, |w| w[1].line);
                notes.push(format!(
                    "{label}: {repeats} rows repeat the row before them (the first at row {first}); kept as measured"
                ));
            }
        }
        Ok(notes)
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
