//! The HTTP routes, as one list that the router ([`super::http`]) serves and the API
//! description ([`super::openapi`]) documents: a leaf, so neither depends on the other.

/// Every route the router serves, as (method, path). `/openapi.json` documents exactly these
/// (a test checks both against the live server).
pub const ROUTES: &[(&str, &str)] = &[
    ("POST", "/v1/evaluate"),
    ("POST", "/v1/fk"),
    ("POST", "/v1/plan"),
    ("POST", "/v1/gcode/translate"),
    ("POST", "/v1/capacity"),
    ("POST", "/v1/workspace"),
    ("POST", "/v1/calibrate"),
    ("POST", "/v1/calibration/poses"),
    ("GET", "/v1/robots"),
    ("GET", "/v1/robots/{name}"),
    ("GET", "/openapi.json"),
    ("GET", "/healthz"),
    ("GET", "/readyz"),
    ("GET", "/metrics"),
    ("GET", "/"),
    ("GET", "/app.js"),
    ("GET", "/app.css"),
];

/// The `route` label of a path: its ROUTES template, or "unmatched" (bounded cardinality).
pub(crate) fn route_label(path: &str) -> &'static str {
    for &(_, template) in ROUTES {
        let matches = match template.split_once('{') {
            None => path == template,
            Some((prefix, _)) => {
                path.strip_prefix(prefix).is_some_and(|rest| !rest.is_empty() && !rest.contains('/'))
            }
        };
        if matches {
            return template;
        }
    }
    "unmatched"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn route_labels_are_templates() {
        assert_eq!(route_label("/v1/robots/paper"), "/v1/robots/{name}");
        assert_eq!(route_label("/v1/robots"), "/v1/robots");
        assert_eq!(route_label("/v1/robots/a/b"), "unmatched");
        assert_eq!(route_label("/nope"), "unmatched");
    }
}
