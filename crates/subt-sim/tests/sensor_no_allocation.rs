//! Sensor sampling and plant stepping allocate nothing after set-up (the counting allocator of `tests/support/`).

use subt_sim::world::{CrossSection, TunnelSpec};
use subt_sim::{AttitudeCommand, Plant, PlantSettings, SensorSuite, SensorSuiteSettings};

mod support;
use support::counting_alloc::{counted, counter_is_live};

#[test]
fn flying_and_sensing_does_not_allocate() {
    let spec = TunnelSpec::straight(60.0, CrossSection::arched(4.0, 3.5));
    let world = spec.build_world().unwrap();
    let start = world.start_pose().unwrap();
    let mut plant = Plant::new(PlantSettings::default(), &start, 1).unwrap();
    let mut settings = SensorSuiteSettings::default();
    settings.lidar.latency_s = 0.05;
    settings.lidar.dropout_probability = 0.02;
    settings.imu.latency_s = 0.01;
    let mut suite = SensorSuite::new(&settings, 1).unwrap();
    let cmd = AttitudeCommand {
        pitch_rad: 0.05,
        ..AttitudeCommand::hover(9.8)
    };
    let mut checksum = 0.0;
    let run = |steps: usize, checksum: &mut f64, plant: &mut Plant, suite: &mut SensorSuite, t0: usize| {
        for k in t0..t0 + steps {
            let t = k as f64 * 0.0025;
            plant.step(&cmd, 0.0025);
            let _ = plant.collides(&world);
            suite.update(t, plant, &world);
            while let Some(s) = suite.lidar.poll(t) {
                *checksum += s.scan.ranges[90].min(100.0);
            }
            while let Some(s) = suite.imu.poll(t) {
                *checksum += s.specific_force_body_mps2[2];
            }
            while let Some(s) = suite.range_down.poll(t) {
                *checksum += s.reading.range_m.min(100.0);
            }
            while let Some(s) = suite.flow.poll(t) {
                *checksum += s.v_body_mps[0];
            }
        }
    };
    run(100, &mut checksum, &mut plant, &mut suite, 0); // warm-up
    let ((), n) = counted(|| run(2000, &mut checksum, &mut plant, &mut suite, 100));
    assert!(checksum.is_finite());
    assert!(counter_is_live());
    assert_eq!(n, 0, "{n} allocations in 5 simulated seconds");
}
