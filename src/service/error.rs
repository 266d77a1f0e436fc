//! The service's one error type and its two renderings: RFC 9457 `application/problem+json`
//! for HTTP and a `tonic::Status` (with a google.rpc.BadRequest naming the field) for gRPC.
//! This is the only place that chooses HTTP statuses and gRPC codes.

use std::time::Duration;

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use tonic::Code;
use tonic_types::{ErrorDetails, StatusExt};

use crate::api::{ApiError, ErrorKind};

/// Media type of HTTP error bodies.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Why a request failed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ServiceError {
    /// The library's verdict: invalid input, unknown robot, or an infeasible request.
    Api(ApiError),
    /// The body, the message or the sample count is over the server's limit.
    TooLarge {
        /// Field concerned ("" for the body as a whole).
        field: String,
        /// Explanation, naming the limit.
        message: String,
    },
    /// The per-request time budget (or the client's deadline) ran out.
    Timeout(Duration),
    /// Too many requests are admitted already.
    Overloaded,
    /// The call exists in the contract but is not available in this build.
    Unimplemented(String),
    /// HTTP only: no route at this path.
    NoRoute(String),
    /// HTTP only: the path exists, the method does not.
    MethodNotAllowed(String),
    /// A bug (a panic in a computation). Logged; the client gets a generic message.
    Internal(String),
}

impl From<ApiError> for ServiceError {
    fn from(e: ApiError) -> Self {
        Self::Api(e)
    }
}

impl ServiceError {
    /// The field the error concerns ("" when none).
    pub fn field(&self) -> &str {
        match self {
            Self::Api(e) => &e.field,
            Self::TooLarge { field, .. } => field,
            _ => "",
        }
    }

    /// Human-readable text; the same for HTTP `detail` and the gRPC status message, and the same
    /// as the CLI's error line (`FIELD: MESSAGE`).
    pub fn detail(&self) -> String {
        fn with_field(field: &str, message: &str) -> String {
            if field.is_empty() { message.to_string() } else { format!("{field}: {message}") }
        }
        match self {
            Self::Api(e) => with_field(&e.field, &e.message),
            Self::TooLarge { field, message } => with_field(field, message),
            Self::Timeout(d) => format!("the request took longer than its time budget of {} ms", d.as_millis()),
            Self::Overloaded => "the server is at its limit of admitted requests; retry later".to_string(),
            Self::Unimplemented(m) | Self::NoRoute(m) | Self::MethodNotAllowed(m) => m.clone(),
            Self::Internal(_) => "internal error (logged on the server)".to_string(),
        }
    }

    /// HTTP status, problem `type` and `title`.
    pub fn http(&self) -> (StatusCode, &'static str, &'static str) {
        match self {
            Self::Api(e) => match e.kind {
                ErrorKind::NotFound => (StatusCode::NOT_FOUND, "urn:hexaslide:problem:not-found", "Not found"),
                ErrorKind::Infeasible => (
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "urn:hexaslide:problem:infeasible",
                    "The machine cannot do this",
                ),
                _ => (StatusCode::BAD_REQUEST, "urn:hexaslide:problem:invalid-input", "Invalid input"),
            },
            Self::TooLarge { .. } => {
                (StatusCode::PAYLOAD_TOO_LARGE, "urn:hexaslide:problem:too-large", "Request too large")
            }
            Self::Timeout(_) => (StatusCode::GATEWAY_TIMEOUT, "urn:hexaslide:problem:timeout", "Timed out"),
            Self::Overloaded => {
                (StatusCode::SERVICE_UNAVAILABLE, "urn:hexaslide:problem:overloaded", "Overloaded")
            }
            Self::Unimplemented(_) => {
                (StatusCode::NOT_IMPLEMENTED, "urn:hexaslide:problem:unimplemented", "Not implemented")
            }
            Self::NoRoute(_) => (StatusCode::NOT_FOUND, "urn:hexaslide:problem:no-route", "No such route"),
            Self::MethodNotAllowed(_) => (
                StatusCode::METHOD_NOT_ALLOWED,
                "urn:hexaslide:problem:method-not-allowed",
                "Method not allowed",
            ),
            Self::Internal(_) => (StatusCode::INTERNAL_SERVER_ERROR, "about:blank", "Internal error"),
        }
    }

    /// gRPC status code.
    pub fn code(&self) -> Code {
        match self {
            Self::Api(e) => match e.kind {
                ErrorKind::NotFound => Code::NotFound,
                ErrorKind::Infeasible => Code::FailedPrecondition,
                _ => Code::InvalidArgument,
            },
            Self::TooLarge { .. } | Self::Overloaded => Code::ResourceExhausted,
            Self::Timeout(_) => Code::DeadlineExceeded,
            Self::Unimplemented(_) | Self::MethodNotAllowed(_) => Code::Unimplemented,
            Self::NoRoute(_) => Code::NotFound,
            Self::Internal(_) => Code::Internal,
        }
    }

    /// The problem document (RFC 9457) with the extension member `field`.
    pub fn problem(&self) -> serde_json::Value {
        let (status, kind, title) = self.http();
        serde_json::json!({
            "type": kind,
            "title": title,
            "status": status.as_u16(),
            "detail": self.detail(),
            "field": self.field(),
        })
    }

    /// As a gRPC status; a field, when there is one, also comes as a google.rpc.BadRequest
    /// field violation.
    pub fn to_status(&self) -> tonic::Status {
        let detail = self.detail();
        if self.field().is_empty() {
            tonic::Status::new(self.code(), detail)
        } else {
            let message = match self {
                Self::Api(e) => e.message.clone(),
                Self::TooLarge { message, .. } => message.clone(),
                _ => detail.clone(),
            };
            tonic::Status::with_error_details(
                self.code(),
                detail,
                ErrorDetails::with_bad_request_violation(self.field(), message),
            )
        }
    }

    /// Records the error class in the log (internal errors at error level).
    pub(crate) fn log(&self) {
        if let Self::Internal(cause) = self {
            tracing::error!(cause = %cause, "internal error");
        }
    }
}

impl IntoResponse for ServiceError {
    fn into_response(self) -> Response {
        self.log();
        let (status, _, _) = self.http();
        let mut body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        body.push(b'\n');
        let mut res = (status, body).into_response();
        res.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if matches!(self, Self::Overloaded) {
            res.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        res
    }
}

impl From<ServiceError> for tonic::Status {
    fn from(e: ServiceError) -> Self {
        e.log();
        e.to_status()
    }
}
