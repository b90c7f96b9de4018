//! What goes wrong loading a configuration, always naming the file (and the key, and the rule).

use std::path::PathBuf;

/// A configuration that cannot be used. Every variant names the file; validation errors also name the
/// key and the rule broken.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read, or is not a file to read (a directory, a FIFO, a device, too
    /// large).
    #[error("{file}: {reason}")]
    Io {
        /// The file.
        file: PathBuf,
        /// Why, in plain words, the OS's reason included once (`cannot read: No such file or
        /// directory (os error 2)`).
        reason: String,
    },
    /// The file is not valid TOML.
    #[error("{file}:{line}:{column}: not valid TOML: {message}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// `extends` forms a cycle.
    #[error("{file}: `extends` forms a cycle: {chain}")]
    ExtendsCycle {
        /// The file that closes the cycle.
        file: PathBuf,
        /// The chain of files, outermost first.
        chain: String,
    },
    /// A key is missing, unknown, of the wrong type, or breaks a rule.
    #[error("{file}: `{key}`: {rule}")]
    Invalid {
        /// The file the key came from (or the file that should hold it).
        file: PathBuf,
        /// Dotted key path from the top of the configuration.
        key: String,
        /// The rule broken, in plain words.
        rule: String,
    },
}

impl ConfigError {
    /// The key at fault, where there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The file at fault.
    pub fn file(&self) -> &std::path::Path {
        match self {
            Self::Io { file, .. }
            | Self::Syntax { file, .. }
            | Self::ExtendsCycle { file, .. }
            | Self::Invalid { file, .. } => file,
        }
    }
}
