//! `subt sim` draws the figures of its run, and `subt report DIR` draws them again; bad run
//! directories are reported by file.

use std::path::Path;

mod support;
use support::{scratch, subt};

const FIGURES: [&str; 4] = ["distances", "heading_rate", "top_view", "solver_time"];

fn assert_figures(dir: &Path) {
    for stem in FIGURES {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} missing or tiny ({len} bytes)", path.display());
        }
    }
}

#[test]
fn sim_draws_its_figures_and_report_redraws_them() {
    let root = scratch("report");
    let run = root.join("run");
    let out = subt()
        .args([
            "sim",
            "--scenario",
            "paper_s_tunnel_3p5x3",
            "--duration",
            "4",
            "--quiet",
            "--out",
        ])
        .arg(&run)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "subt sim failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_figures(&run);
    for stem in FIGURES {
        std::fs::remove_file(run.join(format!("{stem}.png"))).unwrap();
    }
    let elsewhere = root.join("figures");
    let out = subt()
        .arg("report")
        .arg(&run)
        .arg("--out")
        .arg(&elsewhere)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "subt report failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_figures(&elsewhere);
    let out = subt().arg("report").arg(&run).output().unwrap();
    assert!(out.status.success());
    assert_figures(&run);
    let printed = String::from_utf8_lossy(&out.stdout);
    assert_eq!(printed.lines().count(), 8, "{printed}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn report_names_the_missing_file() {
    let root = scratch("report-missing");
    let out = subt().arg("report").arg(&root).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("log.csv"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}
