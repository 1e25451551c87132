//! How people take part in a scenario (docs/api.md, Running a study):
//! what they read and agree to, how many may join and until when, when an
//! idle session counts as abandoned, where a finished one sends them, and
//! how the page treats them. Each field of a scenario request that sets one
//! is read here, with an error at its pointer.

use percent_encoding::{utf8_percent_encode, AsciiSet, NON_ALPHANUMERIC};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use time::format_description::well_known::Rfc3339;
use time::OffsetDateTime;

use implicit_goals_core::FieldError;

/// The longest `intro` and `consent` texts, in characters.
pub const MAX_TEXT_CHARS: usize = 4000;

/// Seconds without an answer after which a session is abandoned, unless a
/// scenario says otherwise: a day.
pub const DEFAULT_ABANDON_AFTER_SECS: u64 = 86_400;

/// The longest `abandon_after`: ten years.
const MAX_ABANDON_AFTER_SECS: u64 = 10 * 365 * 86_400;

/// Joins per minute with one join key, unless a scenario says otherwise.
pub const DEFAULT_JOINS_PER_MINUTE: u32 = 600;

/// Most names in `record_parameters`: with the platforms' own four, a
/// session's attributes stay within their 16.
pub const MAX_RECORDED: usize = 12;

/// The recruitment platforms' parameters that are always recorded:
/// Prolific's study and session, MTurk's assignment and HIT.
pub const PLATFORM_PARAMETERS: [&str; 4] = ["STUDY_ID", "SESSION_ID", "assignmentId", "hitId"];

/// A scenario's rules of taking part, as its request gave them (absent
/// fields take their defaults when read).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Participation {
    /// What a participant reads first.
    pub intro: Option<String>,
    /// What a participant agrees to by joining.
    pub consent: Option<String>,
    /// Seconds without an answer after which a session is abandoned.
    pub abandon_after: Option<u64>,
    /// Where a finished session sends its participant.
    pub completion: Option<Completion>,
    /// Most sessions it takes.
    pub max_sessions: Option<u64>,
    /// RFC 3339: when it stops taking joins.
    pub closes_at: Option<String>,
    /// Joins per minute with one join key.
    pub joins_per_minute: Option<u32>,
    /// RFC 3339: when it is deleted with all its sessions.
    pub expires_at: Option<String>,
    /// Names of the recruitment platform's parameters the page records.
    pub record_parameters: Option<Vec<String>>,
    /// Whether the participant's page draws the task (the robot's model).
    pub show_drawing: Option<bool>,
}

/// Where a finished session sends its participant: a URL template (with
/// `{participant}` and `{session}`) and a code.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Completion {
    /// The URL template.
    #[serde(default)]
    pub url: Option<String>,
    /// The code, 1..=64 characters.
    #[serde(default)]
    pub code: Option<String>,
}

/// The fields of a scenario request that [`Participation`] reads.
pub const FIELDS: [&str; 10] = [
    "intro",
    "consent",
    "abandon_after",
    "completion",
    "max_sessions",
    "closes_at",
    "joins_per_minute",
    "expires_at",
    "record_parameters",
    "show_drawing",
];

/// Milliseconds since the Unix epoch of an RFC 3339 time.
pub fn millis_of(text: &str) -> Option<i64> {
    let time = OffsetDateTime::parse(text, &Rfc3339).ok()?;
    i64::try_from(time.unix_timestamp_nanos() / 1_000_000).ok()
}

fn text(value: &Value, max: usize) -> Option<String> {
    value
        .as_str()
        .filter(|t| (1..=max).contains(&t.chars().count()))
        .map(str::to_owned)
}

fn integer(value: &Value, range: std::ops::RangeInclusive<u64>) -> Option<u64> {
    value.as_u64().filter(|n| range.contains(n))
}

fn time(value: &Value) -> Option<String> {
    value
        .as_str()
        .filter(|t| millis_of(t).is_some())
        .map(str::to_owned)
}

/// A completion URL template: http(s), at most 2,000 characters.
fn url(value: &str) -> bool {
    let lower = value.to_ascii_lowercase();
    value.chars().count() <= 2000
        && (lower.starts_with("https://") || lower.starts_with("http://"))
        && !value.chars().any(char::is_whitespace)
}

fn completion(value: &Value, errors: &mut Vec<FieldError>) -> Option<Completion> {
    let Ok(completion) = serde_json::from_value::<Completion>(value.clone()) else {
        errors.push(FieldError::new(
            "/completion",
            "completion is an object with `url` (a URL template) and `code`, either or both",
        ));
        return None;
    };
    let before = errors.len();
    if completion.url.is_none() && completion.code.is_none() {
        errors.push(FieldError::new(
            "/completion",
            "completion gives `url`, `code` or both",
        ));
    }
    if completion.url.as_deref().is_some_and(|u| !url(u)) {
        errors.push(FieldError::new(
            "/completion/url",
            "url is an http or https address of at most 2000 characters, without spaces; \
             {participant} and {session} are replaced in it",
        ));
    }
    let bad_code = |c: &String| !(1..=64).contains(&c.chars().count());
    if completion.code.as_ref().is_some_and(bad_code) {
        errors.push(FieldError::new(
            "/completion/code",
            "code is a string of 1 to 64 characters",
        ));
    }
    (errors.len() == before).then_some(completion)
}

fn parameters(value: &Value) -> Option<Vec<String>> {
    let names = value.as_array()?;
    if names.len() > MAX_RECORDED {
        return None;
    }
    names.iter().map(|name| text(name, 64)).collect()
}

impl Participation {
    /// Reads `field` (one of [`FIELDS`]) of a scenario request, or notes
    /// the error at its pointer.
    pub fn read(&mut self, field: &str, value: &Value, errors: &mut Vec<FieldError>) {
        let pointer = format!("/{field}");
        let mut wrong = |message: String| errors.push(FieldError::new(pointer.clone(), message));
        match field {
            "intro" | "consent" => match text(value, MAX_TEXT_CHARS) {
                Some(t) if field == "intro" => self.intro = Some(t),
                Some(t) => self.consent = Some(t),
                None => wrong(format!(
                    "{field} is a text of 1 to {MAX_TEXT_CHARS} characters"
                )),
            },
            "abandon_after" => match integer(value, 1..=MAX_ABANDON_AFTER_SECS) {
                Some(n) => self.abandon_after = Some(n),
                None => wrong(format!(
                    "abandon_after is a number of seconds, an integer from 1 to \
                     {MAX_ABANDON_AFTER_SECS}"
                )),
            },
            "completion" => self.completion = completion(value, errors),
            "max_sessions" => match integer(value, 1..=1_000_000_000) {
                Some(n) => self.max_sessions = Some(n),
                None => wrong("max_sessions is an integer from 1 to 1000000000".into()),
            },
            "closes_at" | "expires_at" => match time(value) {
                Some(t) if field == "closes_at" => self.closes_at = Some(t),
                Some(t) => self.expires_at = Some(t),
                None => wrong(format!(
                    "{field} is an RFC 3339 time, such as 2027-01-31T18:00:00Z"
                )),
            },
            "joins_per_minute" => match integer(value, 1..=1_000_000) {
                Some(n) => self.joins_per_minute = Some(n as u32),
                None => wrong("joins_per_minute is an integer from 1 to 1000000".into()),
            },
            "show_drawing" => match value.as_bool() {
                Some(shown) => self.show_drawing = Some(shown),
                None => wrong("show_drawing is true or false".into()),
            },
            _ => match parameters(value) {
                Some(names) => self.record_parameters = Some(names),
                None => wrong(format!(
                    "record_parameters is a list of at most {MAX_RECORDED} names of 1 to 64 \
                     characters"
                )),
            },
        }
    }

    /// Seconds without an answer after which a session is abandoned.
    pub fn abandon_after_secs(&self) -> u64 {
        self.abandon_after.unwrap_or(DEFAULT_ABANDON_AFTER_SECS)
    }

    /// Whether the participant's page draws the task.
    pub fn shows_drawing(&self) -> bool {
        self.show_drawing.unwrap_or(false)
    }

    /// Joins per minute with one join key.
    pub fn joins_per_minute(&self) -> u32 {
        self.joins_per_minute.unwrap_or(DEFAULT_JOINS_PER_MINUTE)
    }

    /// When it stops taking joins, in milliseconds since the Unix epoch.
    pub fn closes_at_millis(&self) -> Option<i64> {
        self.closes_at.as_deref().and_then(millis_of)
    }

    /// When it is deleted, in milliseconds since the Unix epoch.
    pub fn expires_at_millis(&self) -> Option<i64> {
        self.expires_at.as_deref().and_then(millis_of)
    }

    /// The attributes of a join: of the platform `parameters` found in the
    /// page's address, those every platform passes on and those the
    /// scenario records, with the join's own `attributes` over them.
    pub fn attributes_of(
        &self,
        parameters: Option<&serde_json::Map<String, Value>>,
        attributes: Option<&serde_json::Map<String, Value>>,
    ) -> Option<serde_json::Map<String, Value>> {
        let recorded = |name: &str| {
            PLATFORM_PARAMETERS.contains(&name)
                || (self.record_parameters.iter().flatten()).any(|n| n == name)
        };
        let mut kept: serde_json::Map<String, Value> = (parameters.into_iter().flatten())
            .filter(|(name, _)| recorded(name))
            .map(|(name, value)| (name.clone(), value.clone()))
            .collect();
        kept.extend(
            attributes
                .into_iter()
                .flatten()
                .map(|(n, v)| (n.clone(), v.clone())),
        );
        (!kept.is_empty() || attributes.is_some()).then_some(kept)
    }
}

/// A completion's URL for one finished session: `{participant}` and
/// `{session}` replaced by their URL-encoded values (an absent participant
/// by nothing).
pub fn completion_url(template: &str, participant: Option<&str>, session: &str) -> String {
    template
        .replace("{participant}", &url_encoded(participant.unwrap_or("")))
        .replace("{session}", &url_encoded(session))
}

/// Everything but RFC 3986's unreserved characters is percent-encoded.
const ENCODED: &AsciiSet = &NON_ALPHANUMERIC
    .remove(b'-')
    .remove(b'.')
    .remove(b'_')
    .remove(b'~');

fn url_encoded(text: &str) -> String {
    utf8_percent_encode(text, ENCODED).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn completion_urls_are_encoded_on_substitution() {
        assert_eq!(
            completion_url(
                "https://x.test/done?cc=C1&p={participant}&s={session}",
                Some("a b&c/ü"),
                "s-1"
            ),
            "https://x.test/done?cc=C1&p=a%20b%26c%2F%C3%BC&s=s-1"
        );
        assert_eq!(
            completion_url("https://x.test/{participant}", None, "s"),
            "https://x.test/"
        );
    }

    #[test]
    fn fields_are_checked_at_their_pointers() {
        let mut rules = Participation::default();
        let mut errors = Vec::new();
        rules.read("abandon_after", &json!(0), &mut errors);
        rules.read("closes_at", &json!("tomorrow"), &mut errors);
        rules.read("completion", &json!({}), &mut errors);
        rules.read("completion", &json!({"url": "ftp://x"}), &mut errors);
        rules.read("record_parameters", &json!(["a", ""]), &mut errors);
        rules.read("show_drawing", &json!("yes"), &mut errors);
        let pointers: Vec<&str> = errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(
            pointers,
            [
                "/abandon_after",
                "/closes_at",
                "/completion",
                "/completion/url",
                "/record_parameters",
                "/show_drawing"
            ]
        );
        rules.read("closes_at", &json!("2027-01-31T18:00:00Z"), &mut errors);
        assert_eq!(rules.closes_at_millis(), Some(1_801_418_400_000));
        assert_eq!(rules.abandon_after_secs(), DEFAULT_ABANDON_AFTER_SECS);
    }
}
