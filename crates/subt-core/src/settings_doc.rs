//! The settings reference as data: one [`KeyDoc`] per key (unit, allowed values, one line),
//! next to each settings struct (`ModelSettings::KEY_DOCS`, ...), gathered by
//! [`crate::config::Settings::key_docs`] and printed by `subt config --doc` as a Markdown
//! table per section, the way PX4 documents its parameters (`*_params.yaml`: description,
//! unit, min, max). The default column is not written here: it is read from the TOML of
//! `Settings::default()`, so it cannot disagree with the code.
//!
//! The tests of `crate::config` hold the tables to the code: every key `subt config` prints has
//! a row and every row is a key; every default lies in its documented range; and for every
//! documented range a value just outside it is rejected by `Settings::validate` with the key
//! named.

use std::fmt::{self, Write as _};

/// The values a key accepts, as documented (and as checked against `validate()` by the tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Allowed {
    /// A number between `lo` and `hi` (never NaN); `hi = inf` with `hi_open` means finite.
    Interval {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// `lo` itself is excluded.
        lo_open: bool,
        /// `hi` itself is excluded.
        hi_open: bool,
    },
    /// An integer in `min..=max` (`u64::MAX`: no upper limit).
    Integer {
        /// Smallest allowed value.
        min: u64,
        /// Largest allowed value.
        max: u64,
    },
    /// `true` or `false`.
    Bool,
    /// One of the listed names.
    OneOf(&'static [&'static str]),
    /// A rule the table can only describe (it involves other keys); not generated.
    Rule(&'static str),
}

/// Finite and `> 0`.
pub const POSITIVE: Allowed = Allowed::above(0.0);
/// Finite and `>= 0`.
pub const NON_NEGATIVE: Allowed = Allowed::at_least(0.0);
/// In `(0, 1)`.
pub const OPEN_FRACTION: Allowed = Allowed::open(0.0, 1.0);
/// Any integer `>= 0`.
pub const ANY_COUNT: Allowed = Allowed::Integer {
    min: 0,
    max: u64::MAX,
};
/// An integer `>= 1`.
pub const AT_LEAST_ONE: Allowed = Allowed::Integer {
    min: 1,
    max: u64::MAX,
};

impl Allowed {
    /// Finite and `> lo`.
    pub const fn above(lo: f64) -> Self {
        Allowed::Interval {
            lo,
            hi: f64::INFINITY,
            lo_open: true,
            hi_open: true,
        }
    }
    /// Finite and `>= lo`.
    pub const fn at_least(lo: f64) -> Self {
        Allowed::Interval {
            lo,
            hi: f64::INFINITY,
            lo_open: false,
            hi_open: true,
        }
    }
    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64) -> Self {
        Allowed::Interval {
            lo,
            hi,
            lo_open: true,
            hi_open: true,
        }
    }
    /// `(lo, hi]`.
    pub const fn left_open(lo: f64, hi: f64) -> Self {
        Allowed::Interval {
            lo,
            hi,
            lo_open: true,
            hi_open: false,
        }
    }
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Allowed::Interval {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
        }
    }

    /// Whether `value` (a number or a name) is allowed; `None` for a [`Allowed::Rule`].
    pub fn admits(&self, value: &toml::Value) -> Option<bool> {
        Some(match *self {
            Allowed::Interval {
                lo,
                hi,
                lo_open,
                hi_open,
            } => {
                let x = value.as_float().or_else(|| value.as_integer().map(|i| i as f64));
                x.is_some_and(|x| {
                    (if lo_open { x > lo } else { x >= lo }) && (if hi_open { x < hi } else { x <= hi })
                })
            }
            Allowed::Integer { min, max } => value
                .as_integer()
                .is_some_and(|i| i >= 0 && (min..=max).contains(&(i as u64))),
            Allowed::Bool => value.is_bool(),
            Allowed::OneOf(names) => value.as_str().is_some_and(|s| names.contains(&s)),
            Allowed::Rule(_) => return None,
        })
    }

    /// Values just outside the range (as TOML literals), for the tests that hold `validate()`
    /// to the table. Empty where no value of the key's type is outside.
    pub fn outside_values(&self) -> Vec<String> {
        let mut v = Vec::new();
        match *self {
            Allowed::Interval {
                lo,
                hi,
                lo_open,
                hi_open,
            } => {
                v.push("nan".to_string());
                if lo.is_finite() {
                    v.push(float(if lo_open {
                        lo
                    } else {
                        lo - 1e-6 * lo.abs().max(1e-3)
                    }));
                }
                if hi.is_finite() {
                    v.push(float(if hi_open {
                        hi
                    } else {
                        hi + 1e-6 * hi.abs().max(1e-3)
                    }));
                } else if hi_open {
                    v.push("inf".to_string());
                }
            }
            Allowed::Integer { min, max } => {
                if min > 0 {
                    v.push((min - 1).to_string());
                }
                if max < i64::MAX as u64 {
                    v.push((max + 1).to_string());
                }
            }
            Allowed::Bool => v.push("1".to_string()),
            Allowed::OneOf(_) => v.push("\"no-such-value\"".to_string()),
            Allowed::Rule(_) => {}
        }
        v
    }
}

impl Allowed {
    /// Values at the edges just inside the range (as TOML literals): with the values of
    /// [`Allowed::outside_values`] they pin both ends of the range to what `validate()` does.
    pub fn edge_values(&self) -> Vec<String> {
        let mut v = Vec::new();
        match *self {
            Allowed::Interval {
                lo,
                hi,
                lo_open,
                hi_open,
            } => {
                if lo.is_finite() {
                    v.push(float(if lo_open {
                        lo + 1e-6 * lo.abs().max(1e-3)
                    } else {
                        lo
                    }));
                }
                if hi.is_finite() {
                    v.push(float(if hi_open {
                        hi - 1e-6 * hi.abs().max(1e-3)
                    } else {
                        hi
                    }));
                } else if !hi_open {
                    v.push("inf".to_string());
                }
            }
            Allowed::Integer { min, max } => {
                v.push(min.to_string());
                if max < i64::MAX as u64 {
                    v.push(max.to_string());
                }
            }
            Allowed::Bool => v.extend(["true".to_string(), "false".to_string()]),
            Allowed::OneOf(names) => v.extend(names.iter().map(|n| format!("\"{n}\""))),
            Allowed::Rule(_) => {}
        }
        v
    }
}

/// A number for the reader: `1e-12` rather than `0.000000000001`, `1.5708` rather than pi/2
/// to 17 digits.
fn short(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:e}")
    } else if format!("{x}").len() > 8 {
        format!("{x:.4}")
    } else {
        format!("{x}")
    }
}

/// A Markdown table cell: `|` escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// A float as a TOML literal.
fn float(x: f64) -> String {
    format!("{x:?}")
}

impl fmt::Display for Allowed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Allowed::Interval {
                lo,
                hi,
                lo_open,
                hi_open,
            } if hi == f64::INFINITY => {
                write!(f, "{} {}", if lo_open { ">" } else { ">=" }, short(lo))?;
                if !hi_open {
                    write!(f, ", or inf")?;
                }
                Ok(())
            }
            Allowed::Interval {
                lo,
                hi,
                lo_open,
                hi_open,
            } => write!(
                f,
                "{}{}, {}{}",
                if lo_open { "(" } else { "[" },
                short(lo),
                short(hi),
                if hi_open { ")" } else { "]" }
            ),
            Allowed::Integer { min, max } if max == u64::MAX => write!(f, "integer >= {min}"),
            Allowed::Integer { min, max } => write!(f, "integer {min} to {max}"),
            Allowed::Bool => write!(f, "true, false"),
            Allowed::OneOf(names) => {
                let quoted: Vec<String> = names.iter().map(|n| format!("`\"{n}\"`")).collect();
                write!(f, "{}", quoted.join(", "))
            }
            Allowed::Rule(text) => write!(f, "{text}"),
        }
    }
}

/// One key of a settings section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyDoc {
    /// Key name inside its section (`horizon`); an array key covers every element.
    pub key: &'static str,
    /// SI unit (`m`, `rad/s`, ...) or `-` for a pure number or a name.
    pub unit: &'static str,
    /// Allowed values (for an array: of each element).
    pub allowed: Allowed,
    /// One line: what it is, with the paper's symbol.
    pub description: &'static str,
}

/// Shorthand for a [`KeyDoc`] row.
pub const fn key(
    key: &'static str,
    unit: &'static str,
    allowed: Allowed,
    description: &'static str,
) -> KeyDoc {
    KeyDoc {
        key,
        unit,
        allowed,
        description,
    }
}

/// One TOML table of the settings and its keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionDoc {
    /// Dotted table path, e.g. `solver.sqp`.
    pub section: &'static str,
    /// What the table configures.
    pub title: &'static str,
    /// Its keys, in the order `subt config` prints them.
    pub keys: &'static [KeyDoc],
}

/// The value at a dotted path of a TOML table.
pub fn lookup<'a>(root: &'a toml::Value, dotted: &str) -> Option<&'a toml::Value> {
    dotted.split('.').try_fold(root, |v, part| v.get(part))
}

/// The reference as Markdown: a heading and a table (key, unit, default, allowed,
/// description) per section; defaults are read from `defaults` (the TOML of the default
/// settings).
pub fn markdown(sections: &[SectionDoc], defaults: &toml::Value) -> String {
    let mut out = String::from(
        "# Settings reference\n\n\
         Generated by `subt config --doc` from the key tables next to each settings struct \
         (`crates/subt-core/src/settings_doc.rs`); the defaults are those of \
         `Settings::default()`, the paper's tables. Every key goes into a TOML file read with \
         `subt --config FILE` (or a scenario's `[controller.*]` tables); a missing key keeps \
         its default, an unknown key or a value outside its range is an error naming the key.\n",
    );
    for s in sections {
        let _ = write!(
            out,
            "\n## `[{}]`: {}\n\n| key | unit | default | allowed | description |\n|---|---|---|---|---|\n",
            s.section, s.title
        );
        for k in s.keys {
            let path = format!("{}.{}", s.section, k.key);
            let default = lookup(defaults, &path)
                .map(|v| format!("`{}`", inline(v)))
                .unwrap_or_else(|| "(none)".into());
            let _ = writeln!(
                out,
                "| `{path}` | {} | {default} | {} | {} |",
                k.unit,
                cell(&k.allowed.to_string()),
                cell(k.description)
            );
        }
    }
    out
}

/// A TOML value on one line (arrays inline, as in a scenario file).
fn inline(v: &toml::Value) -> String {
    match v {
        toml::Value::Array(items) => {
            let parts: Vec<String> = items.iter().map(inline).collect();
            format!("[{}]", parts.join(", "))
        }
        other => other.to_string(),
    }
}

/// Every leaf key (dotted) of a TOML table, depth first.
pub fn leaf_keys(root: &toml::Value) -> Vec<String> {
    fn walk(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        match v.as_table() {
            Some(t) => {
                for (k, child) in t {
                    let path = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&path, child, out);
                }
            }
            None => out.push(prefix.to_string()),
        }
    }
    let mut out = Vec::new();
    walk("", root, &mut out);
    out
}
