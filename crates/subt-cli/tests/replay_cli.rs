//! End to end: the `subt` binary's `replay` on a shared CARMEN log and on hand-made CSV
//! scan logs; checks the CSV it writes, its summary, and that errors leave no output.
//! The CARMEN case reads `../shared/data/carmen_corridor_logs/` next to the workspace (or
//! `$SUBT_SHARED/data/...`); it skips when that is absent, except with `CI=true`.

use std::path::{Path, PathBuf};

mod support;
use support::{run as subt, scratch};

const HEADER: &str = "index,line,t_s,x_m,y_m,yaw_rad,d_x_plus_m,d_x_minus_m,d_y_plus_m,d_y_minus_m,d_z_plus_m,psi_rad,h_rad,yaw_rate_ref_rps,saturated,yaw_increment_rad,gyro_source,valid_beams,skipped_beams";

fn carmen_log(name: &str) -> Option<PathBuf> {
    let shared = match std::env::var_os("SUBT_SHARED") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    let path = shared.join("data/carmen_corridor_logs").join(name);
    if path.is_file() {
        return Some(path);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!(
            "CI=true and the shared CARMEN log is missing at {}",
            path.display()
        );
    }
    eprintln!(
        "SKIP: shared CARMEN log not found at {} (set SUBT_SHARED)",
        path.display()
    );
    None
}

fn read_rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER));
    lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// `subt replay FORMAT INPUT --output OUTPUT`, FORMAT `--csv` or `--carmen`.
fn replay(format: &str, input: &Path, output: &Path) -> std::process::Output {
    subt(&[
        "replay",
        format,
        input.to_str().unwrap(),
        "--output",
        output.to_str().unwrap(),
    ])
}

fn col(name: &str) -> usize {
    HEADER.split(',').position(|c| c == name).unwrap()
}

#[test]
fn replay_of_the_aces_log_writes_one_full_row_per_scan() {
    let Some(log) = carmen_log("aces-corrected.log") else {
        return;
    };
    let dir = scratch("aces");
    let out = dir.join("aces.csv");
    let run = replay("--carmen", &log, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("replayed 440 scans"), "{stderr}");
    assert!(
        stderr.contains("min distance") && stderr.contains("mean |.|"),
        "{stderr}"
    );
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 440);
    let n_cols = HEADER.split(',').count();
    let num = |row: &[String], c: &str| -> f64 {
        row[col(c)]
            .parse()
            .unwrap_or_else(|_| panic!("{c} = `{}`", row[col(c)]))
    };
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), n_cols, "row {k}");
        assert_eq!(row[col("index")], k.to_string());
        assert_eq!(row[col("t_s")], "", "CARMEN time stamps are not written");
        assert_eq!(row[col("d_x_minus_m")], "", "no rear beams");
        assert_eq!(row[col("d_z_plus_m")], "", "no upward sensor");
        for c in [
            "x_m",
            "y_m",
            "yaw_rad",
            "d_x_plus_m",
            "d_y_plus_m",
            "d_y_minus_m",
            "psi_rad",
            "h_rad",
        ] {
            assert!(num(row, c).is_finite(), "row {k} {c}");
        }
        let yaw_rate = num(row, "yaw_rate_ref_rps");
        assert!(yaw_rate.is_finite() && yaw_rate.abs() <= 1.0);
        assert_eq!(row[col("saturated")] == "1", yaw_rate.abs() == 1.0, "row {k}");
        let expected_source = if k == 0 { "none" } else { "pose" };
        assert_eq!(row[col("gyro_source")], expected_source);
    }
    // The first pose of the file.
    assert_eq!(rows[0][col("x_m")], "0.89706");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no temporary file left"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

const CSV_HEADER: &str = "t_s,x_m,y_m,yaw_rad,yaw_rate_rps,up_range_m,up_range_min_m,up_range_max_m,angle_min_rad,angle_increment_rad,range_min_m,range_max_m";

/// A 360-beam scan of a box room (walls 4, 3, 1.5, 2 m away), as CSV ranges.
fn room_ranges() -> String {
    (0..360)
        .map(|i| {
            let a = (-180.0 + i as f64).to_radians();
            let (c, s) = (a.cos(), a.sin());
            let tx = if c > 1e-12 {
                4.0 / c
            } else if c < -1e-12 {
                3.0 / -c
            } else {
                f64::INFINITY
            };
            let ty = if s > 1e-12 {
                1.5 / s
            } else if s < -1e-12 {
                2.0 / -s
            } else {
                f64::INFINITY
            };
            tx.min(ty).to_string()
        })
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn replay_of_a_csv_log_uses_the_gyro_and_the_upward_range() {
    let dir = scratch("csv");
    let input = dir.join("room.csv");
    let ranges = room_ranges();
    let a0 = (-180f64).to_radians();
    let inc = 1f64.to_radians();
    let text = format!(
        "# a room, three scans\n{CSV_HEADER},ranges\n\
         0.0,0,0,0,0.2,2.5,0.1,8,{a0},{inc},0.1,30,{ranges}\n\
         0.05,0,0,0.01,0.2,inf,0.1,8,{a0},{inc},0.1,30,{ranges}\n\
         0.10,0,0,0.02,nan,nan,0.1,8,{a0},{inc},0.1,30,{ranges}\n"
    );
    std::fs::write(&input, text).unwrap();
    let out = dir.join("out.csv");
    let run = replay("--csv", &input, &out);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = read_rows(&out);
    assert_eq!(rows.len(), 3);
    let d = |k: usize, c: &str| rows[k][col(c)].parse::<f64>().unwrap();
    assert!((d(0, "d_x_plus_m") - 4.0).abs() < 1e-9);
    assert!((d(0, "d_x_minus_m") - 3.0).abs() < 1e-9);
    assert!((d(0, "d_y_plus_m") - 1.5).abs() < 1e-9);
    assert!((d(0, "d_y_minus_m") - 2.0).abs() < 1e-9);
    assert_eq!(d(0, "d_z_plus_m"), 2.5);
    assert_eq!(d(1, "d_z_plus_m"), 8.0, "upward no return: free to its range_max");
    assert_eq!(rows[2][col("d_z_plus_m")], "", "upward NaN: unknown");
    assert_eq!(rows[1][col("gyro_source")], "rate");
    assert!((d(1, "yaw_increment_rad") - 0.01).abs() < 1e-12);
    assert_eq!(
        rows[2][col("gyro_source")],
        "rejected",
        "NaN gyro: prediction held"
    );
    assert!(d(2, "h_rad").is_finite());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_malformed_log_is_an_error_naming_line_and_field_and_writes_nothing() {
    let dir = scratch("bad");
    let input = dir.join("bad.csv");
    std::fs::write(
        &input,
        format!("{CSV_HEADER},r_0,r_1\n,,,,,,,,0,0.1,0.1,30,1,2\n,,,,,,,,0,0.1,0.1,30,1,2..5\n"),
    )
    .unwrap();
    let out = dir.join("out.csv");
    let run = replay("--csv", &input, &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(stderr.contains("line 3") && stderr.contains("`r_1`"), "{stderr}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "only the input");
    // An unwritable output leaves nothing either.
    std::fs::write(&input, format!("{CSV_HEADER},r_0\n,,,,,,,,0,0.1,0.1,30,1\n")).unwrap();
    let missing = dir.join("no/such/dir/out.csv");
    let run = replay("--csv", &input, &missing);
    assert!(!run.status.success());
    // Exactly one input is required.
    let run = subt(&["replay", "--output", out.to_str().unwrap()]);
    assert!(!run.status.success());
    let run = subt(&[
        "replay",
        "--csv",
        input.to_str().unwrap(),
        "--carmen",
        input.to_str().unwrap(),
        "--output",
        out.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
