//! Errors: each one a single line that names the file, the place in it and
//! what was expected.

use std::fmt;
use std::path::{Path, PathBuf};

/// Why a scene, mesh or texture could not be used.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file that could not be read, or whose contents are wrong.
    #[error("{}", one_line(path, *line, message))]
    Input {
        /// The file the input came from.
        path: PathBuf,
        /// 1-based line (and so the place) in the file, where known.
        line: Option<usize>,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// A request that cannot be met whatever the files say (an absurd size).
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// An error in the input file `path`.
    pub fn input(path: &Path, message: impl fmt::Display) -> Error {
        Error::Input { path: path.to_owned(), line: None, message: message.to_string() }
    }

    /// An error at line `line` (from 1) of `path`.
    pub fn at_line(path: &Path, line: usize, message: impl fmt::Display) -> Error {
        Error::Input { path: path.to_owned(), line: Some(line), message: message.to_string() }
    }

    /// The same error, saying which file referred to the one at fault
    /// (`… (object 2 of scene.toml)`).
    pub fn named_by(self, by: &str) -> Error {
        match self {
            Error::Input { path, line, message } => Error::Input { path, line, message: format!("{message} ({by})") },
            Error::Invalid(m) => Error::Invalid(format!("{m} ({by})")),
        }
    }
}

fn one_line(path: &Path, line: Option<usize>, message: &str) -> String {
    // Messages from other crates can span lines; an error here is one line.
    let message: String = message.split('\n').map(str::trim).filter(|s| !s.is_empty()).collect::<Vec<_>>().join(" ");
    match line {
        Some(l) => format!("{}:{}: {}", path.display(), l, message),
        None => format!("{}: {}", path.display(), message),
    }
}

/// phong's results: [`Error`] for bad input.
pub type Result<T> = std::result::Result<T, Error>;
