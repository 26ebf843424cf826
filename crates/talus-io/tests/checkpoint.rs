//! The checkpoint format (talus-io `checkpoint`): every field of the state comes back with the
//! same bits, for spheres and mesh bodies in contact; every truncation, every flipped byte and
//! a payload with a consistent checksum but impossible counts are errors, never a panic or a
//! silent misread.

use std::sync::Arc;
use talus_core::builder::{PackSpec, SceneBuilder, Settings};
use talus_core::material::Interaction;
use talus_core::pack::Region;
use talus_core::shape::MeshShape;
use talus_core::simulation::Instability;
use talus_core::{Simulation, Vec3};
use talus_io::checkpoint::{self, Checkpoint, DecodeError, OutputPosition, HEADER_LEN, VERSION};

/// What [`settled`] pours.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Spheres,
    Icosahedra,
    /// U-shaped prisms: non-convex, contacts with several regions.
    Us,
}

/// `n` particles dropped into a box of planes, run `steps`.
fn settled(kind: Kind, n: usize, steps: u64) -> Simulation {
    let mut b = SceneBuilder::new(Settings::new(1e-5).with_gravity(Vec3::new(0.0, -9.81, 0.0)));
    let glass = b.material("glass", 2500.0, 1e7, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.5,
        friction: 0.4,
        rolling_friction: 0.0,
    });
    let shape = match kind {
        Kind::Icosahedra => {
            let ico = talus_core::mesh::primitives::icosphere(0, 0.006);
            b.mesh_shape("ico", Arc::new(MeshShape::new(&ico, 4.0)))
        }
        Kind::Us => {
            let u = talus_core::mesh::primitives::u_prism(1.0).map(|v| v * 0.0025);
            b.mesh_shape("u", Arc::new(MeshShape::new(&u, 4.0)))
        }
        Kind::Spheres => b.sphere_shape("ball", 0.01),
    };
    b.plane_wall("floor", Vec3::ZERO, Vec3::Y, glass);
    b.plane_wall("left", Vec3::ZERO, Vec3::X, glass);
    b.pack(
        "bed",
        PackSpec {
            region: Region::Box {
                min: Vec3::ZERO,
                max: Vec3::new(0.06, 0.03, 0.06),
            },
            count: n,
            shape,
            material: glass,
            seed: 5,
            velocity: Vec3::new(0.0, -1.0, 0.0),
            random_orientation: true,
        },
    );
    let mut sim = b.build().expect("valid scene").sim;
    sim.advance(steps);
    sim
}

fn checkpoint_of(sim: &Simulation) -> Checkpoint {
    Checkpoint {
        talus_version: "0.1.0".into(),
        scene: "[simulation]\ndt = 1e-5\n".into(),
        state: sim.state(),
        output: OutputPosition {
            snapshots: 3,
            last_snapshot: Some(200),
            series: vec![(0.002, "particles_000002.vtu".into(), 0)],
            stats_len: 321,
            stats_last_row: "0.002,200,12,0,3,0.1,0.0\n".into(),
            trace_len: Some(99),
            walls_len: Some(4321),
        },
    }
}

#[test]
fn a_checkpoint_reads_back_with_the_same_bits() {
    for kind in [Kind::Spheres, Kind::Icosahedra, Kind::Us] {
        let (n, steps) = match kind {
            Kind::Spheres => (40, 2500),
            Kind::Icosahedra => (20, 2500),
            Kind::Us => (30, 8000),
        };
        let sim = settled(kind, n, steps);
        let mut c = checkpoint_of(&sim);
        let nb = c.state.neighbors.as_ref().unwrap();
        assert!(nb.pairs.iter().any(|p| p.active), "{kind:?}: no pair in contact");
        assert!(nb.walls.iter().any(|w| w.active), "{kind:?}: no wall contact");
        if kind == Kind::Icosahedra {
            assert!(nb.pairs.iter().any(|p| p.witness != 0), "no remembered face");
        }
        if kind == Kind::Us {
            assert!(
                nb.regions.iter().any(|r| !r.wall) && nb.regions.iter().any(|r| r.wall),
                "contact regions of pairs and walls: {:?}",
                nb.regions
            );
        }
        c.state.instability = Some(Instability {
            step: 7,
            ids: vec![1, 2],
            reason: "test".into(),
        });
        c.state.pending_removal = vec![4];
        // -0.0 and NaN payloads come back as they were
        c.state.particles.ext_force[0] = Vec3::new(-0.0, f64::from_bits(0x7ff8_0000_0000_0123), 1e-300);
        let bytes = checkpoint::encode(&c);
        let back = checkpoint::decode(&bytes).unwrap();
        assert_eq!(checkpoint::encode(&back), bytes, "{kind:?}: a second encoding differs");
        let f = back.state.particles.ext_force[0];
        assert_eq!(f.y.to_bits(), 0x7ff8_0000_0000_0123);
        assert!(f.x.is_sign_negative());
        c.state.particles.ext_force[0] = Vec3::ZERO;
        let mut back = back;
        back.state.particles.ext_force[0] = Vec3::ZERO;
        assert_eq!(back, c, "{kind:?}");
    }
}

#[test]
fn every_truncation_and_every_flipped_byte_is_refused() {
    let sim = settled(Kind::Us, 4, 200);
    let bytes = checkpoint::encode(&checkpoint_of(&sim));
    for len in 0..bytes.len() {
        let e = checkpoint::decode(&bytes[..len]).unwrap_err();
        assert!(
            matches!(e, DecodeError::Damaged(_) | DecodeError::NotACheckpoint),
            "{len}: {e:?}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(checkpoint::decode(&longer), Err(DecodeError::Damaged(m)) if m.contains("longer")));
    for at in 0..bytes.len() {
        for bit in [0x01u8, 0x80] {
            let mut b = bytes.clone();
            b[at] ^= bit;
            let e = checkpoint::decode(&b).unwrap_err();
            match at {
                0..8 => assert_eq!(e, DecodeError::NotACheckpoint),
                8..12 => assert!(matches!(e, DecodeError::Version(v) if v != VERSION)),
                _ => assert!(matches!(e, DecodeError::Damaged(_)), "{at}: {e:?}"),
            }
        }
    }
}

/// A payload whose checksum is right but whose contents are not (a bug or a crafted file):
/// bad counts, flags and text are errors, and nothing is allocated beyond the file.
#[test]
fn a_consistent_checksum_over_impossible_contents_is_refused() {
    let sim = settled(Kind::Spheres, 3, 10);
    let bytes = checkpoint::encode(&checkpoint_of(&sim));
    let reseal = |mut b: Vec<u8>| {
        let sum = checkpoint::crc64(&b[HEADER_LEN..]);
        b[20..28].copy_from_slice(&sum.to_le_bytes());
        b
    };
    // the payload starts with the version text: its length, then the scene's
    let mut huge = bytes.clone();
    huge[HEADER_LEN..HEADER_LEN + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    let e = checkpoint::decode(&reseal(huge)).unwrap_err();
    assert!(
        matches!(&e, DecodeError::Damaged(m) if m.contains("more than")),
        "{e:?}"
    );
    let mut not_utf8 = bytes.clone();
    not_utf8[HEADER_LEN + 8] = 0xff;
    let e = checkpoint::decode(&reseal(not_utf8)).unwrap_err();
    assert!(matches!(&e, DecodeError::Damaged(m) if m.contains("UTF-8")), "{e:?}");
    // every byte of the payload changed, checksum resealed: an error or a checkpoint, no panic
    for at in HEADER_LEN..bytes.len() {
        let mut b = bytes.clone();
        b[at] = b[at].wrapping_add(0x5b);
        let _ = checkpoint::decode(&reseal(b));
    }
}
