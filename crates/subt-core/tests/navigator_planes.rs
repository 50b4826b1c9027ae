//! The navigator in `perception.mode = "planes"`: a wall ahead becomes a wall row and the
//! vehicle stops at `d_s` (the K-plane OCP through `solve_planes`); without scans the wall
//! planes are held for `unknown_hold_s`, dead-reckoned with the velocity, then dropped; the
//! floor row always sits at the estimate's altitude with `d_s_floor`; a step allocates nothing.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{counted, counter_is_live};
use subt_core::model::{euler_step, NX};
use subt_core::navigator::{Navigator, References, StepInput};
use subt_core::ocp::planes::FLOOR_NORMAL;
use subt_core::perception::{PerceptionMode, RangeReading};
use subt_core::testing::{box_scan, scan360};
use subt_core::Settings;

fn planes_settings() -> Settings {
    let mut settings = Settings::default();
    settings.perception.mode = PerceptionMode::Planes;
    // geometry, not timing: no wall-clock budget (a loaded CI machine would hit it)
    settings.solver = settings.solver.without_time_budget();
    settings
}

fn input<'a>(scan: Option<&'a subt_core::perception::LaserScan>, x: &[f64; NX]) -> StepInput<'a> {
    StepInput {
        ages: Default::default(),
        scan,
        cloud: None,
        range_up: Some(RangeReading {
            range_m: x[10],
            range_min_m: 0.1,
            range_max_m: 10.0,
        }),
        yaw_rate_rps: 0.0,
        estimate: Some([x[0], x[1], x[2], x[3], x[4], x[5]]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 1.0,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
    }
}

#[test]
fn flying_at_a_wall_stops_at_the_safety_distance_with_planes() {
    let settings = planes_settings();
    let mut nav = Navigator::new(&settings).unwrap();
    let m = settings.model.clone();
    let ts = settings.ocp.sample_time_s;
    // z, vx, vy, vz, phi, theta, dxp, dxm, dyp, dym, dzp
    let mut x = [1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 4.0, 10.0, 1.75, 1.75, 2.0];
    let mut scan = scan360();
    let mut closest = f64::INFINITY;
    for _ in 0..200 {
        box_scan([x[6], x[7], x[8], x[9]], &mut scan);
        let out = nav.step(&input(Some(&scan), &x), ts);
        assert_eq!(out.fallback, None);
        let rows = out.planes.as_slice();
        assert!(
            rows.len() >= 3,
            "walls, roof and floor expected, got {}",
            rows.len()
        );
        let floor = rows.last().unwrap();
        assert_eq!(floor.normal, FLOOR_NORMAL);
        assert_eq!(floor.distance_m, x[0]);
        assert_eq!(
            floor.safety_distance_m,
            settings.perception.floor_safety_distance_m
        );
        let c = out.command;
        x = euler_step(&m, ts, &x, &[c.roll_rad, c.pitch_rad, c.thrust_mps2]);
        closest = closest.min(x[6]);
    }
    assert!(closest > 0.9, "closest approach {closest:.3} m");
    assert!(x[6] < 1.3, "it should have come close, ended at {:.3} m", x[6]);
    assert!(x[1].abs() < 0.05, "it should have stopped, vx = {:.3}", x[1]);
}

#[test]
fn without_scans_the_walls_are_held_then_dropped() {
    let settings = planes_settings();
    let hold_s = settings.navigator.unknown_hold_s;
    let ts = settings.ocp.sample_time_s;
    let mut nav = Navigator::new(&settings).unwrap();
    let mut scan = scan360();
    // hovering, then moving forward at 0.5 m/s without scans
    let x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 10.0, 1.75, 1.75, 2.0];
    box_scan([x[6], x[7], x[8], x[9]], &mut scan);
    let out = nav.step(&input(Some(&scan), &x), ts);
    let ahead = |rows: &[subt_core::ocp::planes::PlaneRow]| {
        rows.iter().find(|r| r.normal[0] > 0.99).map(|r| r.distance_m)
    };
    let d0 = ahead(out.planes.as_slice()).expect("a plane ahead");
    let walls0 = out.planes.len() - 2;
    assert!(walls0 >= 3, "{walls0} walls in a box");
    let moving = [1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 4.0, 10.0, 1.75, 1.75, 2.0];
    // one step short of the hold (the age is a sum of `Ts`, not exact)
    let held_steps = (hold_s / ts).floor() as usize - 1;
    assert!(held_steps >= 2, "hold {hold_s} s, Ts {ts} s");
    let mut last = d0;
    for k in 1..=held_steps {
        let out = nav.step(&input(None, &moving), ts);
        let d = ahead(out.planes.as_slice()).expect("held plane ahead");
        assert!((d - (d0 - 0.5 * ts * k as f64)).abs() < 1e-9, "step {k}: {d} m");
        assert!(d < last);
        last = d;
    }
    // past the hold: only the roof and the floor are left
    let mut out = nav.step(&input(None, &moving), ts);
    for _ in 0..2 {
        out = nav.step(&input(None, &moving), ts);
    }
    assert_eq!(out.planes.len(), 2, "{:?}", out.planes.as_slice());
    assert!(out.command.thrust_mps2.is_finite());
}

#[test]
fn a_planes_step_allocates_nothing() {
    let settings = planes_settings();
    let mut nav = Navigator::new(&settings).unwrap();
    let ts = settings.ocp.sample_time_s;
    let x = [1.0, 0.5, 0.1, 0.0, 0.02, -0.03, 2.5, 10.0, 1.5, 2.0, 2.0];
    let mut scan = scan360();
    box_scan([x[6], x[7], x[8], x[9]], &mut scan);
    for _ in 0..5 {
        nav.step(&input(Some(&scan), &x), ts);
    }
    let (_, n) = counted(|| {
        for k in 0..50 {
            let s = if k % 3 == 0 { None } else { Some(&scan) };
            let out = nav.step(&input(s, &x), ts);
            assert!(out.command.roll_rad.is_finite());
        }
    });
    assert!(counter_is_live());
    assert_eq!(n, 0, "{n} allocations in 50 planes-mode steps");
}
