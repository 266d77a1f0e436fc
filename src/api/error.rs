//! The one error type of the wire layer. The service maps its kinds to HTTP statuses and gRPC
//! codes in one place; the CLI prints it and exits non-zero.

use serde::Serialize;

/// What class of failure an [`ApiError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ErrorKind {
    /// The request is malformed or a value is out of its domain (HTTP 400, INVALID_ARGUMENT).
    InvalidInput,
    /// A named robot does not exist (HTTP 404, NOT_FOUND).
    NotFound,
    /// The request is well-formed but asks for something the machine cannot do, such as an
    /// unreachable pose or a singular one (HTTP 422, FAILED_PRECONDITION).
    Infeasible,
    /// The joints lock under friction: no consistent joint friction exists at this state
    /// (HTTP 422, FAILED_PRECONDITION; details name the joints).
    SelfLocking,
    /// The request is over a cost limit of the caller's, e.g. a G-code program with more moves
    /// than the server takes (HTTP 413, RESOURCE_EXHAUSTED).
    TooLarge,
}

/// An error with the path of the field it concerns (e.g. `samples[3].pose[2]`) and, where one
/// applies, the limit that was broken. An error in a G-code program (field `gcode`) also has
/// its 1-based `line` and `column`, and is shown as `gcode:LINE:COL: MESSAGE`; a planner error
/// about a waypoint of a G-code plan keeps its field and gets the line and column of the block
/// the waypoint came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApiError {
    /// Class of failure.
    pub kind: ErrorKind,
    /// Path of the offending field in the request ("" for the body as a whole).
    pub field: String,
    /// Human-readable explanation, naming the limit where there is one.
    pub message: String,
    /// Structured detail where there is some, e.g. the violations of a rejected plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub details: Option<serde_json::Value>,
    /// G-code: the 1-based program line.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// G-code: the 1-based column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
}

impl core::fmt::Display for ApiError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}: {}", self.location(), self.message)
    }
}

impl std::error::Error for ApiError {}

impl ApiError {
    fn new(kind: ErrorKind, field: String, message: String) -> Self {
        Self { kind, field, message, details: None, line: None, column: None }
    }

    /// Attaches a G-code program position (1-based line and column).
    pub fn at(mut self, line: usize, column: usize) -> Self {
        self.line = Some(line);
        self.column = Some(column);
        self
    }

    /// The field as errors show it: `gcode:LINE:COL` for an error in a G-code program, else
    /// the field path.
    pub fn location(&self) -> String {
        match (self.field.as_str(), self.line, self.column) {
            ("gcode", Some(l), Some(c)) => format!("gcode:{l}:{c}"),
            _ => self.field.clone(),
        }
    }

    /// An invalid-input error.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidInput, field.into(), message.into())
    }

    /// An infeasible-request error.
    pub fn infeasible(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Infeasible, field.into(), message.into())
    }

    /// A self-locking verdict (the details name the joints).
    pub fn self_locking(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ErrorKind::SelfLocking, field.into(), message.into())
    }

    /// A request over a cost limit.
    pub fn too_large(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ErrorKind::TooLarge, field.into(), message.into())
    }

    /// An unknown-robot error.
    pub fn not_found(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ErrorKind::NotFound, field.into(), message.into())
    }

    /// Attaches structured detail.
    pub fn with_details(mut self, details: serde_json::Value) -> Self {
        self.details = Some(details);
        self
    }

    /// Prefixes the field path (`prefix.field`, or `prefix` when the field is empty).
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = if self.field.is_empty() {
            prefix.to_string()
        } else if self.field.starts_with('[') {
            format!("{prefix}{}", self.field)
        } else {
            format!("{prefix}.{}", self.field)
        };
        self
    }
}

impl From<crate::model::ModelError> for ApiError {
    fn from(e: crate::model::ModelError) -> Self {
        let field = e.field().to_string();
        let full = e.to_string();
        let message = full.strip_prefix(&format!("{field}: ")).unwrap_or(&full).to_string();
        if e.is_cross_field() { Self::infeasible(field, message) } else { Self::invalid(field, message) }
    }
}

/// Parses JSON into `T`, reporting the path of the field that failed (e.g.
/// `samples[2].pose: invalid length 5, expected an array of length 6`).
pub fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ApiError> {
    // A fast parser first: sonic-rs (SIMD scanning, correctly rounded numbers; a third
    // faster than serde_json on a bulk request). It reads every negative zero as +0, so a
    // text that holds one goes to serde_json's plain parser instead. Only a request that
    // both refuse is parsed again, by serde_json with path tracking (which costs about a
    // third more), for the path of its error: every error comes from serde_json.
    if !has_negative_zero(text.as_bytes()) {
        if let Ok(v) = sonic_rs::from_str(text) {
            return Ok(v);
        }
    } else if let Ok(v) = serde_json::from_str(text) {
        return Ok(v);
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { String::new() } else { path };
        ApiError::invalid(field, e.into_inner().to_string())
    })?;
    // What the plain parser refused after a whole value: trailing characters.
    de.end().map_err(|e| ApiError::invalid("", e.to_string()))?;
    Ok(value)
}

/// Whether `text` may hold a JSON number whose value is a negative zero (`-0`, `-0.0`,
/// `-0e5`, `-0.000E-3`, ...): a `-0` followed by zeros after the point, an exponent or the
/// end of the number. Inside a string it may be a false alarm, which costs only speed.
pub fn has_negative_zero(text: &[u8]) -> bool {
    memchr::memmem::find_iter(text, b"-0").any(|k| {
        let mut j = k + 2;
        if text.get(j) == Some(&b'.') {
            j += 1;
            while text.get(j) == Some(&b'0') {
                j += 1;
            }
        }
        !matches!(text.get(j), Some(b'1'..=b'9'))
    })
}

/// Parses TOML into `T`, with the same field paths as [`from_json`].
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ApiError> {
    let de = toml::Deserializer::parse(text)
        .map_err(|e| ApiError::invalid("", e.to_string().trim().to_string()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { String::new() } else { path };
        ApiError::invalid(field, e.into_inner().to_string().trim().to_string())
    })
}

/// Every entry of `v` finite, else an error naming `field[i]`.
pub(crate) fn finite_all(field: &str, v: &[f64]) -> Result<(), ApiError> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(ApiError::invalid(
                format!("{field}[{i}]"),
                format!("must be a finite number, got {x}"),
            ));
        }
    }
    Ok(())
}
