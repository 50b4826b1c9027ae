//! The plant: hover, the signs of pitch, roll and yaw rate (REP-103), model mismatch, limits.

use subt_sim::plant::{AttitudeResponse, Integrator};
use subt_sim::world::{CrossSection, TunnelSpec};
use subt_sim::{AttitudeCommand, Plant, PlantSettings, StartPose};

const G: f64 = 9.8;

fn start(yaw_rad: f64) -> StartPose {
    StartPose {
        position_world_m: [0.0, 0.0, 1.0],
        yaw_rad,
    }
}

fn fly(plant: &mut Plant, cmd: AttitudeCommand, seconds: f64) {
    let steps = (seconds / 0.05).round() as usize;
    for _ in 0..steps {
        plant.step(&cmd, 0.05);
    }
}

#[test]
fn hover_thrust_hovers() {
    let mut plant = Plant::new(PlantSettings::default(), &start(0.3), 1).unwrap();
    fly(&mut plant, AttitudeCommand::hover(G), 10.0);
    let s = plant.state();
    for k in 0..3 {
        assert!(
            (s.position_world_m[k] - [0.0, 0.0, 1.0][k]).abs() < 1e-9,
            "{:?}",
            s.position_world_m
        );
    }
    assert!((plant.time_s() - 10.0).abs() < 1e-9);
    // The accelerometer reads +g up in the body frame at hover.
    let f = plant.specific_force_body_mps2();
    assert!(
        f[0].abs() < 1e-9 && f[1].abs() < 1e-9 && (f[2] - G).abs() < 1e-9,
        "{f:?}"
    );
}

#[test]
fn pitch_forward_accelerates_along_body_x() {
    for yaw in [0.0, std::f64::consts::FRAC_PI_2, 2.5] {
        let mut plant = Plant::new(PlantSettings::default(), &start(yaw), 1).unwrap();
        // Level thrust compensation so altitude holds roughly: T = g / cos(theta).
        let pitch = 0.1;
        let cmd = AttitudeCommand {
            pitch_rad: pitch,
            thrust_mps2: G / pitch.cos(),
            ..Default::default()
        };
        fly(&mut plant, cmd, 3.0);
        let v_body = plant.state().v_body_mps();
        assert!(v_body[0] > 0.5, "yaw {yaw}: v_body {v_body:?}");
        assert!(v_body[1].abs() < 1e-6, "yaw {yaw}: v_body {v_body:?}");
        let p = plant.state().position_world_m;
        let along = p[0] * yaw.cos() + p[1] * yaw.sin();
        assert!(along > 0.5, "yaw {yaw}: position {p:?}");
        assert!(plant.state().pitch_rad > 0.09);
    }
}

#[test]
fn positive_roll_moves_toward_minus_y() {
    let mut plant = Plant::new(PlantSettings::default(), &start(0.0), 1).unwrap();
    let cmd = AttitudeCommand {
        roll_rad: 0.1,
        thrust_mps2: G / 0.1f64.cos(),
        ..Default::default()
    };
    fly(&mut plant, cmd, 3.0);
    assert!(plant.state().v_body_mps()[1] < -0.5);
    assert!(plant.state().position_world_m[1] < -0.5);
}

#[test]
fn positive_yaw_rate_turns_left() {
    let mut plant = Plant::new(PlantSettings::default(), &start(0.0), 1).unwrap();
    let cmd = AttitudeCommand {
        yaw_rate_rps: 0.5,
        ..AttitudeCommand::hover(G)
    };
    fly(&mut plant, cmd, 2.0);
    // First-order lag of 0.1 s: yaw = 0.5 (t - tau (1 - e^(-t/tau))).
    let expected = 0.5 * (2.0 - 0.1 * (1.0 - (-20.0f64).exp()));
    let yaw = plant.state().yaw_rad;
    assert!((yaw - expected).abs() < 1e-6, "yaw {yaw} expected {expected}");
    assert!(plant.state().angular_velocity_body_rps()[2] > 0.49);
    // Pitching forward now moves toward +y (the nose points left of +x).
    let cmd = AttitudeCommand {
        pitch_rad: 0.1,
        thrust_mps2: G / 0.1f64.cos(),
        ..Default::default()
    };
    let before = plant.state().position_world_m;
    fly(&mut plant, cmd, 2.0);
    let after = plant.state().position_world_m;
    assert!(after[1] - before[1] > 0.2, "{before:?} -> {after:?}");
}

#[test]
fn thrust_mismatch_drifts_down_as_predicted() {
    // A 10 % weaker vehicle commanded with the nominal hover thrust sinks with the linear
    // vertical drag: vz(t) = -(0.1 g / Az)(1 - e^(-Az t)).
    let settings = PlantSettings {
        thrust_mismatch: 0.9,
        drag_quadratic_per_m: [0.0; 3],
        ..PlantSettings::default()
    };
    let az = settings.drag_linear_per_s[2];
    let mut plant = Plant::new(settings, &start(0.0), 1).unwrap();
    fly(&mut plant, AttitudeCommand::hover(G), 2.0);
    let t: f64 = 2.0;
    let a = 0.1 * G;
    let vz = -(a / az) * (1.0 - (-az * t).exp());
    let dz = -(a / az) * (t - (1.0 - (-az * t).exp()) / az);
    let s = plant.state();
    assert!(
        (s.velocity_world_mps[2] - vz).abs() < 1e-6,
        "vz {} vs {vz}",
        s.velocity_world_mps[2]
    );
    assert!(
        (s.position_world_m[2] - 1.0 - dz).abs() < 1e-6,
        "dz {}",
        s.position_world_m[2] - 1.0
    );
    // And a stronger one climbs.
    let mut plant = Plant::new(
        PlantSettings {
            thrust_mismatch: 1.1,
            ..PlantSettings::default()
        },
        &start(0.0),
        1,
    )
    .unwrap();
    fly(&mut plant, AttitudeCommand::hover(G), 2.0);
    assert!(plant.state().position_world_m[2] > 1.5);
}

#[test]
fn attitude_follows_first_and_second_order_responses_within_limits() {
    let mut plant = Plant::new(PlantSettings::default(), &start(0.0), 1).unwrap();
    let cmd = AttitudeCommand {
        roll_rad: 0.2,
        ..AttitudeCommand::hover(G)
    };
    fly(&mut plant, cmd, 0.5);
    // tau = 0.5 s: 63 % after one time constant.
    let expected = 0.2 * (1.0 - (-1.0f64).exp());
    assert!(
        (plant.state().roll_rad - expected).abs() < 1e-4,
        "{}",
        plant.state().roll_rad
    );

    let mut settings = PlantSettings::default();
    settings.attitude.response = AttitudeResponse::SecondOrder;
    settings.attitude.max_tilt_deg = 20.0;
    let mut plant = Plant::new(settings, &start(0.0), 1).unwrap();
    let cmd = AttitudeCommand {
        pitch_rad: 1.0, // beyond the limit
        ..AttitudeCommand::hover(G)
    };
    let mut peak: f64 = 0.0;
    for _ in 0..100 {
        plant.step(&cmd, 0.02);
        peak = peak.max(plant.state().pitch_rad);
    }
    assert!(peak <= 20f64.to_radians() + 1e-12, "peak {peak}");
    assert!((plant.state().pitch_rad - 20f64.to_radians()).abs() < 1e-3);
}

#[test]
fn integrators_agree() {
    let run = |integrator| {
        let settings = PlantSettings {
            integrator,
            integration_rate_hz: 1000.0,
            ..PlantSettings::default()
        };
        let mut plant = Plant::new(settings, &start(0.0), 1).unwrap();
        let cmd = AttitudeCommand {
            roll_rad: -0.1,
            pitch_rad: 0.2,
            yaw_rate_rps: 0.3,
            thrust_mps2: 10.5,
        };
        fly(&mut plant, cmd, 3.0);
        plant.state().position_world_m
    };
    let a = run(Integrator::Rk4);
    let b = run(Integrator::SemiImplicitEuler);
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < 0.02, "{a:?} vs {b:?}");
    }
}

#[test]
fn gusts_are_seeded_and_move_the_vehicle() {
    let mut settings = PlantSettings::default();
    settings.wind.gust_std_mps = 1.0;
    let run = |seed| {
        let mut plant = Plant::new(settings.clone(), &start(0.0), seed).unwrap();
        fly(&mut plant, AttitudeCommand::hover(G), 5.0);
        plant.state().position_world_m
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
    let p = run(3);
    assert!(p[0].abs() + p[1].abs() > 1e-3, "{p:?}");
}

#[test]
fn non_finite_command_keeps_the_previous_one() {
    let mut plant = Plant::new(PlantSettings::default(), &start(0.0), 1).unwrap();
    plant.step(&AttitudeCommand::hover(G), 0.05);
    let bad = AttitudeCommand {
        thrust_mps2: f64::NAN,
        ..Default::default()
    };
    fly(&mut plant, bad, 1.0);
    assert_eq!(plant.rejected_commands(), 20);
    assert!((plant.state().position_world_m[2] - 1.0).abs() < 1e-9);
    assert!(plant.state().position_world_m.iter().all(|v| v.is_finite()));
    plant.step(&AttitudeCommand::hover(G), f64::NAN); // ignored
}

#[test]
fn ground_contact_holds_the_vehicle_until_it_lifts_off() {
    let mut plant = Plant::new(
        PlantSettings::default(),
        &StartPose {
            position_world_m: [10.0, 0.0, 0.5],
            yaw_rad: 0.0,
        },
        1,
    )
    .unwrap();
    let world = TunnelSpec::straight(20.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap();
    plant.set_ground_height(world.floor_height_below_m(plant.state().position_world_m, 5.0));
    fly(&mut plant, AttitudeCommand::default(), 1.0);
    assert!(plant.on_ground());
    // Resting on its landing gear: the body sphere does not touch the floor.
    assert!((plant.state().position_world_m[2] - 0.35).abs() < 1e-12);
    assert!(!plant.collides(&world));
    let f = plant.specific_force_body_mps2();
    assert!((f[2] - G).abs() < 1e-9, "resting accelerometer {f:?}");
    fly(&mut plant, AttitudeCommand::hover(1.2 * G), 1.0);
    assert!(!plant.on_ground());
    assert!(plant.state().position_world_m[2] > 0.5);
}

#[test]
fn body_sphere_collides_with_the_wall() {
    let world = TunnelSpec::straight(20.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap();
    let at = |y: f64| {
        Plant::new(
            PlantSettings::default(),
            &StartPose {
                position_world_m: [10.0, y, 1.5],
                yaw_rad: 0.0,
            },
            1,
        )
        .unwrap()
    };
    assert!(!at(0.0).collides(&world));
    assert!(!at(1.65).collides(&world));
    assert!(at(1.75).collides(&world));
}

#[test]
fn simulator_types_can_go_to_worker_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<subt_sim::World>();
    send_sync::<Plant>();
    send_sync::<subt_sim::SensorSuite>();
}

#[test]
fn plant_settings_read_from_toml() {
    let text = "thrust_mismatch = 0.92\n[attitude]\nresponse = \"second-order\"\nmax_tilt_deg = 25.0\n[wind]\ngust_std_mps = 0.5\n";
    let s: PlantSettings = toml::from_str(text).unwrap();
    assert_eq!(s.thrust_mismatch, 0.92);
    assert_eq!(s.attitude.response, AttitudeResponse::SecondOrder);
    s.validate().unwrap();
    let err = toml::from_str::<PlantSettings>("[attitude]\ntau = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("tau"), "{err}");
}
