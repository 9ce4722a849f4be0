//! The one error type of the library.
//!
//! Two kinds, because the command line maps them to two exit statuses:
//! [`Error::Input`] is something the user asked for that is malformed or
//! impossible (exit status 2, reported before any work starts);
//! [`Error::Internal`] is a failure inside the program (exit status 1).

/// An error of the library, with its message ready for a person.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: names what, where, and the allowed range. Exit status 2.
    #[error("{0}")]
    Input(String),
    /// An internal failure, with context. Exit status 1.
    #[error("{0}")]
    Internal(String),
}

impl Error {
    /// Build an input error from anything printable.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }

    /// Build an internal error from anything printable.
    pub fn internal(message: impl Into<String>) -> Self {
        Error::Internal(message.into())
    }

    /// The process exit status the command line uses for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Internal(_) => 1,
        }
    }
}

/// Result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
