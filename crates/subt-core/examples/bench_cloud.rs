//! Benchmark of the point-cloud reduction (target <= 1 ms per 32 x 1024 cloud): `cloud_to_scan`
//! alone and `planes_from_cloud` (reduction + wall planes + roof and floor), each call timed
//! alone, the median of 7 calls per cloud, then median and p99 over 100 clouds, for OS0-32-like (32 x 1024, +-45 deg) and VLP-16-like (16 x 1800,
//! +-15 deg) clouds of a tunnel (a cylinder 1.3 m in radius with a flat floor), and the OS0-32
//! clouds shuffled (an unorganized cloud: the binning's worst case).
//! `cargo run --release -p subt-core --example bench_cloud`
use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Instant;

use subt_core::perception::{
    cloud_to_scan, planes_from_cloud, CloudScan, Levelling, PerceptionSettings, PlaneSet, PointCloud,
};
use subt_core::rng::SimRng;
use subt_core::stats::quantile;

/// Range from the origin along a levelled unit direction to a tunnel along x: the cylinder
/// `y^2 + (z - zc)^2 = R^2` cut by the floor `z = -floor`, and an end wall 12 m ahead.
fn tunnel_range(d: [f64; 3], zc: f64, radius: f64, floor: f64) -> f64 {
    let (a, b, c) = (
        d[1] * d[1] + d[2] * d[2],
        -2.0 * zc * d[2],
        zc * zc - radius * radius,
    );
    let cyl = if a > 1e-12 {
        (-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a)
    } else {
        f64::INFINITY
    };
    let fl = if d[2] < -1e-12 {
        floor / -d[2]
    } else {
        f64::INFINITY
    };
    let end = if d[0] > 1e-12 { 12.0 / d[0] } else { f64::INFINITY };
    cyl.min(fl).min(end)
}

fn cloud(rings: usize, cols: usize, fov_deg: f64, rng: &mut SimRng) -> Vec<[f32; 3]> {
    let tilt = Levelling {
        roll_rad: rng.normal(0.05),
        pitch_rad: rng.normal(0.05),
    };
    let zc = rng.normal(0.1);
    let mut pts = Vec::with_capacity(rings * cols);
    for ring in 0..rings {
        let el = (-fov_deg / 2.0 + fov_deg * ring as f64 / (rings - 1) as f64).to_radians();
        for col in 0..cols {
            let az = col as f64 * TAU / cols as f64;
            let body = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
            let r = tunnel_range(tilt.level(body), zc, 1.3, 0.9) + rng.normal(0.01);
            if rng.chance(0.02) || r > 50.0 {
                pts.push([f32::NAN; 3]);
            } else {
                pts.push([(r * body[0]) as f32, (r * body[1]) as f32, (r * body[2]) as f32]);
            }
        }
    }
    pts
}

fn bench(name: &str, clouds: &[Vec<[f32; 3]>], s: &PerceptionSettings) {
    let mut red = CloudScan::new(s);
    let mut set = PlaneSet::new();
    let tilt = Levelling {
        roll_rad: 0.03,
        pitch_rad: -0.02,
    };
    let (mut reduce_us, mut planes_us) = (Vec::new(), Vec::new());
    let mut walls = 0;
    // Per cloud, the median of 7 timed calls (a call preempted on a shared machine does not
    // count), then quantiles over the clouds.
    for pts in clouds {
        let c = PointCloud {
            points_m: black_box(pts),
            sensor_offset_m: [0.0, 0.0, 0.05],
            range_max_m: 50.0,
        };
        let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
        for k in 0..7 {
            let t0 = Instant::now();
            cloud_to_scan(&c, s, tilt, &mut red).unwrap();
            a[k] = t0.elapsed().as_secs_f64() * 1e6;
            let t0 = Instant::now();
            let r = planes_from_cloud(&c, s, tilt, &mut red, &mut set).unwrap();
            b[k] = t0.elapsed().as_secs_f64() * 1e6;
            walls += r.walls.walls;
        }
        reduce_us.push(quantile(&a, 0.5));
        planes_us.push(quantile(&b, 0.5));
    }
    let q = |v: &[f64], p| quantile(v, p);
    println!(
        "{name:<22} points={:<6} cloud_to_scan median {:7.1} us p99 {:7.1} us | planes_from_cloud median {:7.1} us p99 {:7.1} us | walls/cloud {:.1}",
        clouds[0].len(),
        q(&reduce_us, 0.5),
        q(&reduce_us, 0.99),
        q(&planes_us, 0.5),
        q(&planes_us, 0.99),
        walls as f64 / (7 * planes_us.len()) as f64,
    );
}

fn main() {
    let s = PerceptionSettings::default();
    let mut rng = SimRng::new(2020, 32);
    let os0: Vec<Vec<[f32; 3]>> = (0..100).map(|_| cloud(32, 1024, 90.0, &mut rng)).collect();
    bench("OS0-32 (32 x 1024)", &os0, &s);
    // the same clouds unorganized (points shuffled): no ring order for the previous-bin test,
    // every band point takes the polynomial atan2
    let shuffled: Vec<Vec<[f32; 3]>> = os0
        .iter()
        .map(|c| {
            let mut c = c.clone();
            for i in (1..c.len()).rev() {
                c.swap(i, (rng.uniform() * (i + 1) as f64) as usize % (i + 1));
            }
            c
        })
        .collect();
    bench("OS0-32 shuffled", &shuffled, &s);
    let vlp: Vec<Vec<[f32; 3]>> = (0..100).map(|_| cloud(16, 1800, 30.0, &mut rng)).collect();
    bench("VLP-16 (16 x 1800)", &vlp, &s);
}
