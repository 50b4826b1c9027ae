//! `subt replay`: perception and heading correction over a recorded scan log.
//!
//! Reads a CARMEN log (`--carmen`), a CSV scan log (`--csv`, the format of
//! `subt_logs::csv_scans`) or a rosbag2 MCAP (`--mcap`, `replay_mcap.rs`), runs
//! [`obstacle_distances`] and the heading correction ([`free_direction`], [`HeadingFilter`]) on every scan with the effective settings, and
//! writes one CSV row per scan to `--output`:
//!
//! | column | meaning |
//! | --- | --- |
//! | `index` | scan number in message order, from 0 |
//! | `line` | line of the log the scan came from |
//! | `t_s` | the log's time stamp \[s\] (empty when it has none: CARMEN) |
//! | `x_m`, `y_m`, `yaw_rad` | the logged pose (empty when none) |
//! | `d_x_plus_m`, `d_x_minus_m`, `d_y_plus_m`, `d_y_minus_m`, `d_z_plus_m` | obstacle distances \[m\]; empty = unknown (no usable beam, sector not covered, no upward sensor) |
//! | `psi_rad` | free direction `psi_k` (empty when no usable beam) |
//! | `h_rad` | filtered heading relative to the free direction |
//! | `yaw_rate_ref_rps` | yaw-rate command (counter-clockwise positive) |
//! | `saturated` | 1 when the command hit `heading.yaw_rate_max_rps` |
//! | `yaw_increment_rad` | the yaw increment fed to the filter |
//! | `gyro_source` | `rate` (logged gyro x dt), `pose` (yaw change of the logged poses), `none` (first scan, or nothing logged: increment 0), `rejected` (non-finite: prediction held) |
//! | `valid_beams`, `skipped_beams` | beams of the five sectors that were usable / skipped (invalid or dropout) |
//!
//! The output is written to a temporary file next to it and renamed into place, so it is
//! never half-written. A summary goes to stderr.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use subt_core::heading::{free_direction, HeadingFilter};
use subt_core::model::{N_OBSTACLES, OBSTACLE_NAMES};
use subt_core::perception::{obstacle_distances, wrap_angle_rad};
use subt_core::Settings;
use subt_logs::{read_carmen, read_csv_scans, CarmenOptions, LoggedScan, RangeMaxSource};

use crate::atomic_write::write_atomically;

/// Arguments of `subt replay`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["carmen", "csv", "mcap"])))]
pub struct ReplayArgs {
    /// CARMEN log to replay (its FLASER lines).
    #[arg(long, value_name = "FILE")]
    pub carmen: Option<PathBuf>,
    /// CSV scan log to replay (subt's format, see the subt-logs docs).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Where to write the per-scan results (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub output: PathBuf,
    /// CARMEN only: no-return threshold = the scans' range_max \[m\] (default: found per
    /// file, the no-return sentinel or 50 m).
    #[arg(long, value_name = "M", requires = "carmen")]
    pub range_max_m: Option<f64>,
    /// `--mcap` and its topics (`replay_mcap.rs`).
    #[command(flatten)]
    pub bag: crate::replay_mcap::McapArgs,
}

/// Header of the output CSV.
pub const OUTPUT_HEADER: &str = "index,line,t_s,x_m,y_m,yaw_rad,d_x_plus_m,d_x_minus_m,d_y_plus_m,d_y_minus_m,d_z_plus_m,psi_rad,h_rad,yaw_rate_ref_rps,saturated,yaw_increment_rad,gyro_source,valid_beams,skipped_beams";

/// Where the filter's yaw increment came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum GyroSource {
    Rate,
    Pose,
    None,
    Rejected,
}

impl GyroSource {
    fn as_str(self) -> &'static str {
        match self {
            GyroSource::Rate => "rate",
            GyroSource::Pose => "pose",
            GyroSource::None => "none",
            GyroSource::Rejected => "rejected",
        }
    }
}

/// One scan's results.
#[derive(Debug, Clone)]
struct ReplayRow {
    distances_m: [Option<f64>; N_OBSTACLES],
    psi_rad: Option<f64>,
    heading_rad: f64,
    yaw_rate_ref_rps: f64,
    saturated: bool,
    yaw_increment_rad: f64,
    gyro_source: GyroSource,
    valid_beams: usize,
    skipped_beams: usize,
}

/// The yaw increment since the previous scan: the logged gyro rate times the time step
/// when both are there, else the change of the logged pose's yaw, else 0.
fn yaw_increment(previous: Option<&LoggedScan>, scan: &LoggedScan) -> (f64, GyroSource) {
    let Some(prev) = previous else {
        return (0.0, GyroSource::None);
    };
    if let (Some(rate), Some(t0), Some(t1)) = (scan.yaw_rate_rps, prev.time_s, scan.time_s) {
        return (rate * (t1 - t0), GyroSource::Rate);
    }
    if let (Some(p0), Some(p1)) = (prev.pose, scan.pose) {
        return (wrap_angle_rad(p1.yaw_rad - p0.yaw_rad), GyroSource::Pose);
    }
    (0.0, GyroSource::None)
}

fn replay_scans(scans: &[LoggedScan], settings: &Settings) -> anyhow::Result<Vec<ReplayRow>> {
    let mut filter = HeadingFilter::new(&settings.heading)?;
    let mut rows = Vec::with_capacity(scans.len());
    for (k, s) in scans.iter().enumerate() {
        let context = || format!("scan {k} (line {})", s.line);
        let distances =
            obstacle_distances(&s.scan, s.upward.as_ref(), &settings.perception).with_context(context)?;
        let free = free_direction(&s.scan, &settings.perception).with_context(context)?;
        let (increment, mut gyro_source) = yaw_increment(k.checked_sub(1).map(|j| &scans[j]), s);
        let step = if gyro_source == GyroSource::Rate {
            let dt = s
                .time_s
                .zip(scans[k - 1].time_s)
                .map_or(f64::NAN, |(t1, t0)| t1 - t0);
            filter.update_with_rate(s.yaw_rate_rps.unwrap_or(f64::NAN), dt, free.psi_rad)
        } else {
            filter.update_with_increment(increment, free.psi_rad)
        };
        if step.gyro_rejected {
            gyro_source = GyroSource::Rejected;
        }
        rows.push(ReplayRow {
            distances_m: distances.distances_m,
            psi_rad: step.free_direction_rad,
            heading_rad: step.heading_rad,
            yaw_rate_ref_rps: step.yaw_rate_ref_rps,
            saturated: step.saturated,
            yaw_increment_rad: if step.gyro_rejected { 0.0 } else { increment },
            gyro_source,
            valid_beams: distances.beams.iter().map(|b| b.valid()).sum(),
            skipped_beams: distances.beams.iter().map(|b| b.skipped()).sum(),
        });
    }
    Ok(rows)
}

fn opt(value: Option<f64>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

fn render_csv(scans: &[LoggedScan], rows: &[ReplayRow]) -> String {
    let mut out = String::with_capacity(200 * rows.len() + 256);
    out.push_str(OUTPUT_HEADER);
    out.push('\n');
    for (k, (s, r)) in scans.iter().zip(rows).enumerate() {
        let _ = write!(
            out,
            "{k},{},{},{},{},{}",
            s.line,
            opt(s.time_s),
            opt(s.pose.map(|p| p.x_m)),
            opt(s.pose.map(|p| p.y_m)),
            opt(s.pose.map(|p| p.yaw_rad)),
        );
        for d in r.distances_m {
            let _ = write!(out, ",{}", opt(d));
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{},{},{},{}",
            opt(r.psi_rad),
            r.heading_rad,
            r.yaw_rate_ref_rps,
            u8::from(r.saturated),
            r.yaw_increment_rad,
            r.gyro_source.as_str(),
            r.valid_beams,
            r.skipped_beams
        );
    }
    out
}

fn summary(source: &str, scans: &[LoggedScan], rows: &[ReplayRow]) -> String {
    let mut text = format!("replayed {} scans of {source}\n", rows.len());
    text.push_str("min distance [m]:");
    for (a, name) in OBSTACLE_NAMES.iter().enumerate() {
        let known: Vec<f64> = rows.iter().filter_map(|r| r.distances_m[a]).collect();
        match known.iter().copied().reduce(f64::min) {
            Some(m) => {
                let _ = write!(text, "  {name} {m:.2} ({} known)", known.len());
            }
            None => {
                let _ = write!(text, "  {name} - (0 known)");
            }
        }
    }
    let n = rows.len().max(1) as f64;
    let mean_abs = rows.iter().map(|r| r.yaw_rate_ref_rps.abs()).sum::<f64>() / n;
    let max_abs = rows.iter().map(|r| r.yaw_rate_ref_rps.abs()).fold(0.0, f64::max);
    let saturated = rows.iter().filter(|r| r.saturated).count();
    let _ = write!(
        text,
        "\nyaw-rate command [rad/s]: mean |.| {mean_abs:.3}, max |.| {max_abs:.3}, saturated in {saturated} scans\n"
    );
    let count = |g: GyroSource| rows.iter().filter(|r| r.gyro_source == g).count();
    let unknown_psi = rows.iter().filter(|r| r.psi_rad.is_none()).count();
    let with_gyro = scans.iter().filter(|s| s.yaw_rate_rps.is_some()).count();
    let _ = writeln!(
        text,
        "yaw increments: {} from the gyro, {} from pose yaw changes, {} none, {} rejected ({} scans carry a gyro rate); psi unknown in {unknown_psi} scans",
        count(GyroSource::Rate),
        count(GyroSource::Pose),
        count(GyroSource::None),
        count(GyroSource::Rejected),
        with_gyro
    );
    text
}

/// Runs `subt replay`.
pub fn run(args: &ReplayArgs, settings: &Settings) -> anyhow::Result<()> {
    let (scans, source) = match (&args.carmen, &args.csv) {
        (None, None) if args.bag.mcap.is_some() => crate::replay_mcap::load(&args.bag)?.unwrap_or_default(),
        (Some(path), None) => {
            let options = CarmenOptions {
                range_max_m: args.range_max_m,
                ..CarmenOptions::default()
            };
            let log =
                read_carmen(path, &options).with_context(|| format!("in CARMEN log {}", path.display()))?;
            let from = match log.range_max_source {
                RangeMaxSource::Option => "--range-max-m",
                RangeMaxSource::Sentinel => "the file's no-return sentinel",
                RangeMaxSource::Default => "default, no sentinel in the file",
            };
            let source = format!(
                "{} (CARMEN; no-return at >= {} m: {from})",
                path.display(),
                log.range_max_m
            );
            (log.log.scans, source)
        }
        (None, Some(path)) => {
            let log = read_csv_scans(path).with_context(|| format!("in CSV scan log {}", path.display()))?;
            (log.scans, format!("{} (CSV scans)", path.display()))
        }
        _ => anyhow::bail!("give exactly one of --carmen FILE, --csv FILE and --mcap BAG"),
    };
    if scans.is_empty() {
        anyhow::bail!("{source} holds no scans");
    }
    let rows = replay_scans(&scans, settings)?;
    write_atomically(&args.output, &render_csv(&scans, &rows))?;
    eprint!("{}", summary(&source, &scans, &rows));
    eprintln!("wrote {}", args.output.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use subt_logs::parse_csv_scans;

    const LOG: &str = "t_s,x_m,y_m,yaw_rad,yaw_rate_rps,up_range_m,up_range_min_m,up_range_max_m,angle_min_rad,angle_increment_rad,range_min_m,range_max_m,r_0,r_1,r_2\n\
        0.00,0,0,0.0,0.5,1.5,0.1,8,-1.5707963267948966,1.5707963267948966,0.1,30,1.0,5.0,2.0\n\
        0.05,0,0,0.1,0.5,inf,0.1,8,-1.5707963267948966,1.5707963267948966,0.1,30,1.0,5.0,2.0\n\
        0.10,0,0,0.2,nan,nan,0.1,8,-1.5707963267948966,1.5707963267948966,0.1,30,nan,nan,nan\n\
        ,,,,,,,,-1.5707963267948966,1.5707963267948966,0.1,30,1.0,inf,1.0\n";

    #[test]
    fn replays_gyro_rates_glitches_and_unknowns() {
        let log = parse_csv_scans(LOG).unwrap();
        let rows = replay_scans(&log.scans, &Settings::default()).unwrap();
        let sources: Vec<_> = rows.iter().map(|r| r.gyro_source).collect();
        assert_eq!(
            sources,
            [
                GyroSource::None,
                GyroSource::Rate,
                GyroSource::Rejected,
                GyroSource::None
            ]
        );
        assert!((rows[1].yaw_increment_rad - 0.025).abs() < 1e-12);
        assert_eq!(rows[0].distances_m[0], Some(5.0));
        assert_eq!(rows[0].distances_m[1], None, "no rear beam");
        assert_eq!(rows[0].distances_m[2], Some(2.0));
        assert_eq!(rows[0].distances_m[3], Some(1.0));
        assert_eq!(rows[0].distances_m[4], Some(1.5));
        assert_eq!(
            rows[1].distances_m[4],
            Some(8.0),
            "upward no return: free to its range_max"
        );
        assert_eq!(rows[2].distances_m, [None; 5], "all invalid: unknown, not 0");
        assert_eq!(rows[2].psi_rad, None);
        // Beams 90 deg apart: the 2 deg dropout guard does not reach the neighbours.
        assert_eq!(rows[3].distances_m[0], Some(30.0));
        for r in &rows {
            assert!(r.heading_rad.is_finite() && r.yaw_rate_ref_rps.is_finite());
        }
        let csv = render_csv(&log.scans, &rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 5);
        assert_eq!(lines[0], OUTPUT_HEADER);
        let n_cols = OUTPUT_HEADER.split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == n_cols));
        assert!(lines[3].starts_with("2,4,0.1,0,0,0.2,,,,,,,"), "{}", lines[3]);
    }
}
