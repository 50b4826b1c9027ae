//! What the tests with a Python `cyclonedds` peer share: whether the package is there, the
//! skip (a failure under `CI=true`), a loopback-only CycloneDDS configuration and a random
//! domain per run.

use std::path::{Path, PathBuf};
use std::process::Command;

use subt_ros2::Distro;

pub fn python_has_cyclonedds() -> bool {
    Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .output()
        .is_ok_and(|o| o.status.success())
}

pub fn skip_or_fail(why: &str) {
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("{why} (CI=true: run tools/ci_python.sh)");
    }
    eprintln!("SKIPPED: {why}");
}

/// A CycloneDDS configuration bound to the loopback interface, unicast discovery only.
pub fn cyclone_config(dir: &Path) -> PathBuf {
    let p = dir.join("cyclonedds.xml");
    std::fs::write(
        &p,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
"#,
    )
    .unwrap();
    p
}

/// A random domain per run (1..=200), the two layouts in disjoint halves.
pub fn domain_id(distro: Distro) -> u16 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    let half = if distro == Distro::Humble { 100 } else { 0 };
    1 + half + ((std::process::id() ^ t) % 100) as u16
}
