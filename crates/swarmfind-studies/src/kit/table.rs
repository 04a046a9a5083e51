//! The reports' markdown tables ([`Table`]) and how their cells write numbers
//! ([`Number`], [`significant`], [`trimmed`], [`yes_no`]): fixed precision, so
//! that a report is the same text on every machine.

use std::fmt;

/// A markdown table: a header row, the `|---|` line, then a row per call of
/// [`Table::row`]; every cell's `|` is escaped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table {
    text: String,
}

/// `| a | b |` and the number of cells, with `|` in a cell escaped.
fn line<S: AsRef<str>>(cells: impl IntoIterator<Item = S>) -> (String, usize) {
    let cells: Vec<String> = cells.into_iter().map(|c| c.as_ref().replace('|', "\\|")).collect();
    (format!("| {} |\n", cells.join(" | ")), cells.len())
}

impl Table {
    /// A table with these column headings.
    pub fn new<S: AsRef<str>>(header: impl IntoIterator<Item = S>) -> Table {
        let (mut text, columns) = line(header);
        text.push('|');
        text.push_str(&"---|".repeat(columns));
        text.push('\n');
        Table { text }
    }

    /// Adds a row of these cells.
    pub fn row<S: AsRef<str>>(&mut self, cells: impl IntoIterator<Item = S>) -> &mut Table {
        self.text.push_str(&line(cells).0);
        self
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// A column of a table whose rows are `T`s: its heading, and the cell of a row.
pub type Column<T> = (&'static str, fn(&T) -> String);

/// How a report writes a number: a fixed number of decimals, a unit after it,
/// and a word for none (`None`, or a value that is not finite).
///
/// ```
/// use swarmfind_studies::kit::Number;
/// const SECONDS: Number = Number::new(2).unit("s").none("never");
/// assert_eq!(SECONDS.of(22.171), "22.17 s");
/// assert_eq!(SECONDS.of(None), "never");
/// assert_eq!(Number::new(1).of(f64::INFINITY), "-");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Number {
    decimals: usize,
    unit: &'static str,
    none: &'static str,
}

impl Number {
    /// `decimals` decimals, no unit, `-` for none.
    pub const fn new(decimals: usize) -> Number {
        Number {
            decimals,
            unit: "",
            none: "-",
        }
    }

    /// With `unit` after the number and a space (`12.50 s`).
    pub const fn unit(self, unit: &'static str) -> Number {
        Number { unit, ..self }
    }

    /// With `none` for none.
    pub const fn none(self, none: &'static str) -> Number {
        Number { none, ..self }
    }

    /// `x` as this format writes it.
    pub fn of(self, x: impl Into<Option<f64>>) -> String {
        match x.into() {
            Some(x) if x.is_finite() => {
                let n = format!("{x:.*}", self.decimals);
                if self.unit.is_empty() {
                    n
                } else {
                    format!("{n} {}", self.unit)
                }
            }
            _ => self.none.to_string(),
        }
    }
}

/// `x` to `digits` significant digits, keeping trailing zeros: `0.0270`,
/// `4.71`, `144` (3 digits); `0` for zero.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i64;
    let decimals = (digits as i64 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// `x` to at most `decimals` decimals, without trailing zeros: `3`, `12.5`.
pub fn trimmed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `yes` or `no`.
pub fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_in_markdown() {
        let mut t = Table::new(["claim", "value (m)"]);
        t.row(["|d_ij - r0|", "1.00"]).row(["", "-"]);
        assert_eq!(
            t.to_string(),
            "| claim | value (m) |\n|---|---|\n| \\|d_ij - r0\\| | 1.00 |\n|  | - |\n"
        );
    }

    #[test]
    fn numbers_with_fixed_precision() {
        let metres = Number::new(2);
        assert_eq!(metres.of(0.105_820), "0.11");
        assert_eq!(metres.of(Some(102.0)), "102.00");
        assert_eq!(metres.of(f64::NAN), "-");
        assert_eq!(Number::new(2).unit("m/s").of(3.0), "3.00 m/s");
        assert_eq!(Number::new(1).none("never").of(None), "never");
        assert_eq!(significant(0.000953477, 3), "0.000953");
        assert_eq!(significant(0.0270004, 3), "0.0270");
        assert_eq!(significant(4.713981, 3), "4.71");
        assert_eq!(significant(144.18, 3), "144");
        assert_eq!(significant(0.0, 3), "0");
        assert_eq!(significant(0.543_249_9, 5), "0.54325");
        assert_eq!(significant(12_345.6, 5), "12346");
        assert_eq!(trimmed(20.0, 3), "20");
        assert_eq!(trimmed(12.5, 3), "12.5");
        assert_eq!(trimmed(100.0, 0), "100");
        assert_eq!(yes_no(true), "yes");
    }
}
