//! The page at `/` (README "The page"): three files from `web/`, compiled into the binary, so
//! that it works offline and needs no build step. Every answer carries
//! `Content-Security-Policy: default-src 'self'; frame-ancestors 'none'` (nothing from another
//! origin can load, no inline script or style runs, and no page can frame it) with
//! `X-Frame-Options: DENY` for browsers without `frame-ancestors`, `Cache-Control: no-cache` with an ETag of the content (a
//! reload revalidates: 304 when unchanged), and `X-Content-Type-Options: nosniff`.

use std::sync::OnceLock;

use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

/// The page's files: (path, media type, content).
pub const ASSETS: [(&str, &str, &str); 3] = [
    ("/", "text/html; charset=utf-8", include_str!("../../web/index.html")),
    ("/app.js", "text/javascript; charset=utf-8", include_str!("../../web/app.js")),
    ("/app.css", "text/css; charset=utf-8", include_str!("../../web/app.css")),
];

/// The policy of every page answer (and of every HTML or SVG answer of the API).
pub const CSP: &str = "default-src 'self'; frame-ancestors 'none'";

/// Sets the policy and `X-Frame-Options: DENY` on `h` (an answer a browser may render).
pub(crate) fn protect(h: &mut HeaderMap) {
    h.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(CSP));
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
}

/// FNV-1a, 64 bits: a content hash for the ETag (not a security measure).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

fn etags() -> &'static [String; 3] {
    static TAGS: OnceLock<[String; 3]> = OnceLock::new();
    TAGS.get_or_init(|| std::array::from_fn(|i| format!("\"{:016x}\"", fnv1a(ASSETS[i].2))))
}

/// The answer for the page file at `path` (one of [`ASSETS`]).
pub(crate) fn asset(path: &str, headers: &HeaderMap) -> Response {
    let Some(i) = ASSETS.iter().position(|a| a.0 == path) else {
        return StatusCode::NOT_FOUND.into_response();
    };
    let (_, media, body) = ASSETS[i];
    let tag = &etags()[i];
    let fresh = headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .any(|v| v.split(',').any(|t| t.trim() == tag || t.trim() == "*"));
    let mut res = if fresh { StatusCode::NOT_MODIFIED.into_response() } else { body.into_response() };
    let h = res.headers_mut();
    if !fresh {
        h.insert(header::CONTENT_TYPE, HeaderValue::from_static(media));
    }
    protect(h);
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    if let Ok(v) = HeaderValue::from_str(tag) {
        h.insert(header::ETAG, v);
    }
    res
}
