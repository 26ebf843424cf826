//! Convex hull of a point set, as a closed triangle mesh on the input points.
//!
//! Quickhull (Barber, Dobkin & Huhdanpaa 1996): a tetrahedron of extreme points, then, face by
//! face, the point farthest outside it joins the hull; the faces it sees are replaced by a fan
//! from it to their horizon, and the points outside them move to the new faces. Whether a point
//! sees a face is decided by Shewchuk's exact `orient3d` (the `robust` crate), so the faces a
//! point sees always form one disk and the result is convex in exact arithmetic, however nearly
//! coplanar the points (a cube written in float32 has faces folded by one rounding step).
//! Points on a face's plane are not outside it: the hull's corners are extreme points only, and
//! a flat face may come out as several coplanar triangles.

use crate::{Real, Vec3};
use robust::{orient3d, Coord3D};

/// Why no hull exists.
#[derive(Clone, Debug, PartialEq)]
pub enum HullError {
    /// Fewer than 4 points, or all points on one plane.
    Flat,
    /// A coordinate is NaN or infinite.
    NotFinite,
    /// The faces a point sees did not form one disk: impossible with exact predicates, reported
    /// rather than trusted.
    Inconsistent,
}

/// The hull's triangles (indices into the input points, counter-clockwise seen from outside).
pub fn convex_hull(points: &[Vec3]) -> Result<Vec<[u32; 3]>, HullError> {
    if points.iter().any(|p| !p.is_finite()) {
        return Err(HullError::NotFinite);
    }
    let tet = initial_tetrahedron(points).ok_or(HullError::Flat)?;
    let mut h = Hull {
        points,
        faces: Vec::new(),
        visible: Vec::new(),
        horizon: Vec::new(),
        orphans: Vec::new(),
        new_faces: Vec::new(),
    };
    h.start(tet);
    h.grow()?;
    Ok(h.faces.iter().filter(|f| f.alive).map(|f| f.v).collect())
}

fn c3(p: Vec3) -> Coord3D<Real> {
    Coord3D { x: p.x, y: p.y, z: p.z }
}

/// Exact orientation: negative when `p` is strictly in front of (outside) the triangle a, b, c
/// (counter-clockwise seen from outside), zero on its plane. The magnitude is six times the
/// tetrahedron's volume: among points in front of one face, the largest is the farthest.
fn orient(points: &[Vec3], v: [u32; 3], p: Vec3) -> Real {
    let [a, b, c] = v.map(|i| c3(points[i as usize]));
    orient3d(a, b, c, c3(p))
}

/// Four points spanning a tetrahedron: extremes along x, then the farthest from that line and
/// from that plane; `None` if all points are on one plane.
fn initial_tetrahedron(points: &[Vec3]) -> Option<[u32; 4]> {
    if points.len() < 4 {
        return None;
    }
    let arg = |key: &dyn Fn(Vec3) -> Real| -> u32 {
        let mut best = 0;
        for (i, p) in points.iter().enumerate() {
            if key(*p) > key(points[best]) {
                best = i;
            }
        }
        best as u32
    };
    let a = arg(&|p| -p.x);
    let b = arg(&|p| p.distance_squared(points[a as usize]));
    let (pa, pb) = (points[a as usize], points[b as usize]);
    let c = arg(&|p| (p - pa).cross(pb - pa).length_squared());
    let pc = points[c as usize];
    let n = (pb - pa).cross(pc - pa);
    let d = arg(&|p| n.dot(p - pa).abs());
    let o = orient(points, [a, b, c], points[d as usize]);
    if o == 0.0 {
        // the float search may miss a point off the plane that exact arithmetic sees
        let d = (0..points.len() as u32).find(|&i| orient(points, [a, b, c], points[i as usize]) != 0.0)?;
        return Some([a, b, c, d]);
    }
    Some([a, b, c, d])
}

struct Face {
    /// Corners, counter-clockwise seen from outside.
    v: [u32; 3],
    /// The face across edge v[k] → v[k + 1].
    adj: [u32; 3],
    alive: bool,
    /// Points strictly in front of this face (and of no face examined before it).
    outside: Vec<u32>,
}

struct Hull<'a> {
    points: &'a [Vec3],
    faces: Vec<Face>,
    // scratch of one step
    visible: Vec<u32>,
    horizon: Vec<(u32, u32, u32)>,
    orphans: Vec<u32>,
    new_faces: Vec<u32>,
}

impl Hull<'_> {
    fn start(&mut self, [a, b, c, d]: [u32; 4]) {
        // orient the base so that d is behind it (orient > 0 means d inside)
        let (b, c) = if orient(self.points, [a, b, c], self.points[d as usize]) > 0.0 {
            (b, c)
        } else {
            (c, b)
        };
        let tris = [[a, b, c], [a, d, b], [b, d, c], [c, d, a]];
        for v in tris {
            self.faces.push(Face {
                v,
                adj: [u32::MAX; 3],
                alive: true,
                outside: Vec::new(),
            });
        }
        self.link_all(&[0, 1, 2, 3]);
        let used = [a, b, c, d];
        let all: Vec<u32> = (0..self.points.len() as u32).filter(|i| !used.contains(i)).collect();
        self.assign(&all, &[0, 1, 2, 3]);
    }

    /// Sets the adjacency among `fs` (faces that share edges with each other only).
    fn link_all(&mut self, fs: &[u32]) {
        for &f in fs {
            for k in 0..3 {
                let (p, q) = (self.faces[f as usize].v[k], self.faces[f as usize].v[(k + 1) % 3]);
                for &g in fs {
                    let gv = self.faces[g as usize].v;
                    if let Some(m) = (0..3).find(|&m| gv[m] == q && gv[(m + 1) % 3] == p) {
                        self.faces[f as usize].adj[k] = g;
                        self.faces[g as usize].adj[m] = f;
                    }
                }
            }
        }
    }

    /// Gives each point to the first face of `fs` it is strictly in front of; others are inside.
    fn assign(&mut self, pts: &[u32], fs: &[u32]) {
        for &p in pts {
            let x = self.points[p as usize];
            if let Some(&f) = fs
                .iter()
                .find(|&&f| orient(self.points, self.faces[f as usize].v, x) < 0.0)
            {
                self.faces[f as usize].outside.push(p);
            }
        }
    }

    fn grow(&mut self) -> Result<(), HullError> {
        let mut f = 0;
        while f < self.faces.len() {
            if !self.faces[f].alive || self.faces[f].outside.is_empty() {
                f += 1;
                continue;
            }
            let apex = self.farthest(f);
            self.add(f as u32, apex)?;
        }
        Ok(())
    }

    /// The point of face f's outside set farthest in front of it.
    fn farthest(&self, f: usize) -> u32 {
        let face = &self.faces[f];
        let mut best = (0.0, face.outside[0]);
        for &p in &face.outside {
            let h = -orient(self.points, face.v, self.points[p as usize]);
            if h > best.0 {
                best = (h, p);
            }
        }
        best.1
    }

    /// Adds `apex` (in front of face `f`): the faces it sees go, a fan to their horizon comes.
    fn add(&mut self, f: u32, apex: u32) -> Result<(), HullError> {
        let x = self.points[apex as usize];
        // the visible faces, by a search from f over faces the apex is strictly in front of
        self.visible.clear();
        self.horizon.clear();
        self.faces[f as usize].alive = false;
        self.visible.push(f);
        let mut i = 0;
        while i < self.visible.len() {
            let g = self.visible[i] as usize;
            i += 1;
            for k in 0..3 {
                let h = self.faces[g].adj[k];
                if !self.faces[h as usize].alive {
                    continue; // visible already
                }
                if orient(self.points, self.faces[h as usize].v, x) < 0.0 {
                    self.faces[h as usize].alive = false;
                    self.visible.push(h);
                }
            }
        }
        // horizon edges: an edge of a visible face whose neighbour stays
        for &g in &self.visible {
            let face = &self.faces[g as usize];
            for k in 0..3 {
                let h = face.adj[k];
                if self.faces[h as usize].alive {
                    self.horizon.push((face.v[k], face.v[(k + 1) % 3], h));
                }
            }
        }
        self.orphans.clear();
        for &g in &self.visible {
            let out = std::mem::take(&mut self.faces[g as usize].outside);
            self.orphans.extend(out.into_iter().filter(|&p| p != apex));
        }
        // the fan: one face (p, q, apex) per horizon edge p → q, linked to the face beyond it
        // and, through the shared corners, to its neighbours in the fan
        self.new_faces.clear();
        for &(p, q, beyond) in &self.horizon {
            let id = self.faces.len() as u32;
            self.faces.push(Face {
                v: [p, q, apex],
                adj: [beyond, u32::MAX, u32::MAX],
                alive: true,
                outside: Vec::new(),
            });
            let b = &mut self.faces[beyond as usize];
            let m = (0..3)
                .find(|&m| b.v[m] == q && b.v[(m + 1) % 3] == p)
                .expect("horizon edge");
            b.adj[m] = id;
            self.new_faces.push(id);
        }
        // fan neighbours: face (p, q, apex) meets (q, r, apex) across q → apex
        self.new_faces.sort_unstable_by_key(|&g| self.faces[g as usize].v[0]);
        for idx in 0..self.new_faces.len() {
            let g = self.new_faces[idx];
            let q = self.faces[g as usize].v[1];
            let j = self
                .new_faces
                .binary_search_by_key(&q, |&h| self.faces[h as usize].v[0])
                .map_err(|_| HullError::Inconsistent)?;
            let h = self.new_faces[j];
            self.faces[g as usize].adj[1] = h;
            self.faces[h as usize].adj[2] = g;
        }
        let orphans = std::mem::take(&mut self.orphans);
        let fan = std::mem::take(&mut self.new_faces);
        self.assign(&orphans, &fan);
        self.orphans = orphans;
        self.new_faces = fan;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::mass_properties;
    use crate::mesh::TriMesh;

    fn mesh(points: &[Vec3]) -> TriMesh {
        TriMesh {
            vertices: points.to_vec(),
            triangles: convex_hull(points).unwrap(),
        }
    }

    /// Every point behind or on every hull face (exactly), every edge shared by two faces.
    fn check_hull(points: &[Vec3], tris: &[[u32; 3]]) {
        for t in tris {
            for p in points {
                assert!(orient(points, *t, *p) >= 0.0);
            }
        }
        let mut edges: Vec<(u32, u32)> = tris
            .iter()
            .flat_map(|t| (0..3).map(|k| (t[k], t[(k + 1) % 3])))
            .collect();
        edges.sort_unstable();
        assert!(edges.windows(2).all(|w| w[0] != w[1]));
        for &(a, b) in &edges {
            assert!(edges.binary_search(&(b, a)).is_ok());
        }
    }

    #[test]
    fn cube_corners_with_interior_and_face_points() {
        let mut pts = Vec::new();
        for i in 0..8 {
            pts.push(Vec3::new(
                (i & 1) as Real,
                ((i >> 1) & 1) as Real,
                ((i >> 2) & 1) as Real,
            ));
        }
        pts.push(Vec3::splat(0.5)); // inside
        pts.push(Vec3::new(0.5, 0.5, 1.0)); // on a face: not a corner
        pts.push(Vec3::new(0.0, 0.5, 0.5));
        let tris = convex_hull(&pts).unwrap();
        check_hull(&pts, &tris);
        let m = mesh(&pts);
        assert!((mass_properties(&m).volume - 1.0).abs() < 1e-15);
        let mut used: Vec<u32> = tris.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used, (0..8).collect::<Vec<_>>());
    }

    #[test]
    fn nearly_coplanar_points_give_a_valid_hull() {
        // a rotated cube in float32, then many points on a sphere in float32
        let q = crate::Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let f32ed = |v: Vec3| Vec3::new(v.x as f32 as Real, v.y as f32 as Real, v.z as f32 as Real);
        let cube: Vec<Vec3> = (0..8)
            .map(|i| {
                f32ed(
                    q * Vec3::new(
                        (i & 1) as Real - 0.5,
                        ((i >> 1) & 1) as Real - 0.5,
                        ((i >> 2) & 1) as Real - 0.5,
                    ),
                )
            })
            .collect();
        let t = convex_hull(&cube).unwrap();
        check_hull(&cube, &t);
        assert!((mass_properties(&mesh(&cube)).volume - 1.0).abs() < 1e-6);
        // a UV sphere's vertices: rings of equal latitude, exactly coplanar in real numbers
        let mut s = Vec::new();
        let (nu, nv) = (40, 20);
        s.push(Vec3::Z);
        s.push(-Vec3::Z);
        for j in 1..nv {
            let th = std::f64::consts::PI * j as Real / nv as Real;
            for i in 0..nu {
                let ph = 2.0 * std::f64::consts::PI * i as Real / nu as Real;
                s.push(f32ed(Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())));
            }
        }
        let t = convex_hull(&s).unwrap();
        check_hull(&s, &t);
    }

    #[test]
    fn degenerate_point_sets_give_valid_hulls() {
        let mut rng = crate::rng::Rng::new(7);
        let f32ed = |v: Vec3| Vec3::new(v.x as f32 as Real, v.y as f32 as Real, v.z as f32 as Real);
        // an integer lattice: every face plane holds many points, every edge line several
        let mut lattice = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                for k in 0..5 {
                    lattice.push(Vec3::new(i as Real, j as Real, k as Real));
                }
            }
        }
        let t = convex_hull(&lattice).unwrap();
        check_hull(&lattice, &t);
        let m = TriMesh {
            vertices: lattice.clone(),
            triangles: t,
        };
        assert!((mass_properties(&m).volume - 64.0).abs() < 1e-12);
        for case in 0..40 {
            let n = 20 + (rng.next_u64() % 300) as usize;
            let mut pts: Vec<Vec3> = (0..n)
                .map(|_| {
                    let v = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
                    match case % 4 {
                        0 => f32ed(v.normalize()),                           // sphere in float32
                        1 => f32ed(v / v.abs().max_element() * 1e3),         // cube surface, far scale
                        2 => (v * 8.0).round() / 8.0,                        // a coarse grid
                        _ => Vec3::new(v.x, v.y, (v.z * 3.0).round() / 3.0), // four planes
                    }
                })
                .collect();
            // duplicates
            for k in 0..n / 10 {
                pts.push(pts[k * 3 % n]);
            }
            let t = convex_hull(&pts).unwrap();
            check_hull(&pts, &t);
        }
    }

    #[test]
    fn flat_and_bad_input_are_refused() {
        let flat = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
        assert_eq!(convex_hull(&flat), Err(HullError::Flat));
        assert_eq!(convex_hull(&flat[..3]), Err(HullError::Flat));
        let nan = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(0.0, 0.0, Real::NAN)];
        assert_eq!(convex_hull(&nan), Err(HullError::NotFinite));
    }
}
