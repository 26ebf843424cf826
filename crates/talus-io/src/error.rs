//! Input errors: every one names the file, the key or line, what is wrong and how to fix it.

use std::fmt;
use std::path::{Path, PathBuf};

/// One problem with the user's input.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file at fault (scene, CSV, ...), or empty for a command-line option.
    pub file: PathBuf,
    /// The key path (`materials.glass.youngs_modulus`), line (`line 12`) or option (`--set`).
    pub location: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl InputError {
    /// A new error.
    pub fn new(file: &Path, location: impl Into<String>, message: impl Into<String>, hint: impl Into<String>) -> Self {
        InputError {
            file: file.to_path_buf(),
            location: location.into(),
            message: message.into(),
            hint: hint.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = self.file.display().to_string();
        match (file.is_empty(), self.location.is_empty()) {
            (false, false) => write!(f, "{}: {}: {}", file, self.location, self.message)?,
            (false, true) => write!(f, "{}: {}", file, self.message)?,
            (true, false) => write!(f, "{}: {}", self.location, self.message)?,
            (true, true) => write!(f, "{}", self.message)?,
        }
        if !self.hint.is_empty() {
            write!(f, "\n  fix: {}", self.hint)?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

/// Several input errors, reported together.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputErrors(pub Vec<InputError>);

impl fmt::Display for InputErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "error: {e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputErrors {}

impl From<InputError> for InputErrors {
    fn from(e: InputError) -> Self {
        InputErrors(vec![e])
    }
}
