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
    let text = crate::text::read(
        path,
        "the particle file",
        "check the path (relative paths are relative to the scene file)",
    )?;
    parse(&text, path)
}

/// Parses particle CSV text.
pub fn parse(text: &str, path: &Path) -> Result<Vec<CsvParticle>, InputError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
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
    let h = Header::parse(header).map_err(|(msg, hint)| line_error(path, hline, msg, hint))?;
    let mut out = Vec::new();
    for (ln, l) in lines {
        out.push(h.row(l, ln).map_err(|(msg, hint)| line_error(path, ln, msg, hint))?);
    }
    // duplicate ids within the file
    let mut ids: Vec<(u64, usize)> = out.iter().map(|p| (p.id, p.line)).collect();
    ids.sort_unstable();
    for w in ids.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(line_error(
                path,
                w[1].1,
                format!("duplicate id {} (first on line {})", w[0].0, w[0].1),
                "every particle needs its own id",
            ));
        }
    }
    Ok(out)
}

fn line_error(path: &Path, line: usize, msg: String, hint: &str) -> InputError {
    InputError::new(path, format!("line {line}"), msg, hint)
}

/// A problem with one line: (what, how to fix it).
type LineError = (String, &'static str);

/// The columns of a file, by position in [`KNOWN`] (`usize::MAX`: absent).
struct Header {
    ncols: usize,
    index: [usize; 18],
    /// Columns qw, qx, qy, qz, when all four are present.
    quat: Option<[usize; 4]>,
}

impl Header {
    fn parse(header: &str) -> Result<Header, LineError> {
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
        let mut index = [usize::MAX; 18];
        for (k, c) in cols.iter().enumerate() {
            let Some(pos) = KNOWN.iter().position(|n| n == c) else {
                if cols.len() == 1 && (c.contains(';') || c.contains('\t')) {
                    return Err((
                        format!("the header '{}' is not separated by commas", c.escape_debug()),
                        "separate the columns with commas (spreadsheets: export as CSV, comma-separated)",
                    ));
                }
                // invisible characters (a no-break space, a zero-width space) are shown escaped
                let shown = if c.chars().all(|ch| ch.is_ascii_graphic()) {
                    c.clone()
                } else {
                    format!("{} (has invisible or non-ASCII characters)", c.escape_debug())
                };
                return Err((
                    format!("unknown column '{shown}'"),
                    "columns are id,x,y,z and optionally vx,vy,vz,wx,wy,wz,diameter,fixed,qw,qx,qy,qz",
                ));
            };
            if index[pos] != usize::MAX {
                return Err((format!("column '{c}' appears twice"), "remove the duplicate column"));
            }
            index[pos] = k;
        }
        let mut h = Header {
            ncols: cols.len(),
            index,
            quat: None,
        };
        for req in ["id", "x", "y", "z"] {
            if h.col(req) == usize::MAX {
                return Err((
                    format!("required column '{req}' is missing"),
                    "the header must name id,x,y,z",
                ));
            }
        }
        if h.col("diameter") != usize::MAX && h.col("radius") != usize::MAX {
            return Err(("both 'diameter' and 'radius' columns".into(), "keep one of them"));
        }
        let q = [h.col("qw"), h.col("qx"), h.col("qy"), h.col("qz")];
        match q.iter().filter(|&&c| c != usize::MAX).count() {
            0 => {}
            4 => h.quat = Some(q),
            _ => {
                return Err((
                    "incomplete quaternion columns".into(),
                    "give all four of qw,qx,qy,qz or none",
                ))
            }
        }
        Ok(h)
    }

    fn col(&self, name: &str) -> usize {
        self.index[KNOWN.iter().position(|n| *n == name).unwrap_or(0)]
    }

    /// One data line.
    fn row(&self, l: &str, ln: usize) -> Result<CsvParticle, LineError> {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != self.ncols {
            return Err((
                format!("{} values for {} columns", fields.len(), self.ncols),
                "every line needs one value per header column",
            ));
        }
        let num = |c: usize, name: &str| -> Result<f64, LineError> {
            let s = fields[c];
            let v: f64 = s.parse().map_err(|_| {
                (
                    format!("column '{name}': '{s}' is not a number"),
                    "write plain numbers such as 0.0125 or 1e-3",
                )
            })?;
            if !v.is_finite() {
                return Err((
                    format!("column '{name}': value '{s}' is not finite"),
                    "replace NaN/inf by a finite number",
                ));
            }
            Ok(v)
        };
        let opt = |name: &str| match self.col(name) {
            usize::MAX => Ok(0.0),
            c => num(c, name),
        };
        let ids = fields[self.col("id")];
        let id: u64 = ids.parse().map_err(|_| {
            (
                format!("column 'id': '{ids}' is not a non-negative integer"),
                "ids are integers such as 1, 2, 3",
            )
        })?;
        let diameter = match (self.col("diameter"), self.col("radius")) {
            (usize::MAX, usize::MAX) => None,
            (usize::MAX, r) => Some(2.0 * num(r, "radius")?),
            (d, _) => Some(num(d, "diameter")?),
        };
        if let Some(d) = diameter.filter(|&d| d <= 0.0) {
            return Err((format!("diameter {d} is not positive"), "particle sizes must be > 0"));
        }
        let fixed = match self.col("fixed") {
            usize::MAX => false,
            c => match fields[c] {
                "0" | "false" => false,
                "1" | "true" => true,
                s => {
                    return Err((
                        format!("column 'fixed': '{s}' is not 0 or 1"),
                        "write 0 (free) or 1 (fixed)",
                    ))
                }
            },
        };
        let quat = match self.quat {
            None => None,
            Some(qc) => {
                let q = [
                    num(qc[0], "qw")?,
                    num(qc[1], "qx")?,
                    num(qc[2], "qy")?,
                    num(qc[3], "qz")?,
                ];
                let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
                if (n - 1.0).abs() > 1e-3 {
                    return Err((
                        format!("quaternion has norm {n}, not 1"),
                        "give a unit quaternion qw,qx,qy,qz",
                    ));
                }
                Some([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
            }
        };
        Ok(CsvParticle {
            id,
            pos: [
                num(self.col("x"), "x")?,
                num(self.col("y"), "y")?,
                num(self.col("z"), "z")?,
            ],
            vel: [opt("vx")?, opt("vy")?, opt("vz")?],
            omega: [opt("wx")?, opt("wy")?, opt("wz")?],
            diameter,
            fixed,
            quat,
            shape: match self.col("shape") {
                usize::MAX => None,
                c => Some(fields[c].to_string()),
            },
            line: ln,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(t: &str) -> Result<Vec<CsvParticle>, InputError> {
        parse(t, Path::new("parts.csv"))
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_first_column() {
        let v = p("\u{feff}id,x,y,z\n1,0,0,0\n").unwrap();
        assert_eq!(v[0].id, 1);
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
            ("id;x;y;z\n1;0;0;0\n", "line 1", "not separated by commas"),
            ("id\tx\ty\tz\n1\t0\t0\t0\n", "line 1", "not separated by commas"),
            ("id,x,y,z\u{200b}\n1,0,0,0\n", "line 1", "z\\u{200b}"),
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
