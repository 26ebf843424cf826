//! Mesh check and repair: raw triangles (as read from an STL file) become a [`TriMesh`] that is
//! closed, manifold and outward-oriented, or a [`MeshError`] that says what is wrong, where, and
//! how to fix it.
//!
//! [`build`] runs these steps, in this order:
//! 1. reject non-finite coordinates;
//! 2. merge vertices closer than [`MERGE_TOLERANCE`] × the bounding-box diagonal (spatial hash);
//! 3. drop zero-area triangles (two corners merged, or area below [`AREA_TOLERANCE`] × diag²);
//! 4. drop exact duplicate triangles (same three corners); two copies of opposite orientation
//!    are a zero-thickness internal wall and both go;
//! 5. check that every undirected edge has exactly two incident triangles
//!    ([`MeshError::Open`], [`MeshError::NonManifold`]);
//! 6. make the orientation consistent in each connected component by breadth-first propagation
//!    ([`MeshError::NonOrientable`] when impossible);
//! 7. orient each component outward: positive signed volume, or negative when it is a cavity
//!    nested inside another component (ray parity); require a positive total volume.
//!
//! Every repair adds one human-readable warning line. The output is deterministic: vertices in
//! order of first appearance, triangles in input order (less the dropped ones); hash maps are
//! only looked up, never iterated.

use super::TriMesh;
use crate::{Real, Vec3};
use std::collections::{HashMap, VecDeque};
use std::fmt;

/// Vertices closer than this fraction of the bounding-box diagonal are merged into one. STL
/// stores every triangle's corners separately, and exporters repeat a shared vertex with tiny
/// rounding differences; 1e-9 is far below any real feature size and far above f64 round-off.
pub const MERGE_TOLERANCE: Real = 1e-9;

/// Triangles with area below this fraction of the squared bounding-box diagonal count as zero
/// area and are dropped.
pub const AREA_TOLERANCE: Real = 1e-14;

/// A component whose |signed volume| is below this fraction of Σ|tetrahedron volumes| (about
/// the bounding-box centre) encloses nothing.
const VOLUME_TOLERANCE: Real = 1e-12;

/// What was wrong and could not be repaired.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// No triangles at all, or none left after dropping degenerate and duplicate ones.
    Empty {
        /// Triangles given.
        given: usize,
        /// Triangles dropped as zero-area or duplicate.
        dropped: usize,
    },
    /// A coordinate is NaN or infinite.
    NonFinite {
        /// Triangle index (0-based, input order).
        triangle: usize,
        /// Corner 0, 1 or 2.
        corner: usize,
        /// The offending position.
        value: Vec3,
    },
    /// More vertices or triangles than 32-bit indices can address.
    TooLarge {
        /// Triangles given.
        triangles: usize,
    },
    /// The surface has holes: some edges belong to one triangle only.
    Open {
        /// Number of edges used by exactly one triangle.
        boundary_edges: usize,
        /// The end points of one of them.
        example: (Vec3, Vec3),
    },
    /// Some edges are shared by more than two triangles.
    NonManifold {
        /// Number of edges shared by three or more triangles.
        edges: usize,
        /// How many triangles share the example edge.
        faces: usize,
        /// The end points of one such edge.
        example: (Vec3, Vec3),
    },
    /// A connected component cannot be oriented consistently (Möbius- or Klein-bottle-like).
    NonOrientable {
        /// Triangles in the component.
        component_triangles: usize,
        /// An edge where the propagation met itself with the wrong direction.
        example: (Vec3, Vec3),
    },
    /// The surface is closed but encloses no volume (flat, or self-cancelling).
    ZeroVolume {
        /// Signed volume found.
        volume: Real,
        /// A vertex of the offending component.
        example: Vec3,
    },
}

fn p(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

impl MeshError {
    /// What is wrong (one line, with example coordinates).
    pub fn message(&self) -> String {
        match self {
            MeshError::Empty { given: 0, .. } => "mesh has no triangles".to_string(),
            MeshError::Empty { given, dropped } => format!(
                "mesh has no usable triangles: all {given} were dropped ({dropped} zero-area or duplicate)"
            ),
            MeshError::NonFinite { triangle, corner, value } => format!(
                "triangle {} corner {} has a non-finite coordinate {}",
                triangle + 1,
                corner + 1,
                p(*value)
            ),
            MeshError::TooLarge { triangles } => {
                format!("mesh has {triangles} triangles, more than 32-bit vertex indices can address")
            }
            MeshError::Open { boundary_edges, example } => format!(
                "mesh is not closed: {boundary_edges} edges belong to only one triangle, e.g. the edge from {} to {}",
                p(example.0),
                p(example.1)
            ),
            MeshError::NonManifold { edges, faces, example } => format!(
                "mesh is not manifold: {edges} edges are shared by more than two triangles, e.g. the edge from {} to {} \
                 is shared by {faces}",
                p(example.0),
                p(example.1)
            ),
            MeshError::NonOrientable { component_triangles, example } => format!(
                "mesh cannot be oriented consistently: a connected surface of {component_triangles} triangles is \
                 one-sided (like a Möbius strip); the conflict shows at the edge from {} to {}",
                p(example.0),
                p(example.1)
            ),
            MeshError::ZeroVolume { volume, example } => format!(
                "mesh encloses no volume (signed volume {volume:e}): the closed surface through {} is flat, or \
                 it intersects itself so that the volumes it encloses cancel out",
                p(*example)
            ),
        }
    }

    /// How to fix it.
    pub fn hint(&self) -> String {
        match self {
            MeshError::Empty { .. } => {
                "export the solid again; the file must contain at least four non-degenerate triangles".to_string()
            }
            MeshError::NonFinite { .. } => {
                "the exporter wrote NaN or infinity; fix or delete that triangle and export again".to_string()
            }
            MeshError::TooLarge { .. } => "decimate the mesh (e.g. Blender's Decimate modifier)".to_string(),
            MeshError::Open { .. } => "close the holes in a mesh editor (Blender: Select > All by Trait > Non \
                 Manifold, then Face > Fill; or 3D-Print Toolbox > Make Manifold); holes next to dropped zero-area \
                 sliver triangles come from T-junctions, which Merge by Distance fixes"
                .to_string(),
            MeshError::NonManifold { .. } => "separate the bodies that share this edge, or merge them into one \
                 solid (Blender: Select > All by Trait > Non Manifold, then a Boolean union)"
                .to_string(),
            MeshError::NonOrientable { .. } => {
                "a particle must be the boundary of a solid; rebuild the surface so that it has an inside and an \
                 outside"
                    .to_string()
            }
            MeshError::ZeroVolume { .. } => {
                "a particle must enclose a volume: give a flat body thickness (Blender: Solidify modifier), and \
                 remove self-intersections (Blender: 3D-Print Toolbox > Intersections)"
                    .to_string()
            }
        }
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}\n  fix: {}", self.message(), self.hint())
    }
}

impl std::error::Error for MeshError {}

/// Builds a checked, closed, outward-oriented [`TriMesh`] from raw triangles (corners in the
/// order the file gives them; the orientation is taken from that order, never from stored
/// normals). Returns the mesh and one warning line per kind of repair made.
pub fn build(raw: &[[Vec3; 3]]) -> Result<(TriMesh, Vec<String>), MeshError> {
    let mut warnings = Vec::new();
    if raw.is_empty() {
        return Err(MeshError::Empty { given: 0, dropped: 0 });
    }
    if raw.len() > (u32::MAX / 3) as usize {
        return Err(MeshError::TooLarge { triangles: raw.len() });
    }
    for (t, tri) in raw.iter().enumerate() {
        for (c, v) in tri.iter().enumerate() {
            if !v.is_finite() {
                return Err(MeshError::NonFinite {
                    triangle: t,
                    corner: c,
                    value: *v,
                });
            }
        }
    }

    // Bounding box of the input.
    let lo = raw.iter().flatten().fold(Vec3::splat(Real::INFINITY), |a, b| a.min(*b));
    let hi = raw
        .iter()
        .flatten()
        .fold(Vec3::splat(Real::NEG_INFINITY), |a, b| a.max(*b));
    let diag = (hi - lo).length();
    if diag == 0.0 {
        return Err(MeshError::Empty {
            given: raw.len(),
            dropped: raw.len(),
        });
    }

    // 2. Merge vertices.
    let (verts, corner_index, merged) = merge_vertices(raw, lo, MERGE_TOLERANCE * diag);
    if merged > 0 {
        warnings.push(format!(
            "merged {merged} triangle corners into nearby vertices (closer than {MERGE_TOLERANCE:e} of the \
             bounding-box diagonal, but not identical)"
        ));
    }

    // 3. Zero-area triangles.
    let min_area = AREA_TOLERANCE * diag * diag;
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(raw.len());
    let mut zero_area = 0usize;
    for t in 0..raw.len() {
        let [a, b, c] = [corner_index[3 * t], corner_index[3 * t + 1], corner_index[3 * t + 2]];
        if a == b || b == c || c == a {
            zero_area += 1;
            continue;
        }
        let [pa, pb, pc] = [verts[a as usize], verts[b as usize], verts[c as usize]];
        if 0.5 * (pb - pa).cross(pc - pa).length() < min_area {
            zero_area += 1;
            continue;
        }
        tris.push([a, b, c]);
    }
    if zero_area > 0 {
        warnings.push(format!("dropped {zero_area} zero-area triangles"));
    }

    // 4. Duplicates.
    let (tris, dup_same, dup_walls) = drop_duplicates(tris);
    if dup_same > 0 {
        warnings.push(format!(
            "dropped {dup_same} duplicate triangles (same three corners repeated)"
        ));
    }
    if dup_walls > 0 {
        warnings.push(format!(
            "dropped {} coincident triangles facing opposite ways ({dup_walls} zero-thickness internal walls)",
            2 * dup_walls
        ));
    }
    if tris.is_empty() {
        return Err(MeshError::Empty {
            given: raw.len(),
            dropped: raw.len(),
        });
    }

    // 5. Closed and manifold.
    let neighbours = edge_adjacency(&tris, &verts)?;

    // 6. Consistent orientation per component.
    let mut tris = tris;
    let (components, flipped) = orient_components(&mut tris, &neighbours, &verts)?;
    if flipped > 0 {
        warnings.push(format!(
            "orientation was inconsistent: flipped {flipped} of {} triangles to match their neighbours",
            tris.len()
        ));
    }

    // 7. Outward orientation.
    let centre = 0.5 * (lo + hi);
    orient_outward(&mut tris, &components, &verts, centre, &mut warnings)?;

    // Compact: keep referenced vertices, in order of their (first-appearance) index.
    let mut new_index = vec![u32::MAX; verts.len()];
    for t in &tris {
        for &v in t {
            new_index[v as usize] = 0;
        }
    }
    let mut vertices = Vec::new();
    for (i, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = vertices.len() as u32;
            vertices.push(verts[i]);
        }
    }
    let triangles = tris.iter().map(|t| t.map(|v| new_index[v as usize])).collect();
    Ok((TriMesh { vertices, triangles }, warnings))
}

/// Merges corners closer than `tol` with a spatial hash of cell size `tol` (27-cell lookup).
/// Returns the merged vertices (first-appearance order), the vertex index of each corner
/// (3 per triangle) and the number of corners moved onto a vertex they did not equal exactly.
fn merge_vertices(raw: &[[Vec3; 3]], lo: Vec3, tol: Real) -> (Vec<Vec3>, Vec<u32>, usize) {
    let cell = |v: Vec3| -> [i64; 3] {
        let q = ((v - lo) / tol).floor();
        [q.x as i64, q.y as i64, q.z as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    // a corner equal to one kept already is that one (as the search below would find first):
    // one lookup for the five in six corners of a closed mesh that repeat one
    let mut exact: HashMap<[u64; 3], u32> = HashMap::new();
    let mut verts: Vec<Vec3> = Vec::new();
    let mut index = Vec::with_capacity(3 * raw.len());
    let mut merged = 0usize;
    for v in raw.iter().flatten() {
        let bits = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        if let Some(&i) = exact.get(&bits) {
            index.push(i);
            continue;
        }
        let c = cell(*v);
        let mut found: Option<u32> = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &i in list {
                            let w = verts[i as usize];
                            if w == *v {
                                found = Some(i);
                                break 'search;
                            }
                            if w.distance(*v) <= tol && found.is_none_or(|f| i < f) {
                                found = Some(i);
                            }
                        }
                    }
                }
            }
        }
        let i = match found {
            Some(i) => {
                if verts[i as usize] != *v {
                    merged += 1;
                }
                // the next copy of this corner finds the same (lowest-index) vertex
                exact.insert(bits, i);
                i
            }
            None => {
                let i = verts.len() as u32;
                verts.push(*v);
                grid.entry(c).or_default().push(i);
                exact.insert(bits, i);
                i
            }
        };
        index.push(i);
    }
    (verts, index, merged)
}

/// True when `t` is an even permutation of its sorted corners.
fn even_parity(t: [u32; 3]) -> bool {
    let [a, b, c] = t;
    (a < b) as u8 + (b < c) as u8 + (c < a) as u8 == 2
}

/// Drops repeated triangles (same vertex set). Copies facing opposite ways cancel in pairs;
/// of the remaining same-facing copies the first is kept. Returns the kept triangles (input
/// order), the number of same-facing copies dropped and the number of opposite pairs dropped.
fn drop_duplicates(tris: Vec<[u32; 3]>) -> (Vec<[u32; 3]>, usize, usize) {
    let mut order: Vec<u32> = (0..tris.len() as u32).collect();
    let key = |t: [u32; 3]| {
        let mut k = t;
        k.sort_unstable();
        k
    };
    order.sort_unstable_by_key(|&i| (key(tris[i as usize]), i));
    let mut keep = vec![true; tris.len()];
    let (mut same, mut walls) = (0, 0);
    let mut g = 0;
    while g < order.len() {
        let k = key(tris[order[g] as usize]);
        let mut e = g + 1;
        while e < order.len() && key(tris[order[e] as usize]) == k {
            e += 1;
        }
        if e - g > 1 {
            let group = &order[g..e];
            let pos: Vec<u32> = group
                .iter()
                .copied()
                .filter(|&i| even_parity(tris[i as usize]))
                .collect();
            let neg: Vec<u32> = group
                .iter()
                .copied()
                .filter(|&i| !even_parity(tris[i as usize]))
                .collect();
            let pairs = pos.len().min(neg.len());
            walls += pairs;
            // Cancel the latest opposite copies, keep the earliest survivor.
            let (more, less) = if pos.len() >= neg.len() { (pos, neg) } else { (neg, pos) };
            for &i in &less {
                keep[i as usize] = false;
            }
            let survivors = &more[..more.len() - pairs];
            for &i in &more[more.len() - pairs..] {
                keep[i as usize] = false;
            }
            for &i in survivors.iter().skip(1) {
                keep[i as usize] = false;
                same += 1;
            }
        }
        g = e;
    }
    let kept = tris.into_iter().zip(keep).filter(|(_, k)| *k).map(|(t, _)| t).collect();
    (kept, same, walls)
}

/// For every triangle and each of its edges (a→b, b→c, c→a): the neighbouring triangle and
/// whether it runs that edge in the same direction. Errors unless every undirected edge has
/// exactly two incident triangles.
fn edge_adjacency(tris: &[[u32; 3]], verts: &[Vec3]) -> Result<Vec<[(u32, bool); 3]>, MeshError> {
    let half = super::edge_sides(tris);
    let mut groups: Vec<&[super::EdgeSide]> = Vec::with_capacity(half.len() / 2);
    let (mut open, mut open_ex) = (0usize, None);
    let (mut nonman, mut nonman_ex) = (0usize, None);
    for group in half.chunk_by(super::EdgeSide::same_edge) {
        let ends = (verts[group[0].lo as usize], verts[group[0].hi as usize]);
        match group.len() {
            1 => {
                open += 1;
                open_ex.get_or_insert(ends);
            }
            2 => groups.push(group),
            k => {
                nonman += 1;
                nonman_ex.get_or_insert((ends, k));
            }
        }
    }
    if let Some((example, faces)) = nonman_ex {
        return Err(MeshError::NonManifold {
            edges: nonman,
            faces,
            example,
        });
    }
    if let Some(example) = open_ex {
        return Err(MeshError::Open {
            boundary_edges: open,
            example,
        });
    }
    let mut adj = vec![[(u32::MAX, false); 3]; tris.len()];
    for g in groups {
        let (x, y) = (g[0], g[1]);
        let same = x.forward == y.forward;
        adj[x.tri as usize][x.k as usize] = (y.tri, same);
        adj[y.tri as usize][y.k as usize] = (x.tri, same);
    }
    Ok(adj)
}

/// Breadth-first propagation of orientation through shared edges, component by component
/// (seeded at the lowest-index triangle; per component the smaller of the two consistent
/// flip sets is applied). Returns the triangles of each component and the flip count.
fn orient_components(
    tris: &mut [[u32; 3]],
    adj: &[[(u32, bool); 3]],
    verts: &[Vec3],
) -> Result<(Vec<Vec<u32>>, usize), MeshError> {
    const UNSEEN: u8 = 2;
    let mut flip = vec![UNSEEN; tris.len()];
    let mut components = Vec::new();
    let mut flipped = 0;
    let mut queue = VecDeque::new();
    for seed in 0..tris.len() {
        if flip[seed] != UNSEEN {
            continue;
        }
        let mut members = vec![seed as u32];
        flip[seed] = 0;
        queue.push_back(seed);
        let mut conflict = None;
        while let Some(t) = queue.pop_front() {
            for (k, &(n, same)) in adj[t].iter().enumerate() {
                let want = flip[t] ^ same as u8;
                let n = n as usize;
                if flip[n] == UNSEEN {
                    flip[n] = want;
                    members.push(n as u32);
                    queue.push_back(n);
                } else if flip[n] != want && conflict.is_none() {
                    let (a, b) = (tris[t][k], tris[t][(k + 1) % 3]);
                    conflict = Some((verts[a as usize], verts[b as usize]));
                }
            }
        }
        if let Some(example) = conflict {
            return Err(MeshError::NonOrientable {
                component_triangles: members.len(),
                example,
            });
        }
        let count = members.iter().filter(|&&t| flip[t as usize] == 1).count();
        let invert = 2 * count > members.len();
        for &t in &members {
            if (flip[t as usize] == 1) != invert {
                tris[t as usize].swap(1, 2);
                flipped += 1;
            }
        }
        members.sort_unstable();
        components.push(members);
    }
    Ok((components, flipped))
}

/// Signed volume Σ a·(b×c)/6 of the triangles `members` about `centre`, and Σ|…| for scale.
fn signed_volume(tris: &[[u32; 3]], members: &[u32], verts: &[Vec3], centre: Vec3) -> (Real, Real) {
    let (mut v, mut abs) = (0.0, 0.0);
    for &t in members {
        let [a, b, c] = tris[t as usize].map(|i| verts[i as usize] - centre);
        let d = a.dot(b.cross(c)) / 6.0;
        v += d;
        abs += d.abs();
    }
    (v, abs)
}

/// Parity of crossings of a fixed ray from `p` with the triangles `members` (odd: inside).
fn inside(p: Vec3, tris: &[[u32; 3]], members: &[u32], verts: &[Vec3]) -> bool {
    let dir = Vec3::new(0.573_462_3, 0.642_181_7, 0.508_776_1).normalize();
    let mut crossings = 0u32;
    for &t in members {
        let [a, b, c] = tris[t as usize].map(|i| verts[i as usize]);
        let (e1, e2) = (b - a, c - a);
        let h = dir.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-300 {
            continue;
        }
        let s = p - a;
        let u = s.dot(h) / det;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let q = s.cross(e1);
        let v = dir.dot(q) / det;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        if e2.dot(q) / det > 0.0 {
            crossings += 1;
        }
    }
    crossings % 2 == 1
}

/// Flips components so that each outer surface has positive and each cavity (nested inside
/// an odd number of other components) negative signed volume; errors on zero volume.
fn orient_outward(
    tris: &mut [[u32; 3]],
    components: &[Vec<u32>],
    verts: &[Vec3],
    centre: Vec3,
    warnings: &mut Vec<String>,
) -> Result<(), MeshError> {
    let mut volumes = Vec::with_capacity(components.len());
    for members in components {
        let (v, abs) = signed_volume(tris, members, verts, centre);
        if v.abs() <= VOLUME_TOLERANCE * abs {
            let example = verts[tris[members[0] as usize][0] as usize];
            return Err(MeshError::ZeroVolume { volume: v, example });
        }
        volumes.push(v);
    }
    let mut cavities = 0;
    let mut inverted = 0;
    for (i, members) in components.iter().enumerate() {
        let cavity = components.len() > 1 && {
            let [a, b, c] = tris[members[0] as usize].map(|k| verts[k as usize]);
            let probe = (a + b + c) / 3.0;
            let depth = components
                .iter()
                .enumerate()
                .filter(|&(j, other)| j != i && inside(probe, tris, other, verts))
                .count();
            depth % 2 == 1
        };
        cavities += cavity as usize;
        if (volumes[i] > 0.0) == cavity {
            inverted += 1;
            for &t in members {
                tris[t as usize].swap(1, 2);
            }
            volumes[i] = -volumes[i];
        }
    }
    if components.len() > 1 {
        warnings.push(format!(
            "mesh has {} separate closed surfaces ({cavities} of them cavities inside others)",
            components.len()
        ));
    }
    if inverted == components.len() {
        warnings.push("mesh was inverted (inward normals); flipped".to_string());
    } else if inverted > 0 {
        warnings.push(format!(
            "{inverted} of {} closed surfaces were inverted (inward normals); flipped",
            components.len()
        ));
    }
    let total: Real = volumes.iter().sum();
    if total <= 0.0 {
        let example = verts[tris[components[0][0] as usize][0] as usize];
        return Err(MeshError::ZeroVolume { volume: total, example });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE_V: [[Real; 3]; 8] = [
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [0., 0., 1.],
        [1., 0., 1.],
        [1., 1., 1.],
        [0., 1., 1.],
    ];
    /// Outward (counter-clockwise from outside) cube triangles.
    const CUBE_T: [[usize; 3]; 12] = [
        [0, 2, 1],
        [0, 3, 2], // z = 0
        [4, 5, 6],
        [4, 6, 7], // z = 1
        [0, 1, 5],
        [0, 5, 4], // y = 0
        [3, 7, 6],
        [3, 6, 2], // y = 1
        [0, 4, 7],
        [0, 7, 3], // x = 0
        [1, 2, 6],
        [1, 6, 5], // x = 1
    ];

    fn cube_at(o: Vec3, s: Real) -> Vec<[Vec3; 3]> {
        CUBE_T
            .iter()
            .map(|t| t.map(|i| o + s * Vec3::from(CUBE_V[i])))
            .collect()
    }

    fn cube() -> Vec<[Vec3; 3]> {
        cube_at(Vec3::ZERO, 1.0)
    }

    fn volume(m: &TriMesh) -> Real {
        (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Checks the TriMesh invariants independently of `build`'s own code.
    fn assert_valid(m: &TriMesh) {
        let mut directed = std::collections::BTreeMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
            assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}->{b} has no opposite");
        }
        for t in 0..m.triangles.len() {
            let [a, b, c] = m.corners(t);
            assert!((b - a).cross(c - a).length() > 0.0);
        }
        let mut used = vec![false; m.vertices.len()];
        m.triangles.iter().flatten().for_each(|&v| used[v as usize] = true);
        assert!(used.iter().all(|&u| u), "unreferenced vertex kept");
        assert!(volume(m) > 0.0);
    }

    fn flip(t: [Vec3; 3]) -> [Vec3; 3] {
        [t[0], t[2], t[1]]
    }

    #[test]
    fn cube_passes_unchanged() {
        let raw = cube();
        let (m, w) = build(&raw).unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        for (t, tri) in raw.iter().enumerate() {
            assert_eq!(m.corners(t), *tri);
        }
        assert!((volume(&m) - 1.0).abs() < 1e-14);
        assert_valid(&m);
    }

    #[test]
    fn output_is_deterministic() {
        let mut raw = cube();
        raw[3] = flip(raw[3]);
        raw.push(raw[0]);
        let a = build(&raw).unwrap();
        for _ in 0..5 {
            assert_eq!(build(&raw).unwrap(), a);
        }
    }

    #[test]
    fn cube_without_a_face_is_open() {
        let mut raw = cube();
        raw.drain(2..4); // the z = 1 face: 4 boundary edges, its diagonal disappears
        let e = build(&raw).unwrap_err();
        match &e {
            MeshError::Open {
                boundary_edges,
                example,
            } => {
                assert_eq!(*boundary_edges, 4);
                assert!(example.0.z == 1.0 && example.1.z == 1.0, "{example:?}");
            }
            other => panic!("{other:?}"),
        }
        let text = e.to_string();
        assert!(
            text.contains("not closed") && text.contains("fix:") && text.contains("(0, 0, 1)"),
            "{text}"
        );

        let mut raw = cube();
        raw.remove(5); // one triangle: 3 boundary edges
        assert!(matches!(build(&raw), Err(MeshError::Open { boundary_edges: 3, .. })));
    }

    #[test]
    fn cubes_sharing_an_edge_are_non_manifold() {
        let mut raw = cube();
        raw.extend(cube_at(Vec3::new(1.0, 1.0, 0.0), 1.0)); // touches along x = y = 1
        match build(&raw).unwrap_err() {
            MeshError::NonManifold { edges, faces, example } => {
                assert_eq!(edges, 1);
                assert_eq!(faces, 4);
                assert_eq!(
                    (example.0.x, example.0.y, example.1.x, example.1.y),
                    (1.0, 1.0, 1.0, 1.0)
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn inverted_cube_is_flipped() {
        let raw: Vec<_> = cube().into_iter().map(flip).collect();
        let (m, w) = build(&raw).unwrap();
        assert_eq!(w, vec!["mesh was inverted (inward normals); flipped".to_string()]);
        assert!((volume(&m) - 1.0).abs() < 1e-14);
        assert_valid(&m);
        assert_eq!(m.vertices.len(), 8);
    }

    #[test]
    fn three_flipped_triangles_are_fixed() {
        let mut raw = cube();
        for t in [1, 6, 11] {
            raw[t] = flip(raw[t]);
        }
        let (m, w) = build(&raw).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("flipped 3 of 12"), "{w:?}");
        assert_valid(&m);
        for (t, tri) in cube().iter().enumerate() {
            assert_eq!(m.corners(t), *tri, "triangle {t}");
        }
        // The first triangle (where propagation starts) among the wrong ones: still 3 flips.
        let mut raw = cube();
        for t in [0, 6, 11] {
            raw[t] = flip(raw[t]);
        }
        let (m, w) = build(&raw).unwrap();
        assert_eq!(
            w,
            vec!["orientation was inconsistent: flipped 3 of 12 triangles to match their neighbours"]
        );
        assert_eq!(m.corners(0), cube()[0]);
        assert_valid(&m);
        // Most triangles flipped: consistency flips the 3 others, then the whole is inverted.
        let mut raw: Vec<_> = cube().into_iter().map(flip).collect();
        for t in [1, 6, 11] {
            raw[t] = flip(raw[t]);
        }
        let (m, w) = build(&raw).unwrap();
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("flipped 3 of 12") && w[1].contains("inverted"), "{w:?}");
        assert_valid(&m);
    }

    #[test]
    fn duplicates_and_zero_area_triangles_are_dropped() {
        let mut raw = cube();
        raw.push(raw[4]); // exact copy
        raw.push([raw[7][1], raw[7][2], raw[7][0]]); // same triangle, rotated corners
        let c = Vec3::new(0.5, 0.5, 0.5);
        raw.push([c, c + Vec3::X, c + Vec3::X]); // two identical corners
        raw.push([c, c + Vec3::X, c + 2.0 * Vec3::X]); // collinear
        raw.push([Vec3::ZERO, Vec3::ZERO, Vec3::ZERO]); // a point
                                                        // A zero-thickness internal wall: the same triangle twice, facing opposite ways.
        let wall = [
            Vec3::new(0.2, 0.2, 0.2),
            Vec3::new(0.8, 0.2, 0.2),
            Vec3::new(0.5, 0.8, 0.5),
        ];
        raw.push(wall);
        raw.push(flip(wall));
        let (m, w) = build(&raw).unwrap();
        assert_eq!(m.triangles.len(), 12);
        assert_eq!(m.vertices.len(), 8, "unreferenced vertices must go");
        assert!(w.contains(&"dropped 3 zero-area triangles".to_string()), "{w:?}");
        assert!(w.iter().any(|l| l.contains("dropped 2 duplicate")), "{w:?}");
        assert!(w.iter().any(|l| l.contains("1 zero-thickness internal wall")), "{w:?}");
        assert_eq!(w.len(), 3, "{w:?}");
        assert_valid(&m);
        assert!((volume(&m) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn nearly_coincident_vertices_are_merged() {
        let raw: Vec<_> = cube()
            .into_iter()
            .enumerate()
            .map(|(t, tri)| {
                tri.map(|v| {
                    let e = 1e-12 * (((t * 7 + 3) % 5) as Real - 2.0);
                    v + Vec3::new(e, -e, 0.5 * e)
                })
            })
            .collect();
        let (m, w) = build(&raw).unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        assert!(w.len() == 1 && w[0].starts_with("merged"), "{w:?}");
        assert_valid(&m);

        // Perturbations well above the tolerance are not merged: the cube falls apart.
        let raw: Vec<_> = cube()
            .into_iter()
            .enumerate()
            .map(|(t, tri)| tri.map(|v| v + (t as Real) * 1e-6))
            .collect();
        assert!(matches!(build(&raw), Err(MeshError::Open { .. })));
    }

    #[test]
    fn merges_a_finely_tessellated_cube() {
        // A finely tessellated cube: 6 faces × n² × 2 triangles, each corner repeated ~6 times
        // (43 200 triangles: a quadratic merge would take minutes, which a benchmark, not this
        // test, measures).
        let n = 60;
        let mut raw = Vec::new();
        for (axis, sign) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)] {
            let pt = |i: usize, j: usize| {
                let (u, v) = (i as Real / n as Real, j as Real / n as Real);
                let mut q = [0.0; 3];
                q[axis] = if sign > 0.0 { 1.0 } else { 0.0 };
                q[(axis + 1) % 3] = u;
                q[(axis + 2) % 3] = v;
                Vec3::from(q)
            };
            for i in 0..n {
                for j in 0..n {
                    let (a, b, c, d) = (pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j + 1));
                    if sign > 0.0 {
                        raw.push([a, b, c]);
                        raw.push([a, c, d]);
                    } else {
                        raw.push([a, c, b]);
                        raw.push([a, d, c]);
                    }
                }
            }
        }
        let (m, w) = build(&raw).unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(m.triangles.len(), 12 * n * n);
        assert_eq!(m.vertices.len(), 6 * n * n + 2);
        assert!((volume(&m) - 1.0).abs() < 1e-12);
        assert_valid(&m);
    }

    #[test]
    fn non_finite_coordinates_are_rejected() {
        let mut raw = cube();
        raw[5][2].y = Real::NAN;
        match build(&raw).unwrap_err() {
            MeshError::NonFinite {
                triangle: 5,
                corner: 2,
                value,
            } => assert!(value.y.is_nan()),
            other => panic!("{other:?}"),
        }
        let mut raw = cube();
        raw[0][0].x = Real::INFINITY;
        let e = build(&raw).unwrap_err();
        assert!(matches!(
            e,
            MeshError::NonFinite {
                triangle: 0,
                corner: 0,
                ..
            }
        ));
        assert!(e.to_string().contains("inf"), "{e}");
    }

    #[test]
    fn empty_and_fully_degenerate_input() {
        assert_eq!(build(&[]).unwrap_err(), MeshError::Empty { given: 0, dropped: 0 });
        let a = Vec3::ZERO;
        let b = Vec3::X;
        assert!(matches!(
            build(&[[a, b, 2.0 * b]]),
            Err(MeshError::Empty { given: 1, .. })
        ));
        assert!(matches!(build(&[[a, a, a]]), Err(MeshError::Empty { given: 1, .. })));
    }

    #[test]
    fn flat_closed_surface_has_zero_volume() {
        // A unit square triangulated along one diagonal on one side and the other diagonal on the
        // other: closed, manifold, orientable, but flat.
        let [a, b, c, d] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]].map(Vec3::from);
        let e = Vec3::new(0.5, 0.5, 0.0);
        // Top: fan around the centre e; bottom: two triangles. Shares the four outer edges.
        let raw = vec![[a, b, e], [b, c, e], [c, d, e], [d, a, e], [a, c, b], [a, d, c]];
        match build(&raw) {
            Err(MeshError::ZeroVolume { volume, .. }) => assert!(volume.abs() < 1e-15),
            other => panic!("{other:?}"),
        }
        // A tetrahedron squashed flat: four faces, all edges shared twice, volume zero.
        let (p, q, r) = (
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        );
        let s = Vec3::new(0.25, 0.25, 0.0);
        let raw = vec![[p, r, q], [p, q, s], [q, r, s], [r, p, s]];
        let e = build(&raw).unwrap_err();
        assert!(matches!(e, MeshError::ZeroVolume { .. }), "{e:?}");
        assert!(e.to_string().contains("no volume"), "{e}");
    }

    /// A Klein-bottle-like one-sided closed surface: a torus grid whose identification in one
    /// direction carries a reflection. Every edge has exactly two incident triangles, but no
    /// consistent orientation exists.
    #[test]
    fn non_orientable_surface_errors() {
        let (nu, nv) = (8usize, 6usize);
        // Vertex (i, j) for i in 0..nu, j in 0..nv; wrapping in i maps j -> nv - 1 - j (flip), in j plain.
        let pos = |i: usize, j: usize| -> Vec3 {
            // Positions only need to be distinct (self-intersection is allowed for this test).
            let (u, v) = (i as Real / nu as Real, j as Real / nv as Real);
            let (su, cu) = (std::f64::consts::TAU * u).sin_cos();
            let (sv, cv) = (std::f64::consts::TAU * v).sin_cos();
            Vec3::new((3.0 + cv) * cu, (3.0 + cv) * su, sv + 0.37 * u)
        };
        let vid = |i: usize, j: usize| -> (usize, usize) {
            if i == nu {
                (0, nv - 1 - (j % nv))
            } else {
                (i, j % nv)
            }
        };
        let at = |i: usize, j: usize| {
            let (a, b) = vid(i, j);
            pos(a, b)
        };
        let mut raw = Vec::new();
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                raw.push([a, b, c]);
                raw.push([a, c, d]);
            }
        }
        match build(&raw).unwrap_err() {
            MeshError::NonOrientable {
                component_triangles, ..
            } => assert_eq!(component_triangles, 2 * nu * nv),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn nested_cavity_keeps_inward_orientation() {
        // A hollow cube: outer cube outward, inner cube facing into the cavity.
        let mut raw = cube_at(Vec3::ZERO, 3.0);
        raw.extend(cube_at(Vec3::ONE, 1.0).into_iter().map(flip));
        let (m, w) = build(&raw).unwrap();
        assert!((volume(&m) - 26.0).abs() < 1e-12, "{}", volume(&m));
        assert_eq!(
            w,
            vec!["mesh has 2 separate closed surfaces (1 of them cavities inside others)".to_string()]
        );
        assert_valid(&m);
        // The same with both orientations wrong.
        let raw: Vec<_> = raw.into_iter().map(flip).collect();
        let (m2, w) = build(&raw).unwrap();
        assert!((volume(&m2) - 26.0).abs() < 1e-12);
        assert!(
            w.iter().any(|l| l == "mesh was inverted (inward normals); flipped"),
            "{w:?}"
        );
        // Two separate cubes, one inverted.
        let mut raw = cube();
        raw.extend(cube_at(Vec3::splat(5.0), 1.0).into_iter().map(flip));
        let (m, w) = build(&raw).unwrap();
        assert!((volume(&m) - 2.0).abs() < 1e-12);
        assert!(
            w.iter().any(|l| l.contains("1 of 2 closed surfaces were inverted")),
            "{w:?}"
        );
    }
}
