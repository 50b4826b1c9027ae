//! Benchmark of `planes_from_scan` (the tangent-plane polygon, target <= 50 us per 360-beam
//! scan): each call timed alone, the median of 7 calls per scan, then median, p99 and max over
//! 500 scans per kind of scan.
//! `cargo run --release -p subt-core --example bench_planes`
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

use subt_core::perception::{planes_from_scan, LaserScan, Levelling, PerceptionSettings, PlaneSet};
use subt_core::rng::SimRng;
use subt_core::stats::quantile;

/// A full-turn scan of `n` beams of a rough tunnel: an ellipse 2.4 x 1.6 m round the vehicle
/// with a 1 m corner bump, range noise 2 cm, 2 % dropouts, 1 % NaN.
fn tunnel_scan(n: usize, rng: &mut SimRng) -> LaserScan {
    let inc = 2.0 * PI / n as f64;
    let ranges = (0..n)
        .map(|i| {
            let a = -PI + i as f64 * inc;
            let (c, s) = (a.cos(), a.sin());
            let ellipse = 1.0 / ((c / 2.4).powi(2) + (s / 1.6).powi(2)).sqrt();
            let bump = 1.0 - 0.5 * (-(a - 0.8).powi(2) / 0.02).exp();
            if rng.chance(0.02) {
                f64::INFINITY
            } else if rng.chance(0.01) {
                f64::NAN
            } else {
                ellipse * bump + rng.normal(0.02)
            }
        })
        .collect();
    LaserScan {
        angle_min_rad: -PI,
        angle_increment_rad: inc,
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges,
    }
}

/// Uniformly random ranges (clutter everywhere: every plane used, points left to tighten).
fn clutter_scan(n: usize, rng: &mut SimRng) -> LaserScan {
    LaserScan {
        ranges: (0..n).map(|_| 0.2 + 10.0 * rng.uniform()).collect(),
        ..tunnel_scan(n, rng)
    }
}

/// A round room of radius 2 m about the vehicle, range noise 1 cm: every return about equally
/// near, so the planes run out and the sector polygon is built as well.
fn round_scan(n: usize, rng: &mut SimRng) -> LaserScan {
    LaserScan {
        ranges: (0..n).map(|_| 2.0 + rng.normal(0.01)).collect(),
        ..tunnel_scan(n, rng)
    }
}

fn bench(name: &str, scans: &[LaserScan], s: &PerceptionSettings) {
    let mut set = PlaneSet::new();
    let tilt = Levelling {
        roll_rad: 0.05,
        pitch_rad: -0.08,
    };
    // Per scan, the median of 7 timed calls (as `subt bench` does per instance: a call
    // preempted on a shared machine does not count), then quantiles over the scans.
    let mut times_us = Vec::with_capacity(scans.len());
    let mut walls = 0;
    for sc in scans {
        let mut repeats = [0.0; 7];
        for t in &mut repeats {
            let t0 = Instant::now();
            let r = planes_from_scan(black_box(sc), s, tilt, &mut set).unwrap();
            *t = t0.elapsed().as_secs_f64() * 1e6;
            walls += r.walls;
            black_box(&set);
        }
        times_us.push(quantile(&repeats, 0.5));
    }
    let calls = 7 * times_us.len();
    println!(
        "{name:<28} n={:<5} scans={:<5} median {:6.2} us  p99 {:6.2} us  max {:6.2} us  planes/scan {:.1}",
        scans[0].len(),
        times_us.len(),
        quantile(&times_us, 0.5),
        quantile(&times_us, 0.99),
        quantile(&times_us, 1.0),
        walls as f64 / calls as f64
    );
}

fn main() {
    let s = PerceptionSettings::default();
    let mut rng = SimRng::new(2020, 9);
    for n in [360, 1081, 1440] {
        let scans: Vec<LaserScan> = (0..500).map(|_| tunnel_scan(n, &mut rng)).collect();
        bench("tunnel (ellipse + bump)", &scans, &s);
        let scans: Vec<LaserScan> = (0..500).map(|_| clutter_scan(n, &mut rng)).collect();
        bench("clutter (uniform random)", &scans, &s);
        let scans: Vec<LaserScan> = (0..500).map(|_| round_scan(n, &mut rng)).collect();
        bench("round room (r 2 m)", &scans, &s);
    }
}
