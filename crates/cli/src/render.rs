//! The one render step of every command. A command computes a report — plain data that
//! derives `Serialize` — and this module turns it into what was asked for: JSON through
//! serde, text through the report's [`Report::text`] (tables by comfy-table), and the files
//! (CSV through the `csv` crate, SVG from `figures`, HTML from a template), written
//! atomically through `tempfile`: everything is computed first, each file goes to a
//! temporary sibling, and only when all are written are they renamed into place, so an error
//! never leaves a half-written file.

use anyhow::{Context, Result};
use comfy_table::{CellAlignment, ContentArrangement, Table, presets};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A command's result: serialisable as the command's `--json`, printable as its text.
pub trait Report: Serialize {
    /// The text printed without `--json`.
    fn text(&self) -> Result<String>;
}

/// What a command prints: its report as pretty JSON (with a final newline) or as text.
pub fn print<R: Report>(report: &R, json: bool) -> Result<String> {
    if json {
        // The newline pushed, not formatted in: a second copy of a large document (the 89 MB
        // of a 1000-body model's every mode) is not made.
        let mut document = serde_json::to_string_pretty(report)?;
        document.push('\n');
        Ok(document)
    } else {
        report.text()
    }
}

/// The files a command writes, staged until [`Files::persist`].
#[derive(Default)]
pub struct Files {
    staged: Vec<(PathBuf, Vec<u8>)>,
}

impl Files {
    /// Stages the contents `make()` for `path`, if the user gave a path.
    pub fn add(&mut self, path: Option<&Path>, make: impl FnOnce() -> Result<Vec<u8>>) -> Result<()> {
        if let Some(path) = path {
            let bytes = make().with_context(|| format!("preparing {}", path.display()))?;
            self.staged.push((path.to_path_buf(), bytes));
        }
        Ok(())
    }

    /// Writes every staged file: all temporaries first (dropped, hence deleted, on any error),
    /// then the renames.
    pub fn persist(self) -> Result<()> {
        let mut written = Vec::with_capacity(self.staged.len());
        for (path, bytes) in &self.staged {
            let dir = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            let mut builder = tempfile::Builder::new();
            // As a plain `File::create` would: 0o666 less the umask (tempfile's own default,
            // 0o600, would leave the user's outputs private to the writer).
            #[cfg(unix)]
            builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
            let mut tmp = builder.tempfile_in(dir).with_context(|| format!("writing {}", path.display()))?;
            tmp.write_all(bytes).and_then(|()| tmp.flush()).with_context(|| format!("writing {}", path.display()))?;
            written.push((tmp, path));
        }
        for (tmp, path) in written {
            tmp.persist(path).with_context(|| format!("writing {}", path.display()))?;
        }
        Ok(())
    }
}

/// A CSV file from its header and rows, quoted as RFC 4180 wants by the `csv` crate.
pub fn csv<I, R>(header: &[String], rows: I) -> Result<Vec<u8>>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator<Item = String>,
{
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for row in rows {
        w.write_record(row)?;
    }
    Ok(w.into_inner().map_err(|e| e.into_error())?)
}

/// How a column is laid out in [`table`].
#[derive(Clone, Copy)]
pub enum Align {
    /// Text, flush left.
    Left,
    /// Numbers, flush right.
    Right,
}

/// A borderless terminal table, two spaces between columns, numbers right-aligned as `align`
/// says; no header row when `header` is empty. Lines carry no trailing spaces and end in a
/// newline.
pub fn table<R: IntoIterator<Item = String>>(
    header: &[&str],
    align: &[Align],
    rows: impl IntoIterator<Item = R>,
) -> String {
    let mut t = Table::new();
    t.load_preset(presets::NOTHING).set_content_arrangement(ContentArrangement::Disabled);
    if !header.is_empty() {
        t.set_header(header.to_vec());
    }
    for row in rows {
        t.add_row(row.into_iter().collect::<Vec<String>>());
    }
    for (column, a) in t.column_iter_mut().zip(align) {
        column.set_cell_alignment(match a {
            Align::Left => CellAlignment::Left,
            Align::Right => CellAlignment::Right,
        });
        column.set_padding((0, 2));
    }
    t.lines().map(|l| format!("{}\n", l.trim_end())).collect()
}

/// `s` cut to `width` characters, the last one an ellipsis when cut.
pub fn truncate(s: &str, width: usize) -> String {
    if s.chars().count() <= width { s.to_owned() } else { s.chars().take(width - 1).chain(['…']).collect() }
}

/// A list of `(name, value)` serialised as one JSON object `{name: value, …}` in its order.
#[derive(Debug, Clone)]
pub struct NamedValues<T>(pub Vec<(String, T)>);

impl<T: Serialize> Serialize for NamedValues<T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

impl<T> FromIterator<(String, T)> for NamedValues<T> {
    fn from_iter<I: IntoIterator<Item = (String, T)>>(iter: I) -> Self {
        Self(iter.into_iter().collect())
    }
}

/// Values under names shared by many rows (one `Arc` of the names for a whole table, where
/// a [`NamedValues`] per row would copy every name into every row: the energy shares of the
/// 1000 modes of a 1000-body model took 2 million strings and ~330 MB that way), serialised
/// as [`NamedValues`] is: one JSON object `{name: value, …}` in the names' order.
#[derive(Debug, Clone)]
pub struct SharedNames<T> {
    /// The names, one list for the whole table.
    pub names: std::sync::Arc<[String]>,
    /// One value per name, in the names' order.
    pub values: Vec<T>,
}

impl<T: Serialize> Serialize for SharedNames<T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_map(self.names.iter().zip(&self.values))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_what_needs_quoting() {
        let bytes = csv(&["a".into(), "b".into()], [vec!["1".into(), "x, \"y\"".into()]]).unwrap();
        assert_eq!(String::from_utf8(bytes).unwrap(), "a,b\n1,\"x, \"\"y\"\"\"\n");
    }

    #[test]
    fn files_are_written_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("good.txt");
        let mut files = Files::default();
        files.add(Some(&good), || Ok(b"first".to_vec())).unwrap();
        files.add(Some(&dir.path().join("no/such/dir/bad.txt")), || Ok(b"second".to_vec())).unwrap();
        let err = files.persist().unwrap_err();
        assert!(format!("{err:#}").contains("bad.txt"), "{err:#}");
        assert!(!good.exists(), "nothing renamed into place before every file was written");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary left behind");
    }

    /// Outputs get the permissions a plain `File::create` gives (not tempfile's private 0o600).
    #[cfg(unix)]
    #[test]
    fn files_get_ordinary_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (ours, plain) = (dir.path().join("ours.txt"), dir.path().join("plain.txt"));
        let mut files = Files::default();
        files.add(Some(&ours), || Ok(b"x".to_vec())).unwrap();
        files.persist().unwrap();
        std::fs::File::create(&plain).unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&ours), mode(&plain));
    }

    #[test]
    fn named_values_keep_their_order() {
        let v = NamedValues(vec![("b".to_owned(), 1.0), ("a".to_owned(), 2.0)]);
        assert_eq!(serde_json::to_string(&v).unwrap(), r#"{"b":1.0,"a":2.0}"#);
    }

    /// Shared names serialise exactly as the same pairs in a [`NamedValues`] (the `modes`
    /// JSON keeps its form).
    #[test]
    fn shared_names_serialise_as_named_values() {
        let names: std::sync::Arc<[String]> = vec!["b".to_owned(), "a".to_owned()].into();
        let shared = SharedNames { names: names.clone(), values: vec![1.0, 2.0] };
        let named: NamedValues<f64> = names.iter().cloned().zip([1.0, 2.0]).collect();
        assert_eq!(serde_json::to_string(&shared).unwrap(), serde_json::to_string(&named).unwrap());
    }
}
