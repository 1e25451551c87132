//! Entity tags: the strong tag of a body, the same in every process of one
//! build, and RFC 9110's `If-None-Match` and `If-Match` against it.

use axum::http::{header, HeaderMap};

/// A strong entity tag of a body: its 64-bit hash by `DefaultHasher::new()`
/// (fixed keys, so the same body gets the same tag in every process of one
/// build), quoted.
pub fn entity_tag(body: &[u8]) -> String {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::hash::DefaultHasher::new();
    body.hash(&mut hasher);
    format!("\"{:016x}\"", hasher.finish())
}

/// The `If-Match` of a request, if it has one.
pub fn if_match(headers: &HeaderMap) -> Option<String> {
    let values: Vec<&str> = (headers.get_all(header::IF_MATCH).iter())
        .filter_map(|value| value.to_str().ok())
        .collect();
    (!values.is_empty()).then(|| values.join(","))
}

/// Whether an `If-Match` list names `tag` (or is `*`): RFC 9110's strong
/// comparison, so a weak tag never matches.
pub fn matches(if_match: &str, tag: &str) -> bool {
    (if_match.split(','))
        .map(str::trim)
        .any(|candidate| candidate == "*" || candidate == tag)
}

/// Whether `If-None-Match` names `tag` (or is `*`): RFC 9110's weak
/// comparison, so `W/"…"` matches too.
pub fn none_match(headers: &HeaderMap, tag: &str) -> bool {
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|value| value.to_str().ok())
        .flat_map(|value| value.split(','))
        .map(|candidate| candidate.trim())
        .any(|candidate| candidate == "*" || candidate.trim_start_matches("W/") == tag)
}
