//! Session ids: what may name a session, and the `400` for what may not.

use crate::problem::Problem;

/// Longest accepted session id.
const MAX_ID_LEN: usize = 64;

/// Rejects ids that cannot name a session (400); unknown ones are 404 later.
pub(super) fn check_id(id: &str) -> Result<(), Problem> {
    let well_formed = !id.is_empty()
        && id.len() <= MAX_ID_LEN
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if well_formed {
        return Ok(());
    }
    let got = match id.chars().count() {
        0 => "nothing".to_owned(),
        n if n > MAX_ID_LEN => format!("{n} characters"),
        _ => format!("{id:?}"),
    };
    Err(bad_id(&got))
}

/// An id that may name a session or a scenario: checked once, where a
/// request comes in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionId(String);

impl SessionId {
    /// `id`, or the `400` for what cannot name a session.
    pub fn parse(id: &str) -> Result<Self, Problem> {
        check_id(id)?;
        Ok(SessionId(id.to_owned()))
    }

    /// The id.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// The 400 for a session id that is not one; `got` says what came.
pub fn bad_id(got: &str) -> Problem {
    Problem::bad_request(format!(
        "a session id has 1 to {MAX_ID_LEN} characters from [A-Za-z0-9_-], got {got}"
    ))
}
