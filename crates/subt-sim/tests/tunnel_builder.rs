//! Builder tunnels of known size: ray casts and clearances give the analytic distances.

use subt_sim::world::{Blockage, CrossSection, JunctionExit, Roughness, Segment, TunnelSpec};
use subt_sim::World;

const TOL_M: f64 = 1e-4;

fn hit(world: &World, o: [f64; 3], d: [f64; 3]) -> f64 {
    world.cast_ray(o, d, 100.0).unwrap_or(f64::INFINITY)
}

#[test]
fn straight_rectangular_tunnel_ray_casts_are_analytic() {
    let world = TunnelSpec::straight(50.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap();
    let o = [10.0, 0.0, 1.0];
    assert!((hit(&world, o, [0.0, 1.0, 0.0]) - 2.0).abs() < TOL_M);
    assert!((hit(&world, o, [0.0, -1.0, 0.0]) - 2.0).abs() < TOL_M);
    assert!((hit(&world, o, [0.0, 0.0, -1.0]) - 1.0).abs() < TOL_M);
    assert!((hit(&world, o, [0.0, 0.0, 1.0]) - 2.0).abs() < TOL_M);
    // The start is capped, the end open.
    assert!((hit(&world, o, [-1.0, 0.0, 0.0]) - 10.0).abs() < TOL_M);
    assert_eq!(world.cast_ray(o, [1.0, 0.0, 0.0], 100.0), None);
    // A diagonal ray at 45 deg reaches the side wall after 2 sqrt(2).
    assert!((hit(&world, o, [1.0, 1.0, 0.0]) - 2.0 * 2f64.sqrt()).abs() < TOL_M);
    // Beyond max range: nothing.
    assert_eq!(world.cast_ray(o, [0.0, 1.0, 0.0], 1.5), None);
    // Clearance: the floor is the closest surface; the ball test agrees.
    assert!((world.distance_to(o) - 1.0).abs() < TOL_M);
    assert!((world.distance_to([10.0, 1.5, 1.5]) - 0.5).abs() < TOL_M);
    assert!(world.intersects_ball([10.0, 1.5, 1.5], 0.55));
    assert!(!world.intersects_ball([10.0, 1.5, 1.5], 0.45));
}

#[test]
fn arched_tunnel_has_its_crown_and_springline() {
    let world = TunnelSpec::straight(30.0, CrossSection::arched(4.0, 3.0))
        .build_world()
        .unwrap();
    // Walls rise 1 m, then a half circle of radius 2 m: crown at 3 m.
    let up = hit(&world, [10.0, 0.0, 0.5], [0.0, 0.0, 1.0]);
    assert!((up - 2.5).abs() < 0.01, "crown {up}");
    let side = hit(&world, [10.0, 0.0, 0.5], [0.0, 1.0, 0.0]);
    assert!((side - 2.0).abs() < TOL_M, "wall {side}");
    // At 2 m height the roof is at |y| = sqrt(4 - 1) = 1.732 (chords sag inside by < 2 cm).
    let roof = hit(&world, [10.0, 0.0, 2.0], [0.0, 1.0, 0.0]);
    assert!((roof - 3f64.sqrt()).abs() < 0.03, "roof {roof}");
}

#[test]
fn hundred_metre_tunnels_stay_at_a_few_thousand_triangles() {
    for cs in [
        CrossSection::rectangular(6.0, 4.0),
        CrossSection::arched(3.5, 3.0),
    ] {
        let g = TunnelSpec::straight(100.0, cs).build().unwrap();
        assert!(
            g.mesh.triangle_count() < 5000,
            "{:?}: {}",
            cs,
            g.mesh.triangle_count()
        );
    }
}

#[test]
fn arc_keeps_the_width_along_the_bend() {
    let spec = TunnelSpec {
        segments: vec![
            Segment::straight(5.0),
            Segment::arc(10.0, 90.0),
            Segment::straight(5.0),
        ],
        cross_section: CrossSection::rectangular(4.0, 3.0),
        ..TunnelSpec::default()
    };
    let world = spec.build_world().unwrap();
    // End of the path: 5 + 10 = 15 m along x, 10 + 5 m along y, heading +y.
    let end = *world.path_world_m().last().unwrap();
    assert!(
        (end[0] - 15.0).abs() < 1e-9 && (end[1] - 15.0).abs() < 1e-9,
        "{end:?}"
    );
    // Halfway round the bend (45 deg): radial rays to both walls sum to the width (chords of
    // the polygonal bend make it a little less).
    let c = [5.0, 10.0];
    let a = 45f64.to_radians();
    let p = [c[0] + 10.0 * a.sin(), c[1] - 10.0 * a.cos(), 1.5];
    let radial = [a.sin(), -a.cos(), 0.0];
    let outer = hit(&world, p, radial);
    let inner = hit(&world, p, [-radial[0], -radial[1], 0.0]);
    assert!((outer + inner - 4.0).abs() < 0.05, "outer {outer} inner {inner}");
    assert!(world.distance_to(p) > 1.4);
}

#[test]
fn s_curve_shifts_the_tunnel_and_stays_clear_along_the_path() {
    let spec = TunnelSpec::s_shaped(CrossSection::arched(3.5, 3.0), 10.0, 2, 30.0, 5.0);
    let world = spec.build_world().unwrap();
    let end = *world.path_world_m().last().unwrap();
    assert!((end[0] - 80.0).abs() < 1e-9 && end[1].abs() < 1e-9, "{end:?}");
    for p in world.path_world_m().iter().skip(2) {
        let clearance = world.distance_to(*p);
        assert!(clearance > 1.4, "path point {p:?}: clearance {clearance}");
    }
}

#[test]
fn cross_junction_has_open_sides_and_capped_stubs() {
    let spec = TunnelSpec {
        cross_section: CrossSection::arched(4.0, 3.5),
        segments: vec![
            Segment::straight(10.0),
            Segment::cross(8.0),
            Segment::straight(10.0),
        ],
        end_capped: true,
        ..TunnelSpec::default()
    };
    let world = spec.build_world().unwrap();
    let centre = [12.0, 0.0, 1.0];
    // Left and right: through the chamber half (2 m) and the 8 m stub to its cap.
    assert!((hit(&world, centre, [0.0, 1.0, 0.0]) - 10.0).abs() < TOL_M);
    assert!((hit(&world, centre, [0.0, -1.0, 0.0]) - 10.0).abs() < TOL_M);
    // Forward: to the capped end at 10 + 4 + 10 = 24 m.
    assert!((hit(&world, centre, [1.0, 0.0, 0.0]) - 12.0).abs() < TOL_M);
    // The chamber roof is flat at the crown height.
    assert!((hit(&world, centre, [0.0, 0.0, 1.0]) - 2.5).abs() < TOL_M);
    // The path goes straight through the chamber centre.
    let path_len = world.path_length_m();
    assert!((path_len - 24.0).abs() < 1e-9, "path {path_len}");
}

#[test]
fn tee_junction_turns_the_main_tunnel() {
    let spec = TunnelSpec {
        cross_section: CrossSection::rectangular(4.0, 3.0),
        segments: vec![
            Segment::straight(10.0),
            Segment::tee(JunctionExit::Left, 6.0),
            Segment::straight(10.0),
        ],
        ..TunnelSpec::default()
    };
    let world = spec.build_world().unwrap();
    let centre = [12.0, 0.0, 1.5];
    // Forward is a wall of the chamber; right is the 6 m stub; left is the main tunnel (open).
    assert!((hit(&world, centre, [1.0, 0.0, 0.0]) - 2.0).abs() < TOL_M);
    assert!((hit(&world, centre, [0.0, -1.0, 0.0]) - 8.0).abs() < TOL_M);
    assert_eq!(world.cast_ray(centre, [0.0, 1.0, 0.0], 100.0), None);
    let end = *world.path_world_m().last().unwrap();
    assert!(
        (end[0] - 12.0).abs() < 1e-9 && (end[1] - 12.0).abs() < 1e-9,
        "{end:?}"
    );
}

#[test]
fn blockage_blocks_except_through_its_gap() {
    let cs = CrossSection::rectangular(6.0, 4.0);
    let full = TunnelSpec {
        blockages: vec![Blockage::full(30.0)],
        ..TunnelSpec::straight(60.0, cs)
    }
    .build_world()
    .unwrap();
    let start = full.start_pose().unwrap().position_world_m;
    // Slab centred at 30 m, 2 m thick: its near face is at 29 m; the start is at 2 m.
    assert!((hit(&full, start, [1.0, 0.0, 0.0]) - 27.0).abs() < TOL_M);

    let gap = TunnelSpec {
        blockages: vec![Blockage {
            gap_lateral_m: 1.0,
            ..Blockage::with_gap(30.0, 1.5, 1.2)
        }],
        ..TunnelSpec::straight(60.0, cs)
    }
    .build_world()
    .unwrap();
    // Through the gap (centred 1 m left, at the flight height 2 m): nothing to the open end.
    assert_eq!(gap.cast_ray([2.0, 1.0, 2.0], [1.0, 0.0, 0.0], 100.0), None);
    // Beside it, and below it, the rock.
    assert!((hit(&gap, [2.0, -1.0, 2.0], [1.0, 0.0, 0.0]) - 27.0).abs() < TOL_M);
    assert!((hit(&gap, [2.0, 1.0, 1.0], [1.0, 0.0, 0.0]) - 27.0).abs() < TOL_M);
    // In the gap, the clearance is half the gap width (to its side faces) or less.
    assert!((gap.distance_to([30.0, 1.0, 2.0]) - 0.6).abs() < TOL_M);
    assert!(gap.intersects_ball([30.0, 1.0, 2.0], 0.65));
}

#[test]
fn rough_walls_are_seeded_and_bounded() {
    let rough = |seed| TunnelSpec {
        roughness: Roughness {
            amplitude_m: 0.3,
            wavelength_m: 1.5,
            seed,
            ..Roughness::default()
        },
        ..TunnelSpec::straight(40.0, CrossSection::arched(4.0, 3.5))
    };
    let a = rough(1).build().unwrap();
    let b = rough(1).build().unwrap();
    let c = rough(2).build().unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_ne!(a.mesh, c.mesh);
    let world = rough(1).build_world().unwrap();
    let mut widths = Vec::new();
    for k in 0..30 {
        let o = [5.0 + k as f64, 0.0, 1.0];
        let w = hit(&world, o, [0.0, 1.0, 0.0]) + hit(&world, o, [0.0, -1.0, 0.0]);
        assert!((4.0 - 0.6 - 1e-6..=4.0 + 0.6 + 1e-6).contains(&w), "width {w}");
        widths.push(w);
        // The floor stays flat.
        assert!((hit(&world, o, [0.0, 0.0, -1.0]) - 1.0).abs() < TOL_M);
    }
    let spread =
        widths.iter().cloned().fold(f64::MIN, f64::max) - widths.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.1, "walls are not rough: spread {spread}");
}

#[test]
fn bad_specs_are_named_errors() {
    let spec = TunnelSpec {
        segments: vec![Segment::straight(10.0), Segment::arc(1.0, 90.0)],
        ..TunnelSpec::default()
    };
    let err = spec.build().unwrap_err().to_string();
    assert!(err.contains("tunnel.segments[1].radius_m"), "{err}");
    let spec = TunnelSpec {
        blockages: vec![Blockage::full(500.0)],
        ..TunnelSpec::default()
    };
    let err = spec.build().unwrap_err().to_string();
    assert!(err.contains("tunnel.blockages[0].at_m"), "{err}");
    let spec = TunnelSpec {
        segments: vec![Segment::Junction {
            exit: JunctionExit::Left,
            forward_branch_m: None,
            left_branch_m: Some(3.0),
            right_branch_m: None,
        }],
        ..TunnelSpec::default()
    };
    let err = spec.build().unwrap_err().to_string();
    assert!(err.contains("tunnel.segments[0].left_branch_m"), "{err}");
    let spec = TunnelSpec {
        ring_spacing_m: 1e-6,
        ..TunnelSpec::default()
    };
    let err = spec.build().unwrap_err().to_string();
    assert!(err.contains("tunnel.ring_spacing_m"), "{err}");
}

#[test]
fn tunnel_spec_reads_from_toml() {
    let text = r#"
        name = "paper_s"
        cross_section = { shape = "arched", width_m = 3.5, height_m = 3.0 }
        segments = [
            { kind = "straight", length_m = 10.0 },
            { kind = "s-curve", length_m = 30.0, offset_m = 5.0 },
            { kind = "junction", exit = "left", right_branch_m = 5.0 },
            { kind = "arc", radius_m = 8.0, turn_deg = -45.0 },
        ]
        blockages = [ { at_m = 20.0, gap_width_m = 1.5, gap_height_m = 1.5 } ]
        roughness = { amplitude_m = 0.1, seed = 4 }
    "#;
    let spec: TunnelSpec = toml::from_str(text).unwrap();
    assert_eq!(spec.segments.len(), 4);
    spec.build_world().unwrap();
    let bad = "cross_section = { shape = \"arched\", width_m = 3.5, height_m = 3.0, colour = 1 }";
    let err = toml::from_str::<TunnelSpec>(bad).unwrap_err().to_string();
    assert!(err.contains("colour"), "{err}");
}

#[test]
fn closed_tunnel_is_watertight_for_rays_from_inside() {
    // Everything capped: no ray from inside may escape, through edges, joints or chambers.
    let spec = TunnelSpec {
        cross_section: CrossSection::arched(4.0, 3.5),
        segments: vec![
            Segment::straight(8.0),
            Segment::cross(5.0),
            Segment::arc(6.0, 60.0),
            Segment::tee(JunctionExit::Right, 4.0),
            Segment::s_curve(15.0, 3.0),
            Segment::straight(6.0),
        ],
        end_capped: true,
        roughness: Roughness {
            amplitude_m: 0.2,
            seed: 9,
            ..Roughness::default()
        },
        blockages: vec![Blockage::with_gap(5.0, 1.0, 1.0)],
        ..TunnelSpec::default()
    };
    let world = spec.build_world().unwrap();
    let mut rng = subt_sim::SimRng::new(5, 0);
    let path = world.path_world_m().to_vec();
    let mut rays = 0;
    for p in &path[1..path.len() - 1] {
        // Axis-aligned rays (the worst case for edges) and random ones.
        let mut dirs = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        for _ in 0..40 {
            dirs.push([
                rng.standard_normal(),
                rng.standard_normal(),
                rng.standard_normal(),
            ]);
        }
        for d in dirs {
            rays += 1;
            assert!(
                world.cast_ray(*p, d, 1000.0).is_some(),
                "ray from {p:?} along {d:?} escaped"
            );
        }
    }
    assert!(rays > 1000);
}

#[test]
fn tunnel_can_start_anywhere_in_any_heading() {
    let spec = TunnelSpec {
        origin_world_m: [5.0, -3.0, 2.0],
        heading_deg: 90.0,
        ..TunnelSpec::straight(30.0, CrossSection::rectangular(4.0, 3.0))
    };
    let world = spec.build_world().unwrap();
    let start = world.start_pose().unwrap();
    assert!((start.position_world_m[0] - 5.0).abs() < 1e-9);
    assert!((start.position_world_m[1] - -1.0).abs() < 1e-9);
    assert!((start.position_world_m[2] - 3.5).abs() < 1e-9);
    assert!((start.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    let o = [5.0, 10.0, 3.0];
    assert!((hit(&world, o, [1.0, 0.0, 0.0]) - 2.0).abs() < TOL_M);
    assert!((hit(&world, o, [0.0, 0.0, -1.0]) - 1.0).abs() < TOL_M);
    assert!((hit(&world, o, [0.0, -1.0, 0.0]) - 13.0).abs() < TOL_M);
    let along = world.project_on_path([5.5, 10.0, 3.0]).unwrap();
    assert!((along.along_m - 13.0).abs() < 1e-9 && (along.off_path_m - 0.5).abs() < 1e-9);
}

#[test]
fn random_tunnels_build_and_leave_room_along_their_path() {
    use subt_sim::world::RandomTunnelSettings;
    let settings = RandomTunnelSettings::default();
    let mut junctions = 0;
    for seed in 0..40 {
        let spec = TunnelSpec::random(seed, &settings).unwrap();
        assert_eq!(
            spec,
            TunnelSpec::random(seed, &settings).unwrap(),
            "seed {seed} not deterministic"
        );
        junctions += spec
            .segments
            .iter()
            .filter(|s| matches!(s, Segment::Junction { .. }))
            .count();
        let world = spec.build_world().unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(world.path_length_m() >= settings.length_m, "seed {seed}");
        assert!(
            world.triangle_count() < 20_000,
            "seed {seed}: {}",
            world.triangle_count()
        );
        let cs = spec.cross_section;
        let expected = (0.5 * cs.width_m).min(0.5 * cs.height_m) - spec.roughness.amplitude_m - 0.05;
        for p in world.path_world_m().iter().skip(2) {
            let clearance = world.distance_to(*p);
            assert!(
                clearance > expected,
                "seed {seed}: clearance {clearance:.2} at {p:?}, expected > {expected:.2}"
            );
        }
        let start = world.start_pose().unwrap();
        assert!(!world.intersects_ball(start.position_world_m, 0.3));
        let d = world.true_axis_distances_m(start.position_world_m, start.yaw_rad, 15.0);
        assert!((d[1] - 2.0).abs() < 1e-3, "seed {seed}: behind {d:?}");
        if cs.shape == subt_sim::world::CrossSectionShape::Rectangular {
            let w = d[2] + d[3];
            assert!(
                w > cs.width_m - 2.0 * spec.roughness.amplitude_m - 1e-3,
                "seed {seed}: {d:?}"
            );
        }
    }
    assert!(junctions > 0, "no junction drawn in 40 seeds");
}

#[test]
fn random_tunnels_closed_at_both_ends_are_watertight() {
    use subt_sim::world::RandomTunnelSettings;
    let settings = RandomTunnelSettings {
        junction_probability: 0.3,
        ..RandomTunnelSettings::default()
    };
    let mut rng = subt_sim::SimRng::new(1, 1);
    for seed in 0..20 {
        let spec = TunnelSpec {
            end_capped: true,
            ..TunnelSpec::random(seed, &settings).unwrap()
        };
        let world = spec.build_world().unwrap();
        // Every path point but the first and the last (they lie on the end caps).
        let path = world.path_world_m();
        for p in &path[1..path.len() - 1] {
            for _ in 0..20 {
                let d = [
                    rng.standard_normal(),
                    rng.standard_normal(),
                    rng.standard_normal(),
                ];
                assert!(
                    world.cast_ray(*p, d, 1000.0).is_some(),
                    "seed {seed}: ray from {p:?} along {d:?} escaped"
                );
            }
        }
    }
}
