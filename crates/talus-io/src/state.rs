//! Reading end states for post-processing: a Talus `final.csv` (or run directory), or a
//! LIGGGHTS `write_dump ... custom` text dump (`ITEM: ATOMS id x y z ... radius`).

use crate::error::InputError;
use std::path::{Path, PathBuf};
use talus_core::analysis::repose::HeapParticle;

/// Reads the particles of an end state; returns them and warnings to print.
///
/// A directory means its `final.csv`, and is refused unless its `summary.json` (when it has
/// one) says the run completed: a run that is still running, was interrupted or became
/// unstable has no heap at rest. A `final.csv` named directly is read whatever the status, with
/// a warning when its `summary.json` says the run did not complete, and refused when the
/// number of rows differs from the summary's particle count (a truncated copy).
///
/// In a LIGGGHTS dump (which has no fixed flag) a particle counts as fixed when its velocity is
/// exactly zero, as for particles left out of the integrator. A dump of several snapshots
/// gives the last one; every snapshot must hold the `ITEM: NUMBER OF ATOMS` rows it
/// announces.
pub fn read_heap(path: &Path) -> Result<(Vec<HeapParticle>, Vec<String>), InputError> {
    let is_dir = path.is_dir();
    let file: PathBuf = if is_dir {
        path.join("final.csv")
    } else {
        path.to_path_buf()
    };
    let summary = written_by_run(&file);
    let mut warnings = Vec::new();
    if let Some(what) = summary.as_ref().and_then(RunSummary::unfinished) {
        if is_dir {
            return Err(InputError::new(
                path,
                "summary.json",
                format!("the run {what}"),
                format!(
                    "run the scene to completion, or give {} to measure that state anyway",
                    file.display()
                ),
            ));
        }
        warnings.push(format!(
            "{}: the run that wrote it {what} (summary.json)",
            file.display()
        ));
    }
    let text = crate::text::read(
        &file,
        "the end state",
        "give a run directory, its final.csv, or a LIGGGHTS dump",
    )?;
    let parts = if text.trim_start().starts_with("ITEM:") {
        read_dump(&text, &file)?
    } else {
        read_csv(&text, &file)?
    };
    if let Some(sm) = &summary {
        sm.check_rows(&file, parts.len())?;
    }
    Ok((parts, warnings))
}

/// What the `summary.json` beside a Talus `final.csv` says about the run that wrote it.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// `running`, `completed`, `unstable`, `interrupted` or `failed`.
    pub status: String,
    /// Particles at the end of the run.
    pub particles: Option<u64>,
    /// Steps run.
    pub steps: u64,
    /// Steps the scene asked for.
    pub planned_steps: Option<u64>,
}

/// The summary of the run that wrote `file`, when `file` is a `final.csv` with a Talus
/// `summary.json` beside it.
pub fn written_by_run(file: &Path) -> Option<RunSummary> {
    if file.file_name()? != "final.csv" {
        return None;
    }
    let text = std::fs::read_to_string(file.parent()?.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("version")?;
    Some(RunSummary {
        status: v.get("status")?.as_str()?.to_string(),
        particles: v.get("particles").and_then(|p| p.as_u64()),
        steps: v.get("steps").and_then(|p| p.as_u64()).unwrap_or(0),
        planned_steps: v.get("planned_steps").and_then(|p| p.as_u64()),
    })
}

impl RunSummary {
    /// Why the run's `final.csv` is not the end of a completed run ("was interrupted at step
    /// ..."), or `None` when it completed.
    pub fn unfinished(&self) -> Option<String> {
        Some(match self.status.as_str() {
            "completed" => return None,
            "running" => "is still running, or was killed before it finished (no final state yet)".to_string(),
            "interrupted" => format!(
                "was interrupted at step {}{}: its final.csv is the state it stopped in, not the end state",
                self.steps,
                self.planned_steps.map(|p| format!(" of {p}")).unwrap_or_default()
            ),
            s => format!("ended with status \"{s}\": its final.csv is the state it stopped in"),
        })
    }

    /// Refuses a `final.csv` of `rows` particles when the summary says otherwise (a truncated
    /// copy, or a file from another run).
    pub fn check_rows(&self, file: &Path, rows: usize) -> Result<(), InputError> {
        match self.particles {
            Some(n) if self.status != "running" && n != rows as u64 => Err(InputError::new(
                file,
                "",
                format!(
                    "has {rows} particles but its summary.json says the run ended with {n}: the file is truncated or from another run"
                ),
                "run the scene again, or copy the whole run directory",
            )),
            _ => Ok(()),
        }
    }
}

fn read_csv(text: &str, file: &Path) -> Result<Vec<HeapParticle>, InputError> {
    let rows = crate::csv::parse(text, file)?;
    rows.iter()
        .map(|r| {
            let d = r.diameter.ok_or_else(|| {
                InputError::new(
                    file,
                    "line 1",
                    "no radius or diameter column",
                    "use a Talus final.csv or add a radius column",
                )
            })?;
            Ok(HeapParticle {
                pos: r.pos,
                radius: 0.5 * d,
                fixed: r.fixed,
            })
        })
        .collect()
}

/// The last snapshot of a LIGGGHTS text dump: `ITEM: TIMESTEP`, `ITEM: NUMBER OF ATOMS` N,
/// `ITEM: BOX BOUNDS` (3 lines), `ITEM: ATOMS cols...` and N rows, repeated.
fn read_dump(text: &str, file: &Path) -> Result<Vec<HeapParticle>, InputError> {
    let fix = "the dump is cut short or damaged; write it again (write_dump all custom FILE id x y z vx vy vz radius)";
    let err = |line: usize, msg: String| InputError::new(file, format!("line {line}"), msg, fix);
    let lines: Vec<&str> = text.lines().collect();
    let mut k = 0;
    let mut last: Option<Vec<HeapParticle>> = None;
    let mut count: Option<(usize, usize)> = None; // (atoms announced, line)
    let mut after_atoms = false;
    while k < lines.len() {
        let l = lines[k].trim();
        k += 1;
        if l.is_empty() {
            continue;
        }
        if after_atoms && !l.starts_with("ITEM:") {
            return Err(err(
                k,
                format!("more rows than ITEM: NUMBER OF ATOMS announced: '{}'", short(l)),
            ));
        }
        after_atoms = false;
        if l.starts_with("ITEM: NUMBER OF ATOMS") {
            let n = lines.get(k).and_then(|s| s.trim().parse::<usize>().ok());
            let Some(n) = n else {
                return Err(err(k + 1, "ITEM: NUMBER OF ATOMS is not followed by a count".into()));
            };
            count = Some((n, k));
            k += 1;
        } else if let Some(rest) = l.strip_prefix("ITEM: ATOMS") {
            let Some((n, nline)) = count.take() else {
                return Err(err(k, "ITEM: ATOMS without an ITEM: NUMBER OF ATOMS before it".into()));
            };
            let header = k;
            let cols: Vec<&str> = rest.split_whitespace().collect();
            let rows_end = (k + n).min(lines.len());
            let rows = &lines[k..rows_end];
            let got = rows.iter().take_while(|r| !r.trim_start().starts_with("ITEM:")).count();
            if got < n {
                return Err(err(
                    header,
                    format!(
                        "the snapshot announces {n} atoms (line {nline}) but {got} rows follow ITEM: ATOMS: the dump is truncated"
                    ),
                ));
            }
            last = Some(dump_rows(&cols, rows, header, file)?);
            k = rows_end;
            after_atoms = true;
        }
        // TIMESTEP, BOX BOUNDS and other items, and their values: not needed
    }
    last.ok_or_else(|| {
        InputError::new(
            file,
            "",
            "the dump has no ITEM: ATOMS section",
            "dump with: write_dump all custom FILE id x y z vx vy vz radius",
        )
    })
}

fn short(s: &str) -> String {
    s.chars().take(40).collect()
}

/// The rows of one `ITEM: ATOMS` section (the header is on line `header`).
fn dump_rows(cols: &[&str], rows: &[&str], header: usize, file: &Path) -> Result<Vec<HeapParticle>, InputError> {
    let find = |n: &str| cols.iter().position(|c| *c == n);
    let (Some(cx), Some(cy), Some(cz), Some(cr)) = (find("x"), find("y"), find("z"), find("radius")) else {
        return Err(InputError::new(
            file,
            format!("line {header}"),
            "the dump needs x y z radius columns",
            "dump with: write_dump all custom FILE id x y z vx vy vz radius",
        ));
    };
    let vcols = [find("vx"), find("vy"), find("vz")];
    let mut out = Vec::with_capacity(rows.len());
    for (k, l) in rows.iter().enumerate() {
        let line = header + 1 + k;
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != cols.len() {
            return Err(InputError::new(
                file,
                format!("line {line}"),
                format!("{} values for the {} ITEM: ATOMS columns", f.len(), cols.len()),
                "the dump is cut short or damaged; write it again",
            ));
        }
        let num = |c: usize| -> Result<f64, InputError> {
            f.get(c)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    InputError::new(
                        file,
                        format!("line {line}"),
                        format!(
                            "column '{}': '{}' is not a finite number",
                            cols[c],
                            f.get(c).unwrap_or(&"")
                        ),
                        "the dump rows must match the ITEM: ATOMS columns",
                    )
                })
        };
        let fixed =
            vcols.iter().all(|c| c.is_some()) && vcols.iter().flatten().all(|&c| matches!(num(c), Ok(v) if v == 0.0));
        let radius = num(cr)?;
        if radius <= 0.0 {
            return Err(InputError::new(
                file,
                format!("line {line}"),
                format!("radius {radius} is not positive"),
                "particle radii must be > 0",
            ));
        }
        out.push(HeapParticle {
            pos: [num(cx)?, num(cy)?, num(cz)?],
            radius,
            fixed,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_liggghts_dump_and_talus_final() {
        let dump = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\nITEM: ATOMS id x y z vx vy vz radius\n1 0 0.1 0 0.01 0 0 0.0125\n2 0 0.0125 0 0 0 0 0.0125\n";
        let v = read_dump(dump, Path::new("d.txt")).unwrap();
        assert_eq!(v.len(), 2);
        assert!(!v[0].fixed && v[1].fixed);
        assert_eq!(v[0].pos[1], 0.1);
        let csv = "id,shape,fixed,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz,radius\n3,ball,1,0,1,2,0,0,0,0,0,0,1,0,0,0,0.5\n";
        let v = read_csv(csv, Path::new("final.csv")).unwrap();
        assert!(v[0].fixed);
        assert_eq!(v[0].radius, 0.5);
        assert!(read_dump("ITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id x y\n1 0 0\n", Path::new("d")).is_err());
    }

    #[test]
    fn truncated_dumps_are_refused_with_the_file_and_what_is_missing() {
        let head = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\nITEM: ATOMS id x y z vx vy vz radius\n";
        let rows = "1 0 0.1 0 0.01 0 0 0.0125\n2 0 0.0125 0 0 0 0 0.0125\n3 0 0.3 0 0 0 0 0.0125\n";
        assert_eq!(
            read_dump(&format!("{head}{rows}"), Path::new("d.txt")).unwrap().len(),
            3
        );
        // cut at a line boundary: one row missing
        let cut = &rows[..rows.rfind("\n3 ").unwrap() + 1];
        let e = read_dump(&format!("{head}{cut}"), Path::new("d.txt")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("d.txt")
                && msg.contains("announces 3 atoms")
                && msg.contains("2 rows")
                && msg.contains("truncated"),
            "{msg}"
        );
        // cut inside a row
        let e = read_dump(&format!("{head}{}", &rows[..rows.len() - 12]), Path::new("d.txt")).unwrap_err();
        assert!(
            e.to_string().contains("line 12") && e.to_string().contains("values"),
            "{e}"
        );
        // no count, no atoms
        assert!(read_dump("ITEM: TIMESTEP\n5\n", Path::new("d"))
            .unwrap_err()
            .to_string()
            .contains("no ITEM: ATOMS"));
        assert!(read_dump("ITEM: ATOMS id x y z radius\n1 0 0 0 1\n", Path::new("d")).is_err());
        // two snapshots: the last one
        let two = format!("{head}{rows}{}", format!("{head}{rows}").replace("0 0.3 0", "0 0.5 0"));
        let v = read_dump(&two, Path::new("d")).unwrap();
        assert_eq!(v[2].pos[1], 0.5);
        // the last of two snapshots cut short
        let e = read_dump(&format!("{head}{rows}{head}{cut}"), Path::new("d")).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
    }
}
