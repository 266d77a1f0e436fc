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

/// An RFC 9457 problem document, as HTTP error bodies carry it.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Problem {
    /// A URI naming the class: `urn:hexaslide:problem:invalid-input`, `not-found`,
    /// `infeasible`, `self-locking`, `too-large`, `timeout`, `overloaded`, `no-route`,
    /// `method-not-allowed`, `not-acceptable`, `unauthenticated`, `forbidden`, `rate-limited`, `misdirected`,
    /// `unsupported-media-type`, `body-timeout`, or `about:blank`
    /// (internal error).
    #[serde(rename = "type")]
    pub kind: String,
    /// Short summary of the class.
    pub title: String,
    /// The HTTP status.
    pub status: u16,
    /// `FIELD: MESSAGE`, as the CLI prints it (the gRPC status message is the same text).
    pub detail: String,
    /// Path of the offending field in the request (e.g. `samples[0].pose`); "" for the body as
    /// a whole.
    pub field: String,
    /// Structured detail where the library gives some (e.g. the violations of a rejected plan).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub details: Option<serde_json::Value>,
    /// G-code: the 1-based program line of the error (field `gcode`), or of the block a
    /// waypoint named by `field` came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// G-code: the 1-based column.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
}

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
    /// HTTP only: no route at this path.
    NoRoute(String),
    /// HTTP only: the path exists, the method does not.
    MethodNotAllowed(String),
    /// HTTP only: none of the media types the Accept header asks for can be given (406).
    NotAcceptable(String),
    /// No token, or one the server does not know (HTTP 401, UNAUTHENTICATED). The text says
    /// which; it never repeats what the client sent.
    Unauthenticated(String),
    /// A valid token without the scope the call needs (HTTP 403, PERMISSION_DENIED).
    Forbidden {
        /// The token's name.
        token: String,
        /// The scope needed.
        scope: &'static str,
    },
    /// Over `limits.rate_per_s` (HTTP 429 with Retry-After, RESOURCE_EXHAUSTED with a
    /// google.rpc.RetryInfo); the time until the next request is allowed.
    RateLimited(Duration),
    /// HTTP, tokenless mode: a `Host` header that is not a loopback name nor one of
    /// `allowed_hosts` (421); the text names the header and the names served.
    MisdirectedHost(String),
    /// HTTP, tokenless mode: a POST body whose `Content-Type` is not `application/json`
    /// (415); the text names the header.
    UnsupportedMediaType(String),
    /// The body did not arrive within `limits.body_read_timeout_ms` (HTTP 408; gRPC
    /// DEADLINE_EXCEEDED); the limit in ms.
    BodyTimeout(u64),
    /// A bug (a panic in a computation). Logged; the client gets a generic message.
    Internal(String),
}

impl From<ApiError> for ServiceError {
    fn from(e: ApiError) -> Self {
        Self::Api(e)
    }
}

/// Encoding an answer that serde_json refused (a bug).
impl From<serde_json::Error> for ServiceError {
    fn from(e: serde_json::Error) -> Self {
        Self::Internal(format!("encoding the answer: {e}"))
    }
}

impl ServiceError {
    /// The field the error concerns ("" when none).
    pub fn field(&self) -> &str {
        match self {
            Self::Api(e) => &e.field,
            Self::TooLarge { field, .. } => field,
            Self::Unauthenticated(_) | Self::Forbidden { .. } => "authorization",
            Self::MisdirectedHost(_) => "host",
            Self::UnsupportedMediaType(_) => "content-type",
            Self::NotAcceptable(_) => "accept",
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
            Self::Api(e) => with_field(&e.location(), &e.message),
            Self::TooLarge { field, message } => with_field(field, message),
            Self::Timeout(d) => {
                format!("the request took longer than its time budget of {} ms", d.as_millis())
            }
            Self::Overloaded => "the server is at its limit of admitted requests; retry later".to_string(),
            Self::NoRoute(m) | Self::MethodNotAllowed(m) | Self::NotAcceptable(m) => m.clone(),
            Self::Unauthenticated(m) => format!("authorization: {m}"),
            Self::Forbidden { token, scope } => {
                format!(
                    "authorization: the token {token:?} does not have the scope {scope:?} this call needs"
                )
            }
            Self::RateLimited(wait) => format!(
                "over the rate limit (limits.rate_per_s); retry in {} s",
                super::ratelimit::retry_after_secs(*wait)
            ),
            Self::MisdirectedHost(m) => format!("host: {m}"),
            Self::UnsupportedMediaType(m) => format!("content-type: {m}"),
            Self::BodyTimeout(ms) => {
                format!("the request body did not arrive within limits.body_read_timeout_ms ({ms} ms)")
            }
            Self::Internal(_) => "internal error (logged on the server)".to_string(),
        }
    }

    fn api(&self) -> Option<&ApiError> {
        match self {
            Self::Api(e) => Some(e),
            _ => None,
        }
    }

    /// The library's structured detail, if any.
    pub fn details(&self) -> Option<&serde_json::Value> {
        match self {
            Self::Api(e) => e.details.as_ref(),
            _ => None,
        }
    }

    /// HTTP status, problem `type` and `title`.
    pub fn http(&self) -> (StatusCode, &'static str, &'static str) {
        match self {
            Self::Api(e) => match e.kind {
                ErrorKind::NotFound => {
                    (StatusCode::NOT_FOUND, "urn:hexaslide:problem:not-found", "Not found")
                }
                ErrorKind::Infeasible => (
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "urn:hexaslide:problem:infeasible",
                    "The machine cannot do this",
                ),
                ErrorKind::SelfLocking => (
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "urn:hexaslide:problem:self-locking",
                    "The joints lock under friction",
                ),
                ErrorKind::TooLarge => {
                    (StatusCode::PAYLOAD_TOO_LARGE, "urn:hexaslide:problem:too-large", "Request too large")
                }
                _ => (StatusCode::BAD_REQUEST, "urn:hexaslide:problem:invalid-input", "Invalid input"),
            },
            Self::TooLarge { .. } => {
                (StatusCode::PAYLOAD_TOO_LARGE, "urn:hexaslide:problem:too-large", "Request too large")
            }
            Self::Timeout(_) => (StatusCode::GATEWAY_TIMEOUT, "urn:hexaslide:problem:timeout", "Timed out"),
            Self::Overloaded => {
                (StatusCode::SERVICE_UNAVAILABLE, "urn:hexaslide:problem:overloaded", "Overloaded")
            }
            Self::NoRoute(_) => (StatusCode::NOT_FOUND, "urn:hexaslide:problem:no-route", "No such route"),
            Self::MethodNotAllowed(_) => (
                StatusCode::METHOD_NOT_ALLOWED,
                "urn:hexaslide:problem:method-not-allowed",
                "Method not allowed",
            ),
            Self::NotAcceptable(_) => {
                (StatusCode::NOT_ACCEPTABLE, "urn:hexaslide:problem:not-acceptable", "Not acceptable")
            }
            Self::Unauthenticated(_) => {
                (StatusCode::UNAUTHORIZED, "urn:hexaslide:problem:unauthenticated", "Unauthenticated")
            }
            Self::Forbidden { .. } => (StatusCode::FORBIDDEN, "urn:hexaslide:problem:forbidden", "Forbidden"),
            Self::RateLimited(_) => {
                (StatusCode::TOO_MANY_REQUESTS, "urn:hexaslide:problem:rate-limited", "Too many requests")
            }
            Self::MisdirectedHost(_) => {
                (StatusCode::MISDIRECTED_REQUEST, "urn:hexaslide:problem:misdirected", "Host not served")
            }
            Self::UnsupportedMediaType(_) => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "urn:hexaslide:problem:unsupported-media-type",
                "Unsupported media type",
            ),
            Self::BodyTimeout(_) => {
                (StatusCode::REQUEST_TIMEOUT, "urn:hexaslide:problem:body-timeout", "Body too slow")
            }
            Self::Internal(_) => (StatusCode::INTERNAL_SERVER_ERROR, "about:blank", "Internal error"),
        }
    }

    /// gRPC status code.
    pub fn code(&self) -> Code {
        match self {
            Self::Api(e) => match e.kind {
                ErrorKind::NotFound => Code::NotFound,
                ErrorKind::Infeasible | ErrorKind::SelfLocking => Code::FailedPrecondition,
                ErrorKind::TooLarge => Code::ResourceExhausted,
                _ => Code::InvalidArgument,
            },
            Self::TooLarge { .. } | Self::Overloaded | Self::RateLimited(_) => Code::ResourceExhausted,
            Self::Unauthenticated(_) => Code::Unauthenticated,
            Self::Forbidden { .. } => Code::PermissionDenied,
            Self::Timeout(_) | Self::BodyTimeout(_) => Code::DeadlineExceeded,
            Self::MisdirectedHost(_) | Self::UnsupportedMediaType(_) => Code::InvalidArgument,
            Self::MethodNotAllowed(_) => Code::Unimplemented,
            Self::NotAcceptable(_) => Code::InvalidArgument,
            Self::NoRoute(_) => Code::NotFound,
            Self::Internal(_) => Code::Internal,
        }
    }

    /// The problem document (RFC 9457) with the extension member `field`.
    pub fn problem(&self) -> Problem {
        let (status, kind, title) = self.http();
        Problem {
            kind: kind.to_string(),
            title: title.to_string(),
            status: status.as_u16(),
            detail: self.detail(),
            field: self.field().to_string(),
            details: self.details().cloned(),
            line: self.api().and_then(|e| e.line),
            column: self.api().and_then(|e| e.column),
        }
    }

    /// The error class as a gRPC ErrorInfo reason: the problem type's last part in upper
    /// case (`INVALID_INPUT`, `SELF_LOCKING`, `TOO_LARGE`, `OVERLOADED`, ...; `INTERNAL` for
    /// an internal error).
    pub fn reason(&self) -> String {
        let (_, kind, _) = self.http();
        match kind.rsplit(':').next() {
            Some(last) if kind.starts_with("urn:") => last.replace('-', "_").to_uppercase(),
            _ => "INTERNAL".to_string(),
        }
    }

    /// As a gRPC status. It always carries a google.rpc.ErrorInfo (domain "hexaslide", reason
    /// [`ServiceError::reason`], and metadata key "details" with the structured detail's JSON
    /// where there is one); a field, when there is one, also comes as a google.rpc.BadRequest
    /// field violation, and a rate limit as a google.rpc.RetryInfo.
    pub fn to_status(&self) -> tonic::Status {
        let detail = self.detail();
        let mut details = ErrorDetails::new();
        if let Self::RateLimited(wait) = self {
            details.set_retry_info(Some(*wait));
        }
        if !self.field().is_empty() {
            let message = match self {
                Self::Api(e) => e.message.clone(),
                Self::TooLarge { message, .. } => message.clone(),
                _ => detail.clone(),
            };
            // A G-code error names its place: `gcode:LINE:COL`.
            let field = self.api().map_or_else(|| self.field().to_string(), ApiError::location);
            details.add_bad_request_violation(field, message);
        }
        let metadata = match self.details() {
            Some(d) => std::collections::HashMap::from([("details".to_string(), d.to_string())]),
            None => std::collections::HashMap::new(),
        };
        details.set_error_info(self.reason(), "hexaslide", metadata);
        tonic::Status::with_error_details(self.code(), detail, details)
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
        let h = res.headers_mut();
        match &self {
            Self::Overloaded => {
                h.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
            }
            Self::RateLimited(wait) => {
                h.insert(header::RETRY_AFTER, HeaderValue::from(super::ratelimit::retry_after_secs(*wait)));
            }
            // RFC 6750 §3: the challenge; `error` only when a token was sent.
            Self::Unauthenticated(m) => {
                let v = if m.starts_with("missing") {
                    "Bearer realm=\"hexaslide\"".to_string()
                } else {
                    "Bearer realm=\"hexaslide\", error=\"invalid_token\"".to_string()
                };
                h.insert(header::WWW_AUTHENTICATE, HeaderValue::from_str(&v).expect("ASCII"));
            }
            Self::Forbidden { scope, .. } => {
                let v =
                    format!("Bearer realm=\"hexaslide\", error=\"insufficient_scope\", scope=\"{scope}\"");
                h.insert(header::WWW_AUTHENTICATE, HeaderValue::from_str(&v).expect("ASCII"));
            }
            _ => {}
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_details_reach_both_renderings() {
        let e = ServiceError::Api(
            ApiError::infeasible("waypoints", "limits broken")
                .with_details(serde_json::json!([{"kind": "force"}])),
        );
        let p = e.problem();
        assert_eq!((p.status, p.details.clone()), (422, Some(serde_json::json!([{"kind": "force"}]))));
        let st = e.to_status();
        assert_eq!((st.code(), st.message()), (Code::FailedPrecondition, "waypoints: limits broken"));
        let info = st.get_error_details().error_info().cloned().expect("an ErrorInfo");
        assert_eq!(
            (info.reason.as_str(), info.metadata["details"].as_str()),
            ("INFEASIBLE", r#"[{"kind":"force"}]"#)
        );
        // Without details the problem has no `details` member.
        let plain = serde_json::to_value(ServiceError::Overloaded.problem()).unwrap();
        assert!(plain.get("details").is_none());
    }
}
