//! Reading end states for post-processing: a Talus `final.csv` (or run directory), or a
//! LIGGGHTS `write_dump ... custom` text dump (`ITEM: ATOMS id x y z ... radius`).

use crate::error::InputError;
use std::path::{Path, PathBuf};
use talus_core::analysis::repose::HeapParticle;

/// Reads the particles of an end state. A directory means its `final.csv`. In a LIGGGHTS dump
/// (which has no fixed flag) a particle counts as fixed when its velocity is exactly zero, as
/// for particles left out of the integrator.
pub fn read_heap(path: &Path) -> Result<Vec<HeapParticle>, InputError> {
    let file: PathBuf = if path.is_dir() {
        path.join("final.csv")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| {
        InputError::new(
            &file,
            "",
            format!("cannot read: {e}"),
            "give a run directory, its final.csv, or a LIGGGHTS dump",
        )
    })?;
    if text.starts_with("ITEM:") {
        read_dump(&text, &file)
    } else {
        read_csv(&text, &file)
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

fn read_dump(text: &str, file: &Path) -> Result<Vec<HeapParticle>, InputError> {
    let mut lines = text.lines().enumerate();
    let mut cols: Vec<&str> = Vec::new();
    for (_, l) in lines.by_ref() {
        if let Some(rest) = l.strip_prefix("ITEM: ATOMS") {
            cols = rest.split_whitespace().collect();
            break;
        }
    }
    let find = |n: &str| cols.iter().position(|c| *c == n);
    let (Some(cx), Some(cy), Some(cz), Some(cr)) = (find("x"), find("y"), find("z"), find("radius")) else {
        return Err(InputError::new(
            file,
            "ITEM: ATOMS",
            "the dump needs x y z radius columns",
            "dump with: write_dump all custom FILE id x y z vx vy vz radius",
        ));
    };
    let vcols = [find("vx"), find("vy"), find("vz")];
    let mut out = Vec::new();
    for (k, l) in lines {
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.is_empty() {
            continue;
        }
        let num = |c: usize| -> Result<f64, InputError> {
            f.get(c)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    InputError::new(
                        file,
                        format!("line {}", k + 1),
                        "missing or non-numeric value",
                        "the dump rows must match the ITEM: ATOMS columns",
                    )
                })
        };
        let fixed =
            vcols.iter().all(|c| c.is_some()) && vcols.iter().flatten().all(|&c| matches!(num(c), Ok(v) if v == 0.0));
        out.push(HeapParticle {
            pos: [num(cx)?, num(cy)?, num(cz)?],
            radius: num(cr)?,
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
        assert!(read_dump("ITEM: ATOMS id x y\n1 0 0\n", Path::new("d")).is_err());
    }
}
