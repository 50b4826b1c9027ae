//! Helpers shared by the `subt` binary's end-to-end tests (each test file has `mod support;`):
//! the binary under test, fresh scratch folders, the repository root.
#![allow(dead_code)] // each test binary uses what it needs

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `subt` binary that Cargo built for these tests.
pub fn subt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_subt"))
}

/// Runs `subt ARGS` and returns its output.
pub fn run(args: &[&str]) -> Output {
    subt().args(args).output().expect("run subt")
}

/// Runs `subt ARGS` in `cwd` (a scratch folder: shipped names must resolve without the repo).
pub fn run_in(cwd: &Path, args: &[&str]) -> Output {
    subt().current_dir(cwd).args(args).output().expect("run subt")
}

/// Standard output or error as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh, empty scratch folder under the system temp dir, unique per test binary, process
/// and `name` (no tempfile crate in the workspace).
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "subt-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// The repository root (the workspace's `Cargo.toml`, `scenarios/`, `data/`, `docs/`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("repository root")
}

/// A free UDP port on the loopback interface (bound and released; the tests' peers bind it
/// again at once).
pub fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .expect("bind a loopback UDP port")
        .local_addr()
        .expect("local address")
        .port()
}

/// Waits for `child` at most `limit`; past it the child is killed and the test fails naming
/// `what`. Every spawned process of the network tests ends through this (bounded loops).
pub fn wait_bounded(
    child: &mut std::process::Child,
    limit: std::time::Duration,
    what: &str,
) -> std::process::ExitStatus {
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("poll child") {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not end within {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// The per-instance lines of a checker's report (`tools/check_solutions.py`,
/// `tools/ocp_planes_check.py`): everything after its `FAILED` line, trimmed
/// (`id: reason, ...`).
pub fn failed_lines(report: &str) -> impl Iterator<Item = &str> {
    report
        .lines()
        .skip_while(|l| !l.starts_with("FAILED"))
        .skip(1)
        .map(str::trim)
}
