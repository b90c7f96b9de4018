//! Layered configuration files: `extends = "other.toml"` and key-by-key merging.
//!
//! A file may extend one other file (relative to itself). Tables merge key by key and the
//! extending file wins; any other value (arrays included) is replaced whole. Every leaf remembers
//! the file it came from, so an error can name the file that holds the bad key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::error::ConfigError;

/// Where configuration files are read from: the disk, or the copies compiled into the binary.
#[derive(Debug, Clone, Copy)]
pub enum Source {
    /// Read files from the file system.
    Disk,
    /// Read from a fixed set of (path, contents) pairs compiled into the binary.
    Embedded(&'static [(&'static str, &'static str)]),
}

impl Source {
    fn read(&self, path: &Path) -> Result<String, ConfigError> {
        match self {
            Source::Disk => std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
                file: path.to_owned(),
                source,
            }),
            Source::Embedded(files) => files
                .iter()
                .find(|(name, _)| Path::new(name) == normalise(path))
                .map(|(_, text)| (*text).to_owned())
                .ok_or_else(|| ConfigError::Io {
                    file: path.to_owned(),
                    source: std::io::Error::new(
                        std::io::ErrorKind::NotFound,
                        "not among the embedded configuration files",
                    ),
                }),
        }
    }
}

/// `a/./b/../c` → `a/c`, without touching the file system (embedded paths have none).
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The merged table and, for every key path, the file it came from.
#[derive(Debug, Clone, Default)]
pub struct Layered {
    /// The merged configuration, without `extends`.
    pub table: Table,
    /// Dotted key path → file that set it (the last layer to touch it).
    pub origins: BTreeMap<String, PathBuf>,
    /// The files read, outermost (the one named by the user) first.
    pub files: Vec<PathBuf>,
}

impl Layered {
    /// The file a key came from: the key itself, else its nearest ancestor that some file set,
    /// else the outermost file (the one to add a missing key to).
    pub fn origin_of(&self, key: &str) -> PathBuf {
        let mut probe = key.to_owned();
        loop {
            if let Some(file) = self.origins.get(&probe) {
                return file.clone();
            }
            match probe.rfind(['.', '[']) {
                Some(cut) => probe.truncate(cut),
                None => break,
            }
        }
        self.files.first().cloned().unwrap_or_default()
    }

    /// Lays `overlay` (from `origin`, e.g. a command-line flag) on top.
    pub fn overlay(&mut self, overlay: Table, origin: &Path) {
        merge(&mut self.table, overlay, "", origin, &mut self.origins);
    }
}

/// Reads `path` and everything it extends, and merges them.
pub fn load(path: &Path, source: Source) -> Result<Layered, ConfigError> {
    let mut chain: Vec<PathBuf> = Vec::new();
    let mut layers: Vec<(PathBuf, Table)> = Vec::new();
    let mut next = Some(path.to_owned());
    while let Some(file) = next.take() {
        let file = normalise(&file);
        if chain.contains(&file) {
            chain.push(file.clone());
            return Err(ConfigError::ExtendsCycle {
                file,
                chain: chain
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" → "),
            });
        }
        let text = source.read(&file)?;
        let mut table = parse(&file, &text)?;
        if let Some(parent) = table.remove("extends") {
            let Value::String(parent) = parent else {
                return Err(ConfigError::Invalid {
                    file,
                    key: "extends".into(),
                    rule: "must be a string: the path of the file this one extends".into(),
                });
            };
            let base = file.parent().unwrap_or_else(|| Path::new(""));
            next = Some(base.join(parent));
        }
        chain.push(file.clone());
        layers.push((file, table));
    }
    let mut out = Layered {
        files: chain,
        ..Layered::default()
    };
    // Innermost (the base) first, so each extending file overrides it.
    for (file, table) in layers.into_iter().rev() {
        merge(&mut out.table, table, "", &file, &mut out.origins);
    }
    Ok(out)
}

fn parse(file: &Path, text: &str) -> Result<Table, ConfigError> {
    text.parse::<Table>().map_err(|e| {
        let (line, column) = e
            .span()
            .map(|span| line_column(text, span.start))
            .unwrap_or((1, 1));
        ConfigError::Syntax {
            file: file.to_owned(),
            line,
            column,
            message: e.message().to_owned(),
        }
    })
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn merge(
    into: &mut Table,
    from: Table,
    prefix: &str,
    origin: &Path,
    origins: &mut BTreeMap<String, PathBuf>,
) {
    for (key, value) in from {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (into.get_mut(&key), value) {
            (Some(Value::Table(existing)), Value::Table(incoming)) => {
                merge(existing, incoming, &path, origin, origins);
            }
            (_, value) => {
                // A replaced subtree forgets where its old leaves came from.
                origins.retain(|k, _| !(k.starts_with(&path) && is_below(k, &path)));
                record_origins(&value, &path, origin, origins);
                into.insert(key, value);
            }
        }
    }
}

fn is_below(key: &str, path: &str) -> bool {
    key.len() == path.len() || matches!(key.as_bytes().get(path.len()), Some(b'.' | b'['))
}

fn record_origins(
    value: &Value,
    path: &str,
    origin: &Path,
    origins: &mut BTreeMap<String, PathBuf>,
) {
    origins.insert(path.to_owned(), origin.to_owned());
    if let Value::Table(t) = value {
        for (k, v) in t {
            record_origins(v, &format!("{path}.{k}"), origin, origins);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILES: &[(&str, &str)] = &[
        (
            "cfg/base.toml",
            "[a]\nx = 1\ny = [1, 2]\n[a.deep]\nz = 'base'\n[b]\nw = 2\n",
        ),
        ("cfg/child.toml", "extends = 'base.toml'\n[a]\nx = 10\n"),
        (
            "cfg/grandchild.toml",
            "extends = './child.toml'\n[a.deep]\nz = 'gc'\n",
        ),
        ("cfg/loop1.toml", "extends = 'loop2.toml'\n"),
        ("cfg/loop2.toml", "extends = 'loop1.toml'\n"),
        ("cfg/bad.toml", "extends = 'base.toml'\n[a]\nx = = 1\n"),
    ];

    #[test]
    fn extending_file_wins_key_by_key() {
        let l = load(Path::new("cfg/grandchild.toml"), Source::Embedded(FILES)).unwrap();
        assert_eq!(l.table["a"]["x"].as_integer(), Some(10));
        assert_eq!(l.table["a"]["deep"]["z"].as_str(), Some("gc"));
        assert_eq!(l.table["b"]["w"].as_integer(), Some(2));
        assert!(!l.table.contains_key("extends"));
        assert_eq!(l.origin_of("a.x"), Path::new("cfg/child.toml"));
        assert_eq!(l.origin_of("a.deep.z"), Path::new("cfg/grandchild.toml"));
        assert_eq!(l.origin_of("a.y[1]"), Path::new("cfg/base.toml"));
        assert_eq!(l.origin_of("b.w"), Path::new("cfg/base.toml"));
        // A key nobody set belongs to the file the user named.
        assert_eq!(l.origin_of("c.q"), Path::new("cfg/grandchild.toml"));
        assert_eq!(l.files.len(), 3);
    }

    #[test]
    fn cycles_and_syntax_errors_name_the_file() {
        let e = load(Path::new("cfg/loop1.toml"), Source::Embedded(FILES)).unwrap_err();
        assert!(matches!(e, ConfigError::ExtendsCycle { .. }), "{e}");
        assert!(
            e.to_string()
                .contains("cfg/loop1.toml → cfg/loop2.toml → cfg/loop1.toml")
        );
        let e = load(Path::new("cfg/bad.toml"), Source::Embedded(FILES)).unwrap_err();
        match &e {
            ConfigError::Syntax { file, line, .. } => {
                assert_eq!(file, Path::new("cfg/bad.toml"));
                assert_eq!(*line, 3);
            }
            other => panic!("expected a syntax error, got {other}"),
        }
        let e = load(Path::new("cfg/missing.toml"), Source::Embedded(FILES)).unwrap_err();
        assert_eq!(e.file(), Path::new("cfg/missing.toml"));
    }

    #[test]
    fn overlay_takes_precedence_and_records_its_origin() {
        let mut l = load(Path::new("cfg/child.toml"), Source::Embedded(FILES)).unwrap();
        let mut t = Table::new();
        t.insert(
            "b".into(),
            Value::Table(Table::from_iter([("w".into(), Value::Integer(7))])),
        );
        l.overlay(t, Path::new("--flag"));
        assert_eq!(l.table["b"]["w"].as_integer(), Some(7));
        assert_eq!(l.origin_of("b.w"), Path::new("--flag"));
    }
}
