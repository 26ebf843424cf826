//! The cut on the vertex graph: closed, consistent graphs for any kept subset; the cone
//! shortcut equal to the general cut.

use super::*;

#[test]
fn every_kept_subset_cuts_into_a_closed_graph() {
    // All 254 proper subsets of a cube's corners kept (d = -1 kept, +1 removed, whatever the
    // geometry), and an icosahedron's with up to 4 corners removed: the cut graph is closed
    // and consistent. Subsets that keep two separate runs of one face (opposite corners of
    // a square) take the walking fallback, the others the label matching; both are checked.
    let mut walked = [0, 0];
    for (p, max_removed) in [(poly(&cube()), 8), (poly(&icosahedron()), 4)] {
        let nv = p.vertices.len();
        for mask in 1u32..(1 << nv) - 1 {
            if (mask.count_ones() as usize) > max_removed {
                continue;
            }
            let d: Vec<Real> = (0..nv).map(|v| if mask >> v & 1 == 1 { 1.0 } else { -1.0 }).collect();
            let (mut g, mut sc) = (Graph::default(), CutScratch::default());
            let w = cut(
                Src::of_body(&p),
                &d,
                p.faces.len() as u32,
                p.faces.len() + 1,
                &mut g,
                &mut sc,
            );
            walked[w as usize] += 1;
            check_graph(&g);
            // and a second cut of the result, through the working-graph path
            let d2: Vec<Real> = (0..g.nv).map(|v| if v % 3 == 0 { 1.0 } else { -1.0 }).collect();
            if d2.iter().any(|&x| x < 0.0) {
                let mut g2 = Graph::default();
                cut(
                    Src::of_graph(&g),
                    &d2,
                    p.faces.len() as u32 + 1,
                    p.faces.len() + 2,
                    &mut g2,
                    &mut sc,
                );
                check_graph(&g2);
            }
        }
    }
    println!("kept subsets: {} linked by label, {} by walking", walked[0], walked[1]);
    assert!(walked[0] > 100 && walked[1] > 10, "{walked:?}");
}

#[test]
fn a_corner_cut_off_is_the_general_cut_bit_for_bit() {
    // Each corner of a cube, an icosahedron and an icosphere kept alone by a plane across
    // its edges (and by one through it): the cone is the general cut's graph exactly.
    let mut n = 0;
    for p in [poly(&cube()), poly(&icosahedron()), poly(&icosphere(2, 1.0))] {
        for v in 0..p.vertices.len() {
            let dir = (p.vertices[v] - p.centre).normalize();
            let top = dir.dot(p.vertices[v]);
            for depth in [0.0, 1e-3, 0.05] {
                let d: Vec<Real> = p.vertices.iter().map(|&x| top - depth - dir.dot(x)).collect();
                let d: Vec<Real> = d.iter().map(|&x| if x.abs() < 1e-15 { 0.0 } else { x }).collect();
                if d.iter().filter(|&&x| x <= 0.0).count() != 1 {
                    continue;
                }
                let (mut g1, mut g2, mut sc) = (Graph::default(), Graph::default(), CutScratch::default());
                let cap = p.faces.len() as u32;
                let v = d.iter().position(|&x| x <= 0.0).unwrap();
                cut_to_cone(Src::of_body(&p), &d, v, cap, &mut g1);
                cut_general(Src::of_body(&p), &d, cap, p.faces.len() + 1, &mut g2, &mut sc);
                check_graph(&g1);
                let bits = |g: &Graph| {
                    g.pos()
                        .iter()
                        .map(|x| x.to_array().map(f64::to_bits))
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(&g1), bits(&g2));
                assert_eq!(g1.start[..=g1.nv], g2.start[..=g2.nv]);
                assert_eq!(g1.nbr[..g1.ns], g2.nbr[..g2.ns]);
                assert_eq!(g1.lab[..g1.ns], g2.lab[..g2.ns]);
                n += 1;
            }
        }
    }
    assert!(n > 100, "{n}");
}
