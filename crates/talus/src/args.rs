//! Value parsers of the numeric command-line options: each takes any text (negative numbers
//! included: the options are declared with `allow_hyphen_values`), checks its range and says
//! what is wrong and how to fix it. clap prints the message after "invalid value 'X' for
//! '--option <V>'" and exits with status 2.

/// Largest `--threads`.
pub const MAX_THREADS: usize = 1024;

/// Largest coordinate, length or translation accepted on the command line [m or file units].
pub const MAX_LENGTH: f64 = 1e12;

/// Largest `--density`.
pub const MAX_DENSITY: f64 = 1e30;

/// `s` as a finite number.
pub fn number(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v: f64 = t
        .parse()
        .map_err(|_| format!("'{s}' is not a number\n  fix: write a plain number such as 0.5 or 1e-3"))?;
    if !v.is_finite() {
        return Err(format!("'{s}' is not a finite number\n  fix: give a finite number"));
    }
    Ok(v)
}

/// A number in (0, max].
fn positive(s: &str, max: f64, fix: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v <= 0.0 {
        return Err(format!("must be positive (got {v})\n  fix: {fix}"));
    }
    if v > max {
        return Err(format!("must be at most {max:e} (got {v:e})\n  fix: {fix}"));
    }
    Ok(v)
}

/// `--threads N`: a whole number from 1 to [`MAX_THREADS`].
pub fn threads(s: &str) -> Result<usize, String> {
    let fix =
        format!("give a whole number of threads from 1 to {MAX_THREADS}, or leave --threads out to use all cores");
    let t = s.trim();
    if let Ok(v) = t.parse::<i128>() {
        if v < 1 {
            return Err(format!("must be at least 1 (got {v})\n  fix: {fix}"));
        }
        if v > MAX_THREADS as i128 {
            return Err(format!("must be at most {MAX_THREADS} (got {v})\n  fix: {fix}"));
        }
        return Ok(v as usize);
    }
    Err(format!("'{s}' is not a whole number\n  fix: {fix}"))
}

/// `--density RHO` in (0, [`MAX_DENSITY`]].
pub fn density(s: &str) -> Result<f64, String> {
    positive(s, MAX_DENSITY, "give the density in kg/m3, e.g. --density 2650")
}

/// `--scale S`: positive and finite (the scaled mesh's size is checked when it is read).
pub fn scale(s: &str) -> Result<f64, String> {
    positive(s, f64::MAX, "e.g. --scale 0.001 for a file in mm")
}

/// `--cell H`: positive and finite (the grid it makes is checked against the mesh).
pub fn cell(s: &str) -> Result<f64, String> {
    positive(
        s,
        f64::MAX,
        "give the grid cell size in the units of the (scaled) mesh, e.g. --cell 0.0005",
    )
}

/// `--base-radius R` in (0, [`MAX_LENGTH`]].
pub fn base_radius(s: &str) -> Result<f64, String> {
    positive(s, MAX_LENGTH, "give the base radius in m, e.g. --base-radius 0.3")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_messages() {
        assert_eq!(threads("4"), Ok(4));
        for bad in ["-1", "0", "1.5", "1e3", "99999999999999999999999", "x", "2000"] {
            let e = threads(bad).unwrap_err();
            assert!(e.contains("fix:"), "{bad}: {e}");
        }
        assert!(threads("-1").unwrap_err().contains("at least 1"));
        assert!(scale("-1").unwrap_err().contains("must be positive"));
        assert!(scale("nan").unwrap_err().contains("not a finite number"));
        assert!(scale("inf").unwrap_err().contains("not a finite number"));
        assert!(density("1e300").unwrap_err().contains("at most"));
        assert_eq!(cell("1e-3"), Ok(1e-3));
        assert!(base_radius("-0.0").unwrap_err().contains("positive"));
    }
}
