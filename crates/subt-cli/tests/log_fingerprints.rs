//! Every shipped scenario (`scenarios/*.toml`) flies bitwise the same as recorded in
//! `docs/log_fingerprints.txt`: the built `subt` flies each one (`sim --quiet`, the seed of
//! its file), the columns that measure time on this machine (`solve_us`, `solve_cpu_us`) are
//! dropped from its `log.csv`, and the SHA-256 of the rest is compared. The fingerprint is
//! the one `tools/log_fingerprint.py` prints: the log read as CSV and written again with
//! `"\n"` line ends and minimal quoting (Python's `csv` module's defaults).

use std::path::Path;

use sha2::{Digest, Sha256};

mod support;
use support::{repo_root, run, scratch, text};

/// The columns that measure time on this machine, not the flight.
const TIMING_COLUMNS: [&str; 2] = ["solve_us", "solve_cpu_us"];

/// The records of a CSV text (Python's `csv.reader` defaults: `"` quotes, `""` an escaped
/// quote, `\n` or `\r\n` ends a record outside quotes).
fn read_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let (mut row, mut field) = (Vec::new(), String::new());
    let (mut quoted, mut chars) = (false, text.chars().peekable());
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') if field.is_empty() => quoted = true,
            (false, ',') => row.push(std::mem::take(&mut field)),
            (false, '\r') if chars.peek() == Some(&'\n') => {}
            (false, '\n') => {
                row.push(std::mem::take(&mut field));
                rows.push(std::mem::take(&mut row));
            }
            (false, c) => field.push(c),
        }
    }
    if !field.is_empty() || !row.is_empty() {
        row.push(field);
        rows.push(row);
    }
    rows
}

/// One CSV record as Python's `csv.writer` writes it (`QUOTE_MINIMAL`, `"\n"` line end).
fn write_record(out: &mut String, fields: &[&str]) {
    for (k, f) in fields.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let needs_quotes = f.contains([',', '"', '\r', '\n']) || (fields.len() == 1 && f.is_empty());
        if needs_quotes {
            out.push('"');
            out.push_str(&f.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(f);
        }
    }
    out.push('\n');
}

/// SHA-256 (hex) of the log without its timing columns, as `tools/log_fingerprint.py`.
fn fingerprint(log: &str) -> String {
    let rows = read_csv(log);
    let header = rows.first().expect("log has a header");
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !TIMING_COLUMNS.contains(&header[i].as_str()))
        .collect();
    let mut out = String::with_capacity(log.len());
    for (line, row) in rows.iter().enumerate() {
        let fields: Vec<&str> = keep
            .iter()
            .map(|&i| {
                row.get(i)
                    .unwrap_or_else(|| panic!("record {line} has {} fields", row.len()))
                    .as_str()
            })
            .collect();
        write_record(&mut out, &fields);
    }
    Sha256::digest(out.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `name -> fingerprint` of `docs/log_fingerprints.txt` (lines `NAME SHA256`).
fn recorded(root: &Path) -> Vec<(String, String)> {
    let path = root.join("docs/log_fingerprints.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (name, hash) = l
                .split_once(' ')
                .unwrap_or_else(|| panic!("{}: bad line {l:?}", path.display()));
            (name.to_string(), hash.trim().to_string())
        })
        .collect()
}

#[test]
fn the_fingerprint_is_the_scripts() {
    // Python's csv module on this text (`tools/log_fingerprint.py`'s steps) gives this hash:
    // quoted fields, an escaped quote, a CRLF line end, an empty field and a timing column.
    let log = "a,solve_us,b\r\n1,2,\"x,y\"\n\"q\"\"r\",5,\n,7,8\n";
    assert_eq!(read_csv(log)[1], ["1", "2", "x,y"]);
    assert_eq!(read_csv(log)[2], ["q\"r", "5", ""]);
    assert_eq!(
        fingerprint(log),
        "10051df70db9bf2f6de06f4b0fac9a42609666b69c1fff3136b5d125a677062a"
    );
}

#[test]
fn every_shipped_scenario_flies_as_recorded() {
    let root = repo_root();
    let recorded = recorded(&root);
    let mut scenarios: Vec<_> = std::fs::read_dir(root.join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenarios.sort();
    let names: Vec<String> = scenarios
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    let recorded_names: Vec<&String> = recorded.iter().map(|(n, _)| n).collect();
    assert_eq!(
        names.iter().collect::<Vec<_>>(),
        recorded_names,
        "docs/log_fingerprints.txt must list every scenarios/*.toml, in order"
    );
    let dir = scratch("flights");
    let mut mismatches = Vec::new();
    for ((scenario, name), (_, expected)) in scenarios.iter().zip(&names).zip(&recorded) {
        // The `sqp` backend has a wall-clock budget per solve: on a machine loaded enough
        // for a solve to run out of time the flight differs, and says so in its log. Such a
        // flight is flown again (at most twice more) instead of being taken as a change.
        let mut attempt = 0;
        let (got, out_of_time) = loop {
            let out = dir.join(format!("{name}-{attempt}"));
            let sim = run(&[
                "sim",
                "--scenario",
                scenario.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ]);
            assert!(sim.status.success(), "{name}: {}", text(&sim.stderr));
            let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
            let got = fingerprint(&log);
            let out_of_time = log.contains(",out_of_time,");
            attempt += 1;
            if &got == expected || !out_of_time || attempt == 3 {
                break (got, out_of_time);
            }
        };
        if &got != expected {
            let load = if out_of_time {
                " (some solves ran out of their wall-clock budget: the machine may be too loaded)"
            } else {
                ""
            };
            mismatches.push(format!("{name}: {got} (recorded {expected}){load}"));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        mismatches.is_empty(),
        "the shipped scenarios no longer fly bitwise as recorded in docs/log_fingerprints.txt:\n  \
         {}\nA change of the flights must be deliberate: if it is, regenerate the file with \
         `cargo build --release -p subt-cli && python3 tools/log_fingerprint.py \
         target/release/subt > docs/log_fingerprints.txt` and say so in the commit.",
        mismatches.join("\n  ")
    );
}
