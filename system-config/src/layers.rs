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

/// Largest configuration file read (bytes): far above any real one (the shipped
/// `paper-common.toml` is under 10 KiB), small enough that a wrong path costs nothing.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

impl Source {
    fn read(&self, path: &Path) -> Result<String, ConfigError> {
        match self {
            Source::Disk => read_regular_file(path),
            Source::Embedded(files) => files
                .iter()
                .find(|(name, _)| Path::new(name) == normalise(path))
                .map(|(_, text)| (*text).to_owned())
                .ok_or_else(|| ConfigError::Io {
                    file: path.to_owned(),
                    reason: "cannot read: not among the embedded configuration files".into(),
                }),
        }
    }

    /// What identifies a file for the `extends` cycle check: on disk the path the OS resolves it
    /// to (symbolic links and `..` followed), embedded the path with `.` and `..` folded.
    fn identity(&self, path: &Path) -> PathBuf {
        match self {
            Source::Disk => std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()),
            Source::Embedded(_) => normalise(path),
        }
    }
}

/// Reads a configuration from disk: a regular file (a FIFO would block, a device never end) of
/// at most [`MAX_FILE_BYTES`]. The file is opened non-blocking, so that a FIFO cannot block the
/// open; the checks are made on the opened file.
fn read_regular_file(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let io = |e: std::io::Error| ConfigError::Io {
        file: path.to_owned(),
        reason: format!("cannot read: {e}"),
    };
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(ConfigError::Io {
            file: path.to_owned(),
            reason: format!(
                "is not a regular file ({}): a configuration is read only from a regular file",
                file_kind(&meta.file_type())
            ),
        });
    }
    let too_big = || ConfigError::Io {
        file: path.to_owned(),
        reason: format!("is larger than the {MAX_FILE_BYTES} bytes a configuration file may have"),
    };
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big());
    }
    String::from_utf8(bytes).map_err(|e| ConfigError::Io {
        file: path.to_owned(),
        reason: format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ),
    })
}

fn file_kind(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

/// `a/./b/../c` → `a/c`, without touching the file system: for the embedded files only, which
/// have no file system (and so no symbolic links). A `..` with nothing to cancel is kept
/// (`../a` stays `../a`; `/..` is `/`).
fn normalise(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => match out.components().next_back() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(".."),
            },
            other => out.push(other),
        }
    }
    out
}

/// The path to show and open: `.` components dropped (they never change what the OS opens),
/// `..` kept for the OS to resolve (after a symbolic link it is not the lexical parent).
fn tidy(path: &Path) -> PathBuf {
    let tidy: PathBuf = path
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect();
    if tidy.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        tidy
    }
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
    /// The origins of the overlays (command-line flags), which are not files.
    pub overlays: Vec<PathBuf>,
}

impl Layered {
    /// The file a key came from: the key itself (a file or a flag), else its nearest ancestor
    /// that some file set, else the outermost file (the one to add a missing key to). A flag
    /// that set a sibling key (`--mode` sets `runtime.mode`) does not own its table: a key
    /// missing from `[runtime]` belongs in a file.
    pub fn origin_of(&self, key: &str) -> PathBuf {
        if let Some(origin) = self.origins.get(key) {
            return origin.clone();
        }
        let mut probe = key.to_owned();
        while let Some(cut) = probe.rfind(['.', '[']) {
            probe.truncate(cut);
            if let Some(file) = self.origins.get(&probe)
                && !self.overlays.contains(file)
            {
                return file.clone();
            }
        }
        self.files.first().cloned().unwrap_or_default()
    }

    /// Lays `overlay` (from `origin`, e.g. a command-line flag) on top.
    pub fn overlay(&mut self, overlay: Table, origin: &Path) {
        self.overlays.push(origin.to_owned());
        merge(&mut self.table, overlay, "", origin, &mut self.origins);
    }
}

/// Reads `path` and everything it extends, and merges them. A relative `extends` is relative to
/// the directory of the file that holds it, resolved as the OS resolves it (`..` after a symbolic
/// link is the link target's parent).
pub fn load(path: &Path, source: Source) -> Result<Layered, ConfigError> {
    let mut chain: Vec<PathBuf> = Vec::new();
    let mut identities: Vec<PathBuf> = Vec::new();
    let mut layers: Vec<(PathBuf, Table)> = Vec::new();
    let mut next = Some(path.to_owned());
    while let Some(file) = next.take() {
        let file = match source {
            Source::Disk => tidy(&file),
            Source::Embedded(_) => normalise(&file),
        };
        let identity = source.identity(&file);
        if identities.contains(&identity) {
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
        let text = source.read(&file).map_err(|e| match (&e, layers.last()) {
            // An extended file that cannot be read is the extending file's `extends` at fault.
            (ConfigError::Io { reason, .. }, Some((by, _))) => ConfigError::Invalid {
                file: by.clone(),
                key: "extends".into(),
                rule: format!("names {}: {reason}", file.display()),
            },
            _ => e,
        })?;
        let mut table = parse(&file, &text)?;
        if let Some(parent) = table.remove("extends") {
            let Value::String(parent) = parent else {
                return Err(ConfigError::Invalid {
                    file,
                    key: "extends".into(),
                    rule: "must be a string: the path of the file this one extends".into(),
                });
            };
            if parent.is_empty() {
                return Err(ConfigError::Invalid {
                    file,
                    key: "extends".into(),
                    rule: "must name a file (got \"\")".into(),
                });
            }
            let base = file.parent().unwrap_or_else(|| Path::new(""));
            next = Some(base.join(parent));
        }
        chain.push(file.clone());
        identities.push(identity);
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
    fn normalise_keeps_a_leading_parent_and_folds_the_rest() {
        assert_eq!(
            normalise(Path::new("../a/b.toml")),
            Path::new("../a/b.toml")
        );
        assert_eq!(normalise(Path::new("../../a")), Path::new("../../a"));
        assert_eq!(normalise(Path::new("a/../../b")), Path::new("../b"));
        assert_eq!(normalise(Path::new("a/./b/../c")), Path::new("a/c"));
        assert_eq!(normalise(Path::new("/../a")), Path::new("/a"));
        assert_eq!(tidy(Path::new("./a/../b")), Path::new("a/../b"));
        assert_eq!(tidy(Path::new(".")), Path::new("."));
    }

    #[test]
    fn a_flag_does_not_own_the_keys_missing_beside_it() {
        let mut l = load(Path::new("cfg/child.toml"), Source::Embedded(FILES)).unwrap();
        let t = Table::from_iter([(
            "c".to_owned(),
            Value::Table(Table::from_iter([("x".into(), Value::Integer(1))])),
        )]);
        l.overlay(t, Path::new("--flag"));
        assert_eq!(l.origin_of("c.x"), Path::new("--flag"));
        assert_eq!(l.origin_of("c.missing"), Path::new("cfg/child.toml"));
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
