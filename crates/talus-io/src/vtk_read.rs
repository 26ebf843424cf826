//! Reading back what [`crate::vtk`] writes: a ParaView series (`.pvd`) and the Float64 arrays
//! of a `.vtu` file with appended raw data, for analyses of a run's snapshots (`talus drum`).
//! Files of other writers are refused with a message, not guessed at.

/// The entries of a `.pvd` collection: (time, file, part), in file order.
pub fn read_pvd(text: &str) -> Result<Vec<(f64, String, u32)>, String> {
    let mut out = Vec::new();
    for (k, tag) in text.split("<DataSet ").skip(1).enumerate() {
        let end = tag.find("/>").ok_or_else(|| format!("DataSet {k} is not closed"))?;
        let tag = format!(" {}", &tag[..end]);
        let time = attr(&tag, "timestep")
            .and_then(|t| t.parse::<f64>().ok())
            .filter(|t| t.is_finite())
            .ok_or_else(|| format!("DataSet {k} has no finite timestep"))?;
        let part = attr(&tag, "part").map_or(Ok(0), |p| {
            p.parse::<u32>().map_err(|_| format!("DataSet {k}: part {p:?}"))
        })?;
        let file = attr(&tag, "file").ok_or_else(|| format!("DataSet {k} names no file"))?;
        out.push((time, unescape(&file), part));
    }
    Ok(out)
}

/// The Float64 arrays of a `.vtu` (or `.vtp`) file written with appended raw data and UInt64
/// headers: (name, components, values), in file order.
pub fn read_f64_arrays(bytes: &[u8]) -> Result<Vec<(String, usize, Vec<f64>)>, String> {
    let marker = b"<AppendedData encoding=\"raw\">";
    let pos = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or("no appended raw data (not a file Talus wrote)")?;
    let header = std::str::from_utf8(&bytes[..pos]).map_err(|_| "the XML header is not UTF-8")?;
    if !header.contains("header_type=\"UInt64\"") || !header.contains("byte_order=\"LittleEndian\"") {
        return Err("not little-endian data with UInt64 headers (not a file Talus wrote)".into());
    }
    let start = pos
        + marker.len()
        + bytes[pos + marker.len()..]
            .iter()
            .position(|&b| b == b'_')
            .ok_or("the appended data has no '_' marker")?
        + 1;
    let data = &bytes[start..];
    let mut out = Vec::new();
    for tag in header.split("<DataArray ").skip(1) {
        let end = tag.find('>').ok_or("a DataArray tag is not closed")?;
        let tag = format!(" {}", &tag[..end]);
        if attr(&tag, "type").as_deref() != Some("Float64") {
            continue;
        }
        let name = attr(&tag, "Name").ok_or("a DataArray has no Name")?;
        let comps = attr(&tag, "NumberOfComponents").map_or(Ok(1), |c| {
            c.parse::<usize>().map_err(|_| format!("{name}: components {c:?}"))
        })?;
        let offset: usize = attr(&tag, "offset")
            .and_then(|o| o.parse().ok())
            .ok_or_else(|| format!("{name}: no appended offset"))?;
        let len_bytes = data
            .get(offset..offset + 8)
            .ok_or_else(|| format!("{name}: its offset lies beyond the data"))?;
        let len = u64::from_le_bytes(len_bytes.try_into().map_err(|_| "bad length")?) as usize;
        let payload = data
            .get(offset + 8..offset + 8 + len)
            .ok_or_else(|| format!("{name}: {len} bytes announced beyond the data"))?;
        if len % 8 != 0 || comps == 0 || (len / 8) % comps != 0 {
            return Err(format!(
                "{name}: {len} bytes do not hold whole {comps}-component Float64 tuples"
            ));
        }
        let values = payload
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        out.push((name, comps, values));
    }
    Ok(out)
}

fn attr(tag: &str, key: &str) -> Option<String> {
    let pat = format!(" {key}=\"");
    let start = tag.find(&pat)? + pat.len();
    let end = start + tag[start..].find('"')?;
    Some(tag[start..end].to_owned())
}

fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vtk::{write_points_vtu, write_pvd, DataArray};

    #[test]
    fn reads_back_what_the_writer_wrote() {
        let pts = [[1.0, 2.0, 3.0], [-4.0, 5.5, 1e-300]];
        let mut b = Vec::new();
        write_points_vtu(
            &mut b,
            &pts,
            &[
                DataArray::U64 {
                    name: "id",
                    data: &[7, 9],
                },
                DataArray::F64 {
                    name: "radius",
                    data: &[0.5, 0.25],
                },
            ],
        )
        .unwrap();
        let a = read_f64_arrays(&b).unwrap();
        let radius = a.iter().find(|x| x.0 == "radius").unwrap();
        assert_eq!((radius.1, radius.2.clone()), (1, vec![0.5, 0.25]));
        let points = a.iter().find(|x| x.0 == "Points").unwrap();
        assert_eq!(points.1, 3);
        assert_eq!(points.2, vec![1.0, 2.0, 3.0, -4.0, 5.5, 1e-300]);
        // cut short, or not ours: an error, never a panic
        for cut in [10, b.len() / 2, b.len() - 40] {
            let _ = read_f64_arrays(&b[..cut]);
        }
        assert!(read_f64_arrays(b"<VTKFile/>").is_err());
        let mut p = Vec::new();
        write_pvd(&mut p, &[(0.0, "a_000000.vtu", 0), (0.05, "w&x.vtp", 1)]).unwrap();
        let e = read_pvd(std::str::from_utf8(&p).unwrap()).unwrap();
        assert_eq!(e, vec![(0.0, "a_000000.vtu".into(), 0), (0.05, "w&x.vtp".into(), 1)]);
        assert!(read_pvd("<DataSet timestep=\"x\" file=\"a\"/>").is_err());
    }
}
