//! Tests of the convex overlap: shared helpers here, the cases by concern in the submodules.

use super::clip::{Clip, ClipScratch};
use super::cut::{cut, cut_general, cut_to_cone, CutScratch, Graph, Src};
use super::polyhedron::FacePlane;
use super::*;
use crate::mesh::mass::mass_properties;
use crate::mesh::mass::tests::{box_mesh, icosahedron};
use crate::mesh::repair;
use crate::mesh::TriMesh;
use std::collections::BTreeMap;

mod bench;
mod consistency;
mod construction;
mod cut;
mod engulfed;
mod exact;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn vrel(a: Vec3, b: Vec3, scale: f64) -> f64 {
    (a - b).length() / scale
}

fn poly(m: &TriMesh) -> ConvexPolyhedron {
    ConvexPolyhedron::from_mesh(m).unwrap()
}

/// A cube of edge 1 centred at the origin.
fn cube() -> TriMesh {
    box_mesh(1.0, 1.0, 1.0).map(|v| v - Vec3::splat(0.5))
}

fn read_stl(name: &str) -> TriMesh {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shapes/").to_string() + name;
    let text = std::fs::read_to_string(&path).unwrap();
    let mut corners = Vec::new();
    for line in text.lines() {
        if let Some(rest) = line.trim().strip_prefix("vertex") {
            let c: Vec<f64> = rest.split_whitespace().map(|x| x.parse().unwrap()).collect();
            corners.push(Vec3::new(c[0], c[1], c[2]));
        }
    }
    let raw: Vec<[Vec3; 3]> = corners.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    repair::build(&raw).unwrap().0
}

/// Icosahedron subdivided `k` times, projected onto the sphere of radius `r`.
fn icosphere(k: u32, r: f64) -> TriMesh {
    let mut m = icosahedron();
    for _ in 0..k {
        let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut tris = Vec::new();
        let mut verts = m.vertices.clone();
        let mut midpoint = |a: u32, b: u32, verts: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(0.5 * (verts[a as usize] + verts[b as usize]));
                verts.len() as u32 - 1
            })
        };
        for &[a, b, c] in &m.triangles {
            let ab = midpoint(a, b, &mut verts);
            let bc = midpoint(b, c, &mut verts);
            let ca = midpoint(c, a, &mut verts);
            tris.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        m = TriMesh {
            vertices: verts,
            triangles: tris,
        };
    }
    m.map(|v| v.normalize() * r)
}

/// A fixed, generic rotation from three numbers.
fn rot(a: f64, b: f64, c: f64) -> Quat {
    Quat::from_rotation_z(a) * Quat::from_rotation_y(b) * Quat::from_rotation_x(c)
}

/// Every face of A∩B with its tag, vector areas summed per kind: (A, B, Shared).
fn per_kind_areas(c: &ClipScratch) -> (Vec3, Vec3, Vec3) {
    let (mut sa, mut sb, mut ss) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
    c.for_each_edge(|l, v, w| {
        let FacePlane { normal: n, weight, .. } = c.tab[l as usize];
        let a = n * (0.5 * n.dot(v.cross(w)));
        match weight {
            0.0 => sa += a,
            1.0 => sb += a,
            _ => ss += a,
        }
    });
    (sa, sb, ss)
}

/// The graph's invariants: every edge has its reverse, every face walk closes and carries
/// one label along its edges, and V − E + F = 2 per connected piece (closed surfaces of
/// genus 0).
fn check_graph(g: &Graph) {
    let (nv, ns) = (g.nv, g.ns);
    assert_eq!(g.start[nv] as usize, ns);
    let slot_of = |v: usize, w: u32| {
        (g.start[v] as usize..g.start[v + 1] as usize)
            .find(|&i| g.nbr[i] == w)
            .unwrap_or_else(|| panic!("edge {v} -> {w} has no reverse"))
    };
    for v in 0..nv {
        for i in g.start[v] as usize..g.start[v + 1] as usize {
            let w = g.nbr[i] as usize;
            assert!(w < nv && w != v, "slot {i} of {v} points to {w}");
            slot_of(w, v as u32);
        }
    }
    // Faces: from slot i of v (face lab[i], entered from nbr i), leave to nbr i + 1.
    let mut seen = vec![false; ns];
    let mut faces = 0;
    for v0 in 0..nv {
        for i0 in g.start[v0] as usize..g.start[v0 + 1] as usize {
            if seen[i0] {
                continue;
            }
            faces += 1;
            let l = g.lab[i0];
            let (mut v, mut i) = (v0, i0);
            for _ in 0..=ns {
                seen[i] = true;
                assert_eq!(g.lab[i], l, "one face walk with two labels");
                let (s, e) = (g.start[v] as usize, g.start[v + 1] as usize);
                let w = g.nbr[if i + 1 == e { s } else { i + 1 }] as usize;
                i = slot_of(w, v as u32);
                v = w;
                if i == i0 {
                    break;
                }
            }
            assert_eq!(i, i0, "a face walk does not close");
        }
    }
    // connected components (a kept subset may fall apart into several pieces)
    let mut comp = vec![usize::MAX; nv];
    let mut n_comp = 0;
    for v0 in 0..nv {
        if comp[v0] != usize::MAX {
            continue;
        }
        let mut stack = vec![v0];
        comp[v0] = n_comp;
        while let Some(v) = stack.pop() {
            for i in g.start[v] as usize..g.start[v + 1] as usize {
                let w = g.nbr[i] as usize;
                if comp[w] == usize::MAX {
                    comp[w] = n_comp;
                    stack.push(w);
                }
            }
        }
        n_comp += 1;
    }
    assert_eq!(nv as i64 - ns as i64 / 2 + faces, 2 * n_comp as i64, "V - E + F");
}
