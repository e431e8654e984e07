//! The library's error: what went wrong, as an [`ErrorKind`] a caller can act
//! on, and a message that names the file, the field or the limit, with the
//! steps it happened in ([`Context`], outermost first).
//!
//! Every fallible function of `scarab_host` returns [`Result`]. Nothing here
//! prints: the binary (or a companion application) decides what the user
//! sees. [`Error`] is a `std::error::Error`, so `?` carries it into `anyhow`
//! or a `Box<dyn Error>` in an application.

use std::fmt;

/// What kind of failure an [`Error`] is, for a caller that handles some of
/// them (asks for another file, relaxes an option, reports a refusal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Reading or writing a file, a pipe or a link failed (the system's
    /// reason is in the message).
    Io,
    /// A file's contents are not the format they claim (GeoTIFF, TOML,
    /// GeoJSON, plan.json, a postcard blob): the message says where.
    Format,
    /// A value or an option outside what is accepted, or a request that
    /// cannot be met on this scenario: the message names the field and the
    /// limit.
    Invalid,
    /// A bound on the work was reached (parts of a field, sorties, items,
    /// sizes from outside): the message names the bound.
    Limit,
    /// The safety rules refuse a plan or a mission (the export's gate, an
    /// unsafe record).
    Refused,
}

/// A failure of the library: its [`ErrorKind`] and a message with the steps
/// it happened in.
pub struct Error {
    kind: ErrorKind,
    /// The steps, outermost first.
    context: Vec<String>,
    cause: Cause,
}

/// What the error is at its root.
enum Cause {
    /// Said in words here.
    Message(String),
    /// Another crate's error (or one of this crate's typed ones), kept so a
    /// caller can look at it with [`Error::downcast_ref`].
    Source(Box<dyn std::error::Error + Send + Sync + 'static>),
}

/// `std::result::Result` with [`Error`] as its default error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error of `kind` said in words.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            context: Vec::new(),
            cause: Cause::Message(message.into()),
        }
    }

    /// An [`ErrorKind::Invalid`] error: a value, an option or a request that
    /// is not accepted.
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Invalid, message)
    }

    /// An error of `kind` whose root is another error, kept for
    /// [`Error::downcast_ref`].
    pub fn from_source(kind: ErrorKind, e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self {
            kind,
            context: Vec::new(),
            cause: Cause::Source(Box::new(e)),
        }
    }

    /// What kind of failure this is.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }

    /// The same error inside one more step (said first when printed).
    pub fn context(mut self, step: impl fmt::Display) -> Self {
        self.context.insert(0, step.to_string());
        self
    }

    /// The root error if it is a `T` (one kept by [`Error::from_source`] or a
    /// conversion).
    pub fn downcast_ref<T: std::error::Error + 'static>(&self) -> Option<&T> {
        match &self.cause {
            Cause::Source(e) => e.downcast_ref::<T>(),
            Cause::Message(_) => None,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.context {
            write!(f, "{c}: ")?;
        }
        match &self.cause {
            Cause::Message(m) => f.write_str(m),
            Cause::Source(e) => write!(f, "{e}"),
        }
    }
}

impl fmt::Debug for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}: {self}", self.kind)
    }
}

// The message already says the root cause: `source` stays `None` so a
// printer that walks the chain (anyhow's `{:#}`) does not say it twice.
impl std::error::Error for Error {}

/// Adds a step to the error of a `Result` (or turns an `Option`'s `None`
/// into an [`ErrorKind::Invalid`] error), as the message a user reads.
pub trait Context<T> {
    /// The error inside the step `c`.
    fn context<C: fmt::Display>(self, c: C) -> Result<T>;
    /// The error inside the step `f()` makes (made only on failure).
    fn with_context<C: fmt::Display, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context<C: fmt::Display>(self, c: C) -> Result<T> {
        self.map_err(|e| e.into().context(c))
    }
    fn with_context<C: fmt::Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

impl<T> Context<T> for Option<T> {
    fn context<C: fmt::Display>(self, c: C) -> Result<T> {
        self.ok_or_else(|| Error::invalid(c.to_string()))
    }
    fn with_context<C: fmt::Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.ok_or_else(|| Error::invalid(f().to_string()))
    }
}

/// Other crates' errors, each as the kind it is.
macro_rules! kinds {
    ($($t:ty => $k:ident),* $(,)?) => {
        $(impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Error::from_source(ErrorKind::$k, e)
            }
        })*
    };
}

kinds! {
    std::io::Error => Io,
    std::fmt::Error => Io,
    serde_json::Error => Format,
    toml::de::Error => Format,
    geojson::Error => Format,
    postcard::Error => Format,
    tiff::TiffError => Format,
    png::EncodingError => Io,
    std::num::ParseIntError => Format,
    std::num::ParseFloatError => Format,
    std::str::Utf8Error => Format,
    std::string::FromUtf8Error => Format,
    std::num::TryFromIntError => Limit,
    roxmltree::Error => Format,
    scarab_core::terrain::TerrainError => Invalid,
    scarab_core::scenario::ScenarioError => Invalid,
    scarab_core::blob::BlobError => Format,
    scarab_core::optim::OptimError => Invalid,
    scarab_core::coverage::CoverError => Invalid,
}

/// Returns an error made with `format!`'s arguments: of the kind named first
/// (`bail!(Limit, "...")`), else [`ErrorKind::Invalid`].
macro_rules! bail {
    (Limit, $($t:tt)*) => {
        return Err($crate::error::Error::new($crate::error::ErrorKind::Limit, format!($($t)*)))
    };
    (Refused, $($t:tt)*) => {
        return Err($crate::error::Error::new($crate::error::ErrorKind::Refused, format!($($t)*)))
    };
    ($($t:tt)*) => {
        return Err($crate::error::Error::invalid(format!($($t)*)))
    };
}
pub(crate) use bail;

/// An [`ErrorKind::Invalid`] error made with `format!`'s arguments.
macro_rules! err {
    ($($t:tt)*) => {
        $crate::error::Error::invalid(format!($($t)*))
    };
}
pub(crate) use err;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_said_outermost_first_and_the_kind_is_kept() {
        let e: Result<()> = Err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            "no such file",
        ))
        .context("reading a.tif")
        .context("loading the scenario");
        let e = e.unwrap_err();
        assert_eq!(
            e.to_string(),
            "loading the scenario: reading a.tif: no such file"
        );
        assert_eq!(e.kind(), ErrorKind::Io);
        assert!(e.downcast_ref::<std::io::Error>().is_some());
        let none: Option<u8> = None;
        let e = none.context("no `cell` given").unwrap_err();
        assert_eq!(
            (e.kind(), e.to_string().as_str()),
            (ErrorKind::Invalid, "no `cell` given")
        );
    }

    #[test]
    fn bail_makes_an_invalid_error_with_the_message() {
        fn f(x: f64) -> Result<()> {
            if x.is_nan() {
                bail!("`speed` is {x}: not a number");
            }
            Ok(())
        }
        let e = f(f64::NAN).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Invalid);
        assert_eq!(e.to_string(), "`speed` is NaN: not a number");
        assert!(f(1.0).is_ok());
        let g = || -> Result<()> { bail!(Limit, "{} parts: at most {}", 501, 500) };
        let e = g().unwrap_err();
        assert_eq!(
            (e.kind(), e.to_string().as_str()),
            (ErrorKind::Limit, "501 parts: at most 500")
        );
    }
}
