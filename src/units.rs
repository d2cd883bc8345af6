//! Numbers with units on the command line: [`parse_quantity`], [`parse_range`] and [`parse_list`]
//! of a quantity of kind [`Dim`]; [`trimmed`] prints one back.
//!
//! Inside glidelab everything is SI (kg, m, s, rad). At the command line a number may carry a unit
//! suffix (`20g`, `6mm`, `0.6cm`, `-30deg`, `0.25m/s`); a plain number is taken in SI units, except
//! angles, which users give in degrees (a plain `-25` is -25 degrees; `-0.4rad` is radians).

use std::fmt;

use crate::error::{Error, Result};

/// The physical kind of a command-line quantity; it decides which suffixes are accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// kg (g, mg).
    Mass,
    /// m (cm, mm, km).
    Length,
    /// rad (deg; plain numbers are degrees).
    Angle,
    /// m/s (cm/s, mm/s).
    Speed,
    /// s (ms, min).
    Time,
    /// Pa (kPa, mbar, dbar, bar).
    Pressure,
    /// m^3 (l, cc, cm3, ml).
    Volume,
    /// A plain number.
    Dimensionless,
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Dim::Mass => "mass (kg, g, mg)",
            Dim::Length => "length (m, cm, mm)",
            Dim::Angle => "angle (deg, rad; plain numbers are degrees)",
            Dim::Speed => "speed (m/s, cm/s, mm/s)",
            Dim::Time => "time (s, ms, min)",
            Dim::Pressure => "pressure (Pa, kPa, mbar, dbar, bar)",
            Dim::Volume => "volume (m^3, l, cc, cm3, ml)",
            Dim::Dimensionless => "plain number",
        };
        f.write_str(s)
    }
}

fn suffixes(dim: Dim) -> &'static [(&'static str, f64)] {
    const DEG: f64 = std::f64::consts::PI / 180.0;
    match dim {
        Dim::Mass => &[("kg", 1.0), ("mg", 1e-6), ("g", 1e-3)],
        Dim::Length => &[("mm", 1e-3), ("cm", 1e-2), ("km", 1e3), ("m", 1.0)],
        Dim::Angle => &[("deg", DEG), ("°", DEG), ("rad", 1.0), ("", DEG)],
        Dim::Speed => &[("mm/s", 1e-3), ("cm/s", 1e-2), ("m/s", 1.0)],
        Dim::Time => &[("ms", 1e-3), ("min", 60.0), ("s", 1.0)],
        Dim::Pressure => &[("Pa", 1.0), ("kPa", 1e3), ("mbar", 100.0), ("dbar", 1e4), ("bar", 1e5)],
        Dim::Volume => &[
            ("m^3", 1.0),
            ("m3", 1.0),
            ("l", 1e-3),
            ("L", 1e-3),
            ("cc", 1e-6),
            ("cm3", 1e-6),
            ("ml", 1e-6),
        ],
        Dim::Dimensionless => &[],
    }
}

/// The factor that takes a value in `unit` to SI units for a quantity of kind `dim` (radians for
/// angles), or None for a unit glidelab does not know: the one table behind the command line's
/// suffixes and the unit keys of log mappings (campaign.toml's `[log]`, a flight log's columns).
pub fn factor(dim: Dim, unit: &str) -> Option<f64> {
    suffixes(dim)
        .iter()
        .find(|(s, _)| !s.is_empty() && *s == unit)
        .map(|(_, k)| *k)
}

/// A mass from the command line (kg, or with a unit: `20g`); for clap's value parsers.
pub fn mass(text: &str) -> Result<f64> {
    parse_quantity(text, Dim::Mass)
}
/// A length from the command line (m, or with a unit: `6mm`).
pub fn length(text: &str) -> Result<f64> {
    parse_quantity(text, Dim::Length)
}
/// An angle from the command line (degrees, or with a unit: `-0.4rad`), in radians.
pub fn angle(text: &str) -> Result<f64> {
    parse_quantity(text, Dim::Angle)
}
/// A speed from the command line (m/s, or with a unit: `30cm/s`).
pub fn speed(text: &str) -> Result<f64> {
    parse_quantity(text, Dim::Speed)
}
/// A time from the command line (s, or with a unit: `250ms`).
pub fn time(text: &str) -> Result<f64> {
    parse_quantity(text, Dim::Time)
}

/// Parses `text` as a quantity of kind `dim` and returns it in SI units.
///
/// ```
/// use glidelab::units::{parse_quantity, Dim};
/// assert!((parse_quantity("20g", Dim::Mass).unwrap() - 0.02).abs() < 1e-15);
/// assert!((parse_quantity("-25deg", Dim::Angle).unwrap() + 25f64.to_radians()).abs() < 1e-15);
/// assert!(parse_quantity("20 furlongs", Dim::Length).is_err());
/// ```
pub fn parse_quantity(text: &str, dim: Dim) -> Result<f64> {
    let t = text.trim();
    if t.is_empty() {
        return Err(Error::input(format!("empty value where a {dim} was expected")));
    }
    // The unit is the trailing run of letters, '/' and '°'; the rest must be a number.
    let split = t
        .char_indices()
        .rev()
        .take_while(|&(_, c)| c.is_alphabetic() || c == '/' || c == '°')
        .last()
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .trim()
        .parse()
        .map_err(|_| Error::input(format!("'{text}' is not a number (expected a {dim})")))?;
    let unit = unit.trim();
    if unit.is_empty() && dim != Dim::Angle {
        return Ok(value);
    }
    suffixes(dim)
        .iter()
        .find(|(s, _)| *s == unit)
        .map(|(_, k)| value * k)
        .ok_or_else(|| Error::input(format!("'{text}': unknown unit '{unit}' for a {dim}")))
}

/// The most values a range may hold (a scan over a million values of one control is already more
/// than anyone waits for; the limit keeps a typo from asking for terabytes).
pub(crate) const MAX_RANGE_COUNT: usize = 1_000_000;

/// A closed range `A:B:N` of N evenly spaced values (N = 1 gives A alone).
pub fn parse_range(text: &str, dim: Dim) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() != 3 {
        return Err(Error::input(format!(
            "'{text}': a range is START:STOP:COUNT, for example 10g:40g:4"
        )));
    }
    let a = parse_quantity(parts[0], dim)?;
    let b = parse_quantity(parts[1], dim)?;
    let n: usize = parts[2].trim().parse().map_err(|_| {
        Error::input(format!(
            "'{text}': the count '{}' is not a positive whole number",
            parts[2]
        ))
    })?;
    match n {
        0 => Err(Error::input(format!("'{text}': the count must be at least 1"))),
        n if n > MAX_RANGE_COUNT => Err(Error::input(format!(
            "'{text}': at most {MAX_RANGE_COUNT} values in a range"
        ))),
        1 => Ok(vec![a]),
        _ => Ok((0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()),
    }
}

/// A comma-separated list of quantities.
pub fn parse_list(text: &str, dim: Dim) -> Result<Vec<f64>> {
    text.split(',').map(|s| parse_quantity(s, dim)).collect()
}

/// `v` to three decimals with the trailing zeros cut (`6`, `2.7`, `0.3`): how glidelab prints a
/// length in m or a setting in g or mm, so that 0.8 - 0.5 reads 0.3 and not 0.30000000000000004.
pub fn trimmed(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// `v` with seven significant digits: fixed where that reads well (1e-3 to 1e5), else in
/// exponent form.
pub fn significant(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (6 - v.abs().log10().floor() as i32).clamp(0, 9) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.6e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_read_as_printed() {
        assert_eq!(significant(70.1039374), "70.10394");
        assert_eq!(significant(0.15097719), "0.1509772");
        assert_eq!(significant(-6.438324497), "-6.438324");
        assert_eq!(significant(4.04593e-10), "4.045930e-10");
        assert_eq!(significant(0.0), "0");
    }

    #[test]
    fn trimmed_prints_to_three_decimals_without_trailing_zeros() {
        for (v, want) in [
            (6.0, "6"),
            (3.2, "3.2"),
            (0.8 - 0.5, "0.3"),
            (2.6987, "2.699"),
            (-0.0001, "0"),
            (-12.5, "-12.5"),
            (0.0005, "0.001"),
        ] {
            assert_eq!(trimmed(v), want, "{v}");
        }
    }

    #[test]
    fn suffixes_convert_to_si() {
        let cases = [
            ("20g", Dim::Mass, 0.02),
            ("0.02", Dim::Mass, 0.02),
            ("-15g", Dim::Mass, -0.015),
            ("6mm", Dim::Length, 0.006),
            ("0.6cm", Dim::Length, 0.006),
            ("1.5e-3m", Dim::Length, 0.0015),
            ("2e-3", Dim::Length, 0.002),
            ("30cm/s", Dim::Speed, 0.3),
            ("250ms", Dim::Time, 0.25),
            ("2min", Dim::Time, 120.0),
        ];
        for (text, dim, want) in cases {
            let got = parse_quantity(text, dim).unwrap();
            assert!((got - want).abs() < 1e-12, "{text}: {got} != {want}");
        }
        let d = parse_quantity("-30deg", Dim::Angle).unwrap();
        assert!((d + 30f64.to_radians()).abs() < 1e-15);
        let plain = parse_quantity("-30", Dim::Angle).unwrap();
        assert_eq!(plain, d);
        assert_eq!(parse_quantity("0.5rad", Dim::Angle).unwrap(), 0.5);
    }

    #[test]
    fn bad_units_are_named() {
        let e = parse_quantity("20mm", Dim::Mass).unwrap_err().to_string();
        assert!(e.contains("unknown unit 'mm'"), "{e}");
        assert!(parse_quantity("abc", Dim::Mass)
            .unwrap_err()
            .to_string()
            .contains("not a number"));
        assert!(parse_range("1:2", Dim::Mass).is_err());
        assert!(parse_range("1:2:0", Dim::Mass).is_err());
        assert!(parse_range("1:2:99999999999999", Dim::Mass)
            .unwrap_err()
            .to_string()
            .contains("at most"));
    }

    #[test]
    fn ranges_are_inclusive() {
        let r = parse_range("10g:40g:4", Dim::Mass).unwrap();
        assert_eq!(r.len(), 4);
        assert!((r[0] - 0.01).abs() < 1e-15 && (r[3] - 0.04).abs() < 1e-15);
        assert!((r[1] - 0.02).abs() < 1e-15);
        assert_eq!(parse_range("5mm:9mm:1", Dim::Length).unwrap(), vec![0.005]);
        let l = parse_list("0.5,1,2,4", Dim::Dimensionless).unwrap();
        assert_eq!(l, vec![0.5, 1.0, 2.0, 4.0]);
    }
}
