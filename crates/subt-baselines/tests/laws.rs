//! The baselines' laws on hand-made scans: PX4's clamp stops short of a wall ahead, the
//! potential field pushes away from a near return, and both give finite commands inside the
//! tilt box for any scan (random, NaN, empty).

use std::f64::consts::{PI, TAU};

use subt_baselines::{
    max_speed_from_distance, BaselineNavigator, BaselineSettings, ControllerKind, ObstacleBins,
    PotentialField, VelocityClamp, VelocityClampSettings,
};
use subt_core::navigator::{References, StepInput};
use subt_core::perception::{LaserScan, PerceptionSettings};
use subt_core::rng::SimRng;
use subt_core::Settings;

/// A full-turn scan, 360 beams, beam `i` at `-180 + i` deg.
fn scan(mut range_at: impl FnMut(f64) -> f64) -> LaserScan {
    let n = 360;
    LaserScan {
        angle_min_rad: -PI,
        angle_increment_rad: TAU / n as f64,
        range_min_m: 0.1,
        range_max_m: 15.0,
        ranges: (0..n)
            .map(|i| range_at(-PI + i as f64 * TAU / n as f64))
            .collect(),
    }
}

/// A flat wall `d` ahead (perpendicular to body x), open elsewhere (no return).
fn wall_ahead(d: f64) -> LaserScan {
    scan(|a| {
        if a.cos() > 0.05 {
            (d / a.cos()).min(20.0)
        } else {
            20.0
        }
    })
}

#[test]
fn a_wall_ahead_inside_cp_dist_clamps_the_forward_speed_to_zero() {
    let settings = VelocityClampSettings::default();
    let clamp = VelocityClamp::new(&settings);
    let bins = ObstacleBins::from_scan(
        &wall_ahead(0.8 * settings.cp_dist_m),
        &PerceptionSettings::default(),
    );
    let out = clamp.constrain([0.5, 0.0], [0.3, 0.0], &bins, 0.0);
    assert!(out[0].abs() < 1e-12, "forward speed {} inside CP_DIST", out[0]);
}

#[test]
fn a_wall_ahead_outside_cp_dist_limits_the_speed_to_the_px4_formula() {
    let s = VelocityClampSettings::default();
    let clamp = VelocityClamp::new(&s);
    let d = 2.0;
    let bins = ObstacleBins::from_scan(&wall_ahead(d), &PerceptionSettings::default());
    let v = [0.4, 0.0];
    let out = clamp.constrain([3.0, 0.0], v, &bins, 0.0);
    // The bin straight ahead alone: stop distance d - CP_DIST - v CP_DELAY.
    let stop = d - s.cp_dist_m - v[0] * s.cp_delay_s;
    let limit = (s.xy_p_per_s * stop).min(max_speed_from_distance(
        s.jerk_max_mps3,
        s.acc_hor_mps2,
        stop,
        0.0,
    ));
    let speed = out[0].hypot(out[1]);
    assert!(
        speed > 0.0 && speed <= limit + 1e-12,
        "{speed} vs PX4 limit {limit}"
    );
    // Far from everything: the setpoint passes unchanged.
    let far = ObstacleBins::from_scan(&wall_ahead(14.0), &PerceptionSettings::default());
    let out = clamp.constrain([0.5, 0.0], [0.0, 0.0], &far, 0.0);
    assert!((out[0] - 0.5).abs() < 1e-12 && out[1].abs() < 1e-12, "{out:?}");
}

#[test]
fn no_data_stops_the_clamp() {
    let clamp = VelocityClamp::new(&VelocityClampSettings::default());
    let out = clamp.constrain([0.5, 0.0], [0.0, 0.0], &ObstacleBins::empty(), 0.0);
    assert_eq!(out, [0.0, 0.0]);
}

#[test]
fn the_guidance_turns_the_setpoint_toward_the_freer_side() {
    let clamp = VelocityClamp::new(&VelocityClampSettings {
        cp_guide_ang_deg: 30.0, // PX4's default
        ..VelocityClampSettings::default()
    });
    // Close on the right (negative angles), open on the left.
    let s = scan(|a| if a < 0.0 { 1.5 } else { 10.0 });
    let bins = ObstacleBins::from_scan(&s, &PerceptionSettings::default());
    let out = clamp.constrain([0.5, 0.0], [0.0, 0.0], &bins, 0.0);
    assert!(out[1] > 0.0, "setpoint {out:?} should turn left");
}

#[test]
fn the_field_pushes_away_from_a_near_return() {
    let field = PotentialField::new(&BaselineSettings::default().potential_field);
    let p = PerceptionSettings::default();
    // A wall 0.8 m to the left (+y): the repulsion points right.
    let left = scan(|a| {
        if a.sin() > 0.05 {
            (0.8 / a.sin()).min(20.0)
        } else {
            20.0
        }
    });
    let rep = field.repulsion(&left, &p);
    assert!(rep[1] < 0.0 && rep[0].abs() < 1e-9 + rep[1].abs(), "{rep:?}");
    // Closer is stronger.
    let closer = scan(|a| {
        if a.sin() > 0.05 {
            (0.5 / a.sin()).min(20.0)
        } else {
            20.0
        }
    });
    assert!(field.repulsion(&closer, &p)[1] < rep[1]);
    // A wall ahead cancels part of the attraction.
    let ahead = field.desired([0.5, 0.0], Some(&wall_ahead(0.7)), &p);
    assert!(ahead[0] < 0.5, "{ahead:?}");
    // Nothing within the influence distance: the attraction alone.
    assert_eq!(field.desired([0.5, 0.0], Some(&wall_ahead(14.0)), &p), [0.5, 0.0]);
}

#[test]
fn both_baselines_give_finite_commands_inside_the_box_for_any_scan() {
    let settings = Settings::default();
    let ocp = &settings.ocp;
    let mut rng = SimRng::new(7, 0);
    for kind in [ControllerKind::VelocityClamp, ControllerKind::PotentialField] {
        let mut nav = BaselineNavigator::new(kind, &settings, &BaselineSettings::default()).unwrap();
        for k in 0..400 {
            let s = scan(|_| match rng.next_u32() % 6 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => 0.0,
                3 => -1.0,
                _ => rng.uniform() * 3.0,
            });
            let estimate = (k % 7 == 3).then_some([f64::NAN, 0.1, 0.0, 0.0, 0.0, 0.0]);
            let input = StepInput {
                ages: Default::default(),
                scan: (k % 3 != 0).then_some(&s),
                cloud: None,
                range_up: None,
                yaw_rate_rps: if k % 11 == 5 { f64::NAN } else { 0.1 },
                estimate,
                references: References {
                    altitude_m: 1.0,
                    vx_mps: 0.5,
                    vy_mps: 0.0,
                    direction_hint_rad: None,
                },
            };
            let out = nav.step(&input, 0.05);
            let c = out.command;
            assert!(
                c.roll_rad.is_finite()
                    && c.pitch_rad.is_finite()
                    && c.thrust_mps2.is_finite()
                    && c.yaw_rate_rps.is_finite(),
                "{kind}: {c:?}"
            );
            assert!(
                (ocp.roll_min_rad..=ocp.roll_max_rad).contains(&c.roll_rad),
                "{kind}: {c:?}"
            );
            assert!(
                (ocp.pitch_min_rad..=ocp.pitch_max_rad).contains(&c.pitch_rad),
                "{kind}: {c:?}"
            );
            assert!(
                (ocp.thrust_min_mps2..=ocp.thrust_max_mps2).contains(&c.thrust_mps2),
                "{kind}: {c:?}"
            );
        }
    }
    assert!(BaselineNavigator::new(ControllerKind::Nmpc, &settings, &BaselineSettings::default()).is_err());
}
