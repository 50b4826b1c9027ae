//! `render_run` on a synthetic run directory: every figure exists in both formats, the PNGs
//! decode with the size the figure asked for, and bad input is reported by file and column.

mod common;

use std::path::Path;

use common::{cleanup, temp_dir, write_synthetic_run};
use subt_report::render_run;

/// Decodes the whole PNG (every row) and returns its width and height.
fn png_size(path: &Path) -> (u32, u32) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(buf.iter().any(|&b| b != 255), "{} is blank", path.display());
    (info.width, info.height)
}

#[test]
fn every_figure_is_written_as_png_and_svg() {
    let dir = temp_dir("render");
    write_synthetic_run(&dir, 1200, false);
    let written = render_run(&dir).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for stem in ["distances", "heading_rate", "top_view", "solver_time"] {
        for ext in ["png", "svg"] {
            let name = format!("{stem}.{ext}");
            assert!(names.contains(&name), "{name} missing from {names:?}");
            let len = std::fs::metadata(dir.join(&name)).unwrap().len();
            assert!(len > 1000, "{name} has only {len} bytes");
        }
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<text"),
            "{stem}.svg has no text"
        );
    }
    assert_eq!(png_size(&dir.join("distances.png")), (1400, 1500));
    assert_eq!(png_size(&dir.join("heading_rate.png")), (1400, 1050));
    assert_eq!(png_size(&dir.join("solver_time.png")), (1400, 700));
    let (w, h) = png_size(&dir.join("top_view.png"));
    assert_eq!(w, 1500);
    assert!((440..=1400).contains(&h), "top view height {h}");
    cleanup(&dir);
}

#[test]
fn a_collision_run_renders_too() {
    let dir = temp_dir("collision");
    write_synthetic_run(&dir, 600, true);
    let metrics = std::fs::read_to_string(dir.join("metrics.json")).unwrap();
    assert!(metrics.contains("\"collided\": true"));
    assert_eq!(render_run(&dir).unwrap().len(), 8);
    cleanup(&dir);
}

#[test]
fn the_map_is_optional() {
    let dir = temp_dir("nomap");
    write_synthetic_run(&dir, 100, false);
    std::fs::remove_file(dir.join("world_outline.csv")).unwrap();
    assert_eq!(render_run(&dir).unwrap().len(), 8);
    cleanup(&dir);
}

#[test]
fn a_missing_column_is_named() {
    let dir = temp_dir("nocolumn");
    write_synthetic_run(&dir, 50, false);
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    std::fs::write(dir.join("log.csv"), log.replacen("meas_dym_m", "meas_dym", 1)).unwrap();
    let e = render_run(&dir).unwrap_err().to_string();
    assert!(e.contains("log.csv") && e.contains("`meas_dym_m`"), "{e}");
    cleanup(&dir);
}

#[test]
fn a_bad_cell_is_named_by_line_and_column() {
    let dir = temp_dir("badcell");
    write_synthetic_run(&dir, 50, false);
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines: Vec<String> = log.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    cells[33] = "fast".into(); // solve_us
    lines[3] = cells.join(",");
    std::fs::write(dir.join("log.csv"), lines.join("\n")).unwrap();
    let e = render_run(&dir).unwrap_err().to_string();
    assert!(
        e.contains("log.csv:4") && e.contains("`solve_us`") && e.contains("fast"),
        "{e}"
    );
    cleanup(&dir);
}

#[test]
fn missing_files_and_bad_metrics_are_named() {
    let dir = temp_dir("nofiles");
    let e = render_run(&dir).unwrap_err().to_string();
    assert!(e.contains("log.csv"), "{e}");
    write_synthetic_run(&dir, 50, false);
    std::fs::write(dir.join("metrics.json"), r#"{"collided": "maybe"}"#).unwrap();
    let e = render_run(&dir).unwrap_err().to_string();
    assert!(e.contains("metrics.json") && e.contains("`collided`"), "{e}");
    std::fs::write(dir.join("metrics.json"), "{").unwrap();
    let e = render_run(&dir).unwrap_err().to_string();
    assert!(e.contains("metrics.json"), "{e}");
    std::fs::write(dir.join("log.csv"), "t_s,x_m\n").unwrap();
    let e = render_run(&dir).unwrap_err().to_string();
    assert!(e.contains("log.csv") && e.contains("no data"), "{e}");
    assert!(render_run(&dir.join("does-not-exist")).is_err());
    cleanup(&dir);
}
