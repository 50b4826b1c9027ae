//! A small CSV reader for the run files: a header line, then rows of cells. Cells may be
//! quoted (`"a,b"`, `""` for a quote); an empty cell means "unknown" and reads as NaN.
//! Columns are looked up by header name, so their order does not matter and extra
//! columns are ignored.

use std::path::{Path, PathBuf};

use crate::error::ReportError;

/// A CSV file read into memory: the header and the rows as text.
#[derive(Debug, Clone)]
pub struct CsvTable {
    file: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    /// 1-based line number of each row in the file.
    lines: Vec<usize>,
}

impl CsvTable {
    /// Reads and splits `path`. Errors name the file (missing, unreadable, ragged row).
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
        Self::parse(path, &text)
    }

    /// Splits `text` as the contents of `file` (named in errors).
    pub fn parse(file: &Path, text: &str) -> Result<Self, ReportError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let header = match lines.next() {
            Some((_, l)) => split_line(l)
                .into_iter()
                .map(|c| c.trim().to_string())
                .collect::<Vec<_>>(),
            None => {
                return Err(ReportError::NoData {
                    file: file.to_path_buf(),
                    what: "empty file (no header line)".into(),
                })
            }
        };
        let mut rows = Vec::new();
        let mut numbers = Vec::new();
        for (i, l) in lines {
            let cells = split_line(l);
            if cells.len() < header.len() {
                return Err(ReportError::RaggedRow {
                    file: file.to_path_buf(),
                    line: i + 1,
                    expected: header.len(),
                    found: cells.len(),
                });
            }
            rows.push(cells);
            numbers.push(i + 1);
        }
        Ok(CsvTable {
            file: file.to_path_buf(),
            header,
            rows,
            lines: numbers,
        })
    }

    /// The file this table was read from.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when there is no data row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Whether a column of this name exists.
    pub fn has_column(&self, name: &str) -> bool {
        self.index(name).is_some()
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    fn require(&self, name: &str, needed_for: &'static str) -> Result<usize, ReportError> {
        self.index(name).ok_or_else(|| ReportError::MissingColumn {
            file: self.file.clone(),
            column: name.to_string(),
            needed_for,
        })
    }

    /// The column `name` as numbers: empty cells are NaN, `inf`/`-inf` are accepted.
    /// Errors name the file, the column (missing) or the line (not a number).
    pub fn numbers(&self, name: &str, needed_for: &'static str) -> Result<Vec<f64>, ReportError> {
        let j = self.require(name, needed_for)?;
        self.rows
            .iter()
            .zip(&self.lines)
            .map(|(row, &line)| {
                let cell = row[j].trim();
                if cell.is_empty() {
                    return Ok(f64::NAN);
                }
                cell.parse::<f64>().map_err(|_| ReportError::BadNumber {
                    file: self.file.clone(),
                    line,
                    column: name.to_string(),
                    value: cell.to_string(),
                })
            })
            .collect()
    }

    /// The column `name` as trimmed text.
    pub fn texts(&self, name: &str, needed_for: &'static str) -> Result<Vec<&str>, ReportError> {
        let j = self.require(name, needed_for)?;
        Ok(self.rows.iter().map(|row| row[j].trim()).collect())
    }

    /// Like [`CsvTable::numbers`], but `None` when the column does not exist.
    pub fn optional_numbers(&self, name: &str) -> Result<Option<Vec<f64>>, ReportError> {
        if self.has_column(name) {
            self.numbers(name, "optional").map(Some)
        } else {
            Ok(None)
        }
    }
}

/// Splits one line at commas outside double quotes; `""` inside quotes is a quote.
fn split_line(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_cells_are_nan_and_quotes_are_kept_together() {
        let t = CsvTable::parse(Path::new("x.csv"), "a,b,c\n1,,\"p,q\"\n2.5,inf,r\n").unwrap();
        let a = t.numbers("a", "test").unwrap();
        assert_eq!(a, vec![1.0, 2.5]);
        let b = t.numbers("b", "test").unwrap();
        assert!(b[0].is_nan() && b[1].is_infinite());
        assert_eq!(t.texts("c", "test").unwrap(), vec!["p,q", "r"]);
    }

    #[test]
    fn errors_name_column_and_line() {
        let t = CsvTable::parse(Path::new("x.csv"), "a,b\n1,2\n3,oops\n").unwrap();
        let e = t.numbers("b", "test").unwrap_err().to_string();
        assert!(
            e.contains("x.csv:3") && e.contains("`b`") && e.contains("oops"),
            "{e}"
        );
        let e = t.numbers("zz", "the test figure").unwrap_err().to_string();
        assert!(e.contains("`zz`") && e.contains("the test figure"), "{e}");
        let e = CsvTable::parse(Path::new("y.csv"), "a,b\n1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("y.csv:2"), "{e}");
    }
}
