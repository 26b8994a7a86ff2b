//! Human-friendly byte sizes.

/// Parses sizes like `"2GiB"`, `"500MB"`, `"1.5 GiB"`, `"1024"`, `"10k"`.
///
/// Binary suffixes `KiB`/`MiB`/`GiB`/`TiB`/`PiB` (also `Ki`, `Mi`, …) are powers of 1024;
/// decimal ones `KB`/`MB`/`GB`/`TB`/`PB` and `k`/`M`/`G`/`T`/`P` are powers of 1000. Suffixes are
/// case-insensitive, a trailing `B` is optional, and spaces may separate number and unit.
/// Fractions are allowed and rounded to whole bytes.
///
/// # Errors
///
/// A message naming the bad input when it is empty, has no valid number, has an unknown unit, or
/// does not fit in a `u64`.
pub fn parse_size(s: &str) -> Result<u64, String> {
    let bad = |why: &str| {
        format!("invalid size {s:?}: {why} (expected e.g. \"1024\", \"10k\", \"500MB\", \"2GiB\")")
    };
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    if num.is_empty() {
        return Err(bad("no number"));
    }
    let unit = unit.trim_start().to_ascii_lowercase();
    let unit = unit.strip_suffix('b').unwrap_or(&unit);
    let (base, exp): (u64, u32) = match unit {
        "" => (1, 0),
        "k" => (1000, 1),
        "m" => (1000, 2),
        "g" => (1000, 3),
        "t" => (1000, 4),
        "p" => (1000, 5),
        "ki" => (1024, 1),
        "mi" => (1024, 2),
        "gi" => (1024, 3),
        "ti" => (1024, 4),
        "pi" => (1024, 5),
        _ => return Err(bad("unknown unit")),
    };
    let mult = base.pow(exp);
    if num.bytes().all(|b| b.is_ascii_digit()) {
        let n: u64 = num.parse().map_err(|_| bad("number too large"))?;
        return n.checked_mul(mult).ok_or_else(|| bad("too large"));
    }
    let x: f64 = num.parse().map_err(|_| bad("not a number"))?;
    #[allow(clippy::cast_precision_loss)]
    let v = (x * mult as f64).round();
    // 2^64 is exactly representable; anything at or above it does not fit.
    if !v.is_finite() || v >= 18_446_744_073_709_551_616.0 {
        return Err(bad("too large"));
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Ok(v as u64)
}

/// Human-readable size with binary units: `"512 B"`, `"1.50 KiB"`, `"1.50 GiB"`.
#[must_use]
pub fn format_size(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    #[allow(clippy::cast_precision_loss)]
    let mut v = bytes as f64 / 1024.0;
    let mut i = 0;
    while v >= 1024.0 && i + 1 < UNITS.len() {
        v /= 1024.0;
        i += 1;
    }
    format!("{v:.2} {}", UNITS[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_plain_and_decimal_units() {
        assert_eq!(parse_size("1024"), Ok(1024));
        assert_eq!(parse_size("0"), Ok(0));
        assert_eq!(parse_size("  42 "), Ok(42));
        assert_eq!(parse_size("42B"), Ok(42));
        assert_eq!(parse_size("10k"), Ok(10_000));
        assert_eq!(parse_size("10K"), Ok(10_000));
        assert_eq!(parse_size("10kb"), Ok(10_000));
        assert_eq!(parse_size("500MB"), Ok(500_000_000));
        assert_eq!(parse_size("3G"), Ok(3_000_000_000));
        assert_eq!(parse_size("2TB"), Ok(2_000_000_000_000));
    }

    #[test]
    fn parse_binary_units_and_fractions() {
        assert_eq!(parse_size("2GiB"), Ok(2 << 30));
        assert_eq!(parse_size("2gib"), Ok(2 << 30));
        assert_eq!(parse_size("1.5 GiB"), Ok(3 << 29));
        assert_eq!(parse_size("4KiB"), Ok(4096));
        assert_eq!(parse_size("4ki"), Ok(4096));
        assert_eq!(parse_size("1MiB"), Ok(1 << 20));
        assert_eq!(parse_size("1TiB"), Ok(1 << 40));
        assert_eq!(parse_size(".5k"), Ok(500));
        assert_eq!(parse_size("1.1KiB"), Ok(1126));
    }

    #[test]
    fn parse_errors_name_the_input() {
        for bad in [
            "",
            "   ",
            "GiB",
            "-5",
            "1.2.3",
            "12 parsecs",
            "5XB",
            "1e3",
            "99999999999999999999",
            "20000PB",
            ".",
        ] {
            let e = parse_size(bad).expect_err(bad);
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }

    #[test]
    fn format_sizes() {
        assert_eq!(format_size(0), "0 B");
        assert_eq!(format_size(1023), "1023 B");
        assert_eq!(format_size(1024), "1.00 KiB");
        assert_eq!(format_size(1536), "1.50 KiB");
        assert_eq!(format_size(3 << 29), "1.50 GiB");
        assert_eq!(format_size(u64::MAX), "16.00 EiB");
        assert_eq!(parse_size(&format_size(3 << 29)), Ok(3 << 29));
    }
}
