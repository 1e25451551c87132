//! Entity tags: the strong tag of a body, the same in every process of one
//! build, and RFC 9110's `If-None-Match` against it.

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
