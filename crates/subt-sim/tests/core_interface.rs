//! The simulated sensors feed subt-core's perception directly: in a known tunnel the five
//! obstacle distances come out as the geometry says.

use subt_core::perception::{obstacle_distances, PerceptionSettings};
use subt_sim::world::{CrossSection, TunnelSpec};
use subt_sim::{Plant, PlantSettings, SensorSuite, SensorSuiteSettings, StartPose};

#[test]
fn simulated_scan_and_upward_range_give_the_five_distances() {
    let world = TunnelSpec::straight(60.0, CrossSection::rectangular(4.0, 3.0))
        .build_world()
        .unwrap();
    let start = StartPose {
        position_world_m: [10.0, 0.5, 1.2],
        yaw_rad: 0.0,
    };
    let plant = Plant::new(PlantSettings::default(), &start, 1).unwrap();
    let mut suite = SensorSuite::new(&SensorSuiteSettings::ideal(), 1).unwrap();
    suite.update(0.0, &plant, &world);
    let up = suite.range_up.poll(0.0).unwrap().reading;
    let scan = &suite.lidar.poll(0.0).unwrap().scan;
    let d = obstacle_distances(scan, Some(&up), &PerceptionSettings::default()).unwrap();
    let expected = [15.0, 10.0, 1.5, 2.5, 1.8]; // x+ (no return: range max), x-, y+, y-, z+
    for (axis, (got, want)) in d.distances_m.iter().zip(expected).enumerate() {
        let got = got.unwrap_or_else(|| panic!("axis {axis}: no distance"));
        assert!((got - want).abs() < 1e-6, "axis {axis}: {got} vs {want}");
    }
}
