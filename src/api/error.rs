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
}

/// An error with the path of the field it concerns (e.g. `samples[3].pose[2]`) and, where one
/// applies, the limit that was broken.
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[error("{field}: {message}")]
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
}

impl ApiError {
    /// An invalid-input error.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::InvalidInput, field: field.into(), message: message.into(), details: None }
    }

    /// An infeasible-request error.
    pub fn infeasible(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::Infeasible, field: field.into(), message: message.into(), details: None }
    }

    /// An unknown-robot error.
    pub fn not_found(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { kind: ErrorKind::NotFound, field: field.into(), message: message.into(), details: None }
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
        Self::invalid(field, message)
    }
}

/// Parses JSON into `T`, reporting the path of the field that failed (e.g.
/// `samples[2].pose: invalid length 5, expected an array of length 6`).
pub fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { String::new() } else { path };
        ApiError::invalid(field, e.into_inner().to_string())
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
