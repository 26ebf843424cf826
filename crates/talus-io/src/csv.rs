//! Particle CSV files: a header naming the columns, then one particle per line.
//!
//! Required: `id,x,y,z`. Optional: `vx,vy,vz,wx,wy,wz,diameter,fixed,qw,qx,qy,qz`, and for
//! reading a Talus `final.csv` back: `radius` (instead of `diameter`) and `shape`. Blank lines
//! and lines starting with `#` are skipped.

use crate::error::InputError;
use std::path::Path;

/// One row.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvParticle {
    /// Stable id.
    pub id: u64,
    /// Position.
    pub pos: [f64; 3],
    /// Velocity.
    pub vel: [f64; 3],
    /// Angular velocity.
    pub omega: [f64; 3],
    /// Diameter, if given.
    pub diameter: Option<f64>,
    /// Fixed flag.
    pub fixed: bool,
    /// Orientation quaternion (w, x, y, z), normalised, if given.
    pub quat: Option<[f64; 4]>,
    /// Shape name, if the file has a `shape` column.
    pub shape: Option<String>,
    /// Line number (1-based) for messages.
    pub line: usize,
}

const KNOWN: [&str; 18] = [
    "id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "diameter", "radius", "fixed", "qw", "qx", "qy", "qz",
    "shape",
];

/// Reads a particle CSV file.
pub fn read(path: &Path) -> Result<Vec<CsvParticle>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(
            path,
            "",
            format!("cannot read the particle file: {e}"),
            "check the path (relative paths are relative to the scene file)",
        )
    })?;
    parse(&text, path)
}

/// Parses particle CSV text.
pub fn parse(text: &str, path: &Path) -> Result<Vec<CsvParticle>, InputError> {
    let err = |line: usize, msg: String, hint: &str| InputError::new(path, format!("line {line}"), msg, hint);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines.next().ok_or_else(|| {
        InputError::new(
            path,
            "",
            "the file is empty",
            "start with a header line such as id,x,y,z",
        )
    })?;
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
    let mut index = [usize::MAX; 18];
    for (k, c) in cols.iter().enumerate() {
        let Some(pos) = KNOWN.iter().position(|n| n == c) else {
            return Err(err(
                hline,
                format!("unknown column '{c}'"),
                "columns are id,x,y,z and optionally vx,vy,vz,wx,wy,wz,diameter,fixed,qw,qx,qy,qz",
            ));
        };
        if index[pos] != usize::MAX {
            return Err(err(
                hline,
                format!("column '{c}' appears twice"),
                "remove the duplicate column",
            ));
        }
        index[pos] = k;
    }
    for req in ["id", "x", "y", "z"] {
        if index[KNOWN.iter().position(|n| *n == req).unwrap_or(0)] == usize::MAX {
            return Err(err(
                hline,
                format!("required column '{req}' is missing"),
                "the header must name id,x,y,z",
            ));
        }
    }
    let col = |name: &str| index[KNOWN.iter().position(|n| *n == name).unwrap_or(0)];
    let (ci_d, ci_r) = (col("diameter"), col("radius"));
    if ci_d != usize::MAX && ci_r != usize::MAX {
        return Err(err(
            hline,
            "both 'diameter' and 'radius' columns".into(),
            "keep one of them",
        ));
    }
    let qcols = [col("qw"), col("qx"), col("qy"), col("qz")];
    let nq = qcols.iter().filter(|&&c| c != usize::MAX).count();
    if nq != 0 && nq != 4 {
        return Err(err(
            hline,
            "incomplete quaternion columns".into(),
            "give all four of qw,qx,qy,qz or none",
        ));
    }
    let mut out = Vec::new();
    for (ln, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != cols.len() {
            return Err(err(
                ln,
                format!("{} values for {} columns", fields.len(), cols.len()),
                "every line needs one value per header column",
            ));
        }
        let num = |c: usize, name: &str| -> Result<f64, InputError> {
            let s = fields[c];
            let v: f64 = s.parse().map_err(|_| {
                err(
                    ln,
                    format!("column '{name}': '{s}' is not a number"),
                    "write plain numbers such as 0.0125 or 1e-3",
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    ln,
                    format!("column '{name}': value '{s}' is not finite"),
                    "replace NaN/inf by a finite number",
                ));
            }
            Ok(v)
        };
        let opt = |name: &str| -> Result<f64, InputError> {
            let c = col(name);
            if c == usize::MAX {
                Ok(0.0)
            } else {
                num(c, name)
            }
        };
        let ids = fields[col("id")];
        let id: u64 = ids.parse().map_err(|_| {
            err(
                ln,
                format!("column 'id': '{ids}' is not a non-negative integer"),
                "ids are integers such as 1, 2, 3",
            )
        })?;
        let diameter = if ci_d != usize::MAX {
            Some(num(ci_d, "diameter")?)
        } else if ci_r != usize::MAX {
            Some(2.0 * num(ci_r, "radius")?)
        } else {
            None
        };
        if let Some(d) = diameter {
            if d <= 0.0 {
                return Err(err(
                    ln,
                    format!("diameter {d} is not positive"),
                    "particle sizes must be > 0",
                ));
            }
        }
        let fixed = match col("fixed") {
            usize::MAX => false,
            c => match fields[c] {
                "0" | "false" => false,
                "1" | "true" => true,
                s => {
                    return Err(err(
                        ln,
                        format!("column 'fixed': '{s}' is not 0 or 1"),
                        "write 0 (free) or 1 (fixed)",
                    ))
                }
            },
        };
        let quat = if nq == 4 {
            let q = [
                num(qcols[0], "qw")?,
                num(qcols[1], "qx")?,
                num(qcols[2], "qy")?,
                num(qcols[3], "qz")?,
            ];
            let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
            if (n - 1.0).abs() > 1e-3 {
                return Err(err(
                    ln,
                    format!("quaternion has norm {n}, not 1"),
                    "give a unit quaternion qw,qx,qy,qz",
                ));
            }
            Some([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
        } else {
            None
        };
        out.push(CsvParticle {
            id,
            pos: [num(col("x"), "x")?, num(col("y"), "y")?, num(col("z"), "z")?],
            vel: [opt("vx")?, opt("vy")?, opt("vz")?],
            omega: [opt("wx")?, opt("wy")?, opt("wz")?],
            diameter,
            fixed,
            quat,
            shape: match col("shape") {
                usize::MAX => None,
                c => Some(fields[c].to_string()),
            },
            line: ln,
        });
    }
    // duplicate ids within the file
    let mut ids: Vec<(u64, usize)> = out.iter().map(|p| (p.id, p.line)).collect();
    ids.sort_unstable();
    for w in ids.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(err(
                w[1].1,
                format!("duplicate id {} (first on line {})", w[0].0, w[0].1),
                "every particle needs its own id",
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(t: &str) -> Result<Vec<CsvParticle>, InputError> {
        parse(t, Path::new("parts.csv"))
    }

    #[test]
    fn reads_required_and_optional_columns() {
        let v =
            p("# comment\nid,x,y,z,diameter,fixed,vx\n1,0.1,0.2,0.3,0.025,0,1.5\n\n2, 1e-3 ,0,0,0.02,1,0\n").unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].pos, [0.1, 0.2, 0.3]);
        assert_eq!(v[0].vel, [1.5, 0.0, 0.0]);
        assert_eq!(v[1].diameter, Some(0.02));
        assert!(v[1].fixed && !v[0].fixed);
        assert_eq!(v[1].line, 5);
        let v = p("id,x,y,z,radius,qw,qx,qy,qz,shape\n7,0,0,0,0.5,1,0,0,0,ball\n").unwrap();
        assert_eq!(v[0].diameter, Some(1.0));
        assert_eq!(v[0].quat, Some([1.0, 0.0, 0.0, 0.0]));
        assert_eq!(v[0].shape.as_deref(), Some("ball"));
    }

    #[test]
    fn bad_input_names_the_line_and_the_fix() {
        let cases = [
            ("id,x,y,z\n1,0,0,nan\n", "line 2", "not finite"),
            ("id,x,y,z\n1,0,0,abc\n", "line 2", "not a number"),
            ("id,x,y,z\n1,0,0\n", "line 2", "3 values for 4 columns"),
            ("id,x,y\n1,0,0\n", "line 1", "'z' is missing"),
            ("id,x,y,z,colour\n1,0,0,0,red\n", "line 1", "unknown column 'colour'"),
            ("id,x,y,z\n1,0,0,0\n1,1,1,1\n", "line 3", "duplicate id 1"),
            ("id,x,y,z\n-1,0,0,0\n", "line 2", "non-negative integer"),
            ("id,x,y,z,diameter\n1,0,0,0,-0.1\n", "line 2", "not positive"),
            ("id,x,y,z,fixed\n1,0,0,0,2\n", "line 2", "not 0 or 1"),
            ("id,x,y,z,qw,qx\n1,0,0,0,1,0\n", "line 1", "quaternion"),
            ("id,x,y,z,qw,qx,qy,qz\n1,0,0,0,2,0,0,0\n", "line 2", "norm"),
            ("", "", "empty"),
        ];
        for (text, loc, what) in cases {
            let e = p(text).unwrap_err();
            let msg = e.to_string();
            assert!(
                msg.contains("parts.csv") && msg.contains(loc) && msg.contains(what) && msg.contains("fix:"),
                "{text:?}: {msg}"
            );
        }
    }
}
