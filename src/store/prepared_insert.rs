//! A new session as a store's insert queue holds it: owned, its JSON
//! already encoded, so that it can wait for the next group commit (the
//! insert itself is [`super::tables`]'s).

use super::error::StoreError;
use super::idempotency::IdempotencyKey;
use super::records::{Assignment, NewSession, RowKind, Started};
use crate::clock::now_millis;
use crate::views::status::Status;

/// A session to insert, owned and encoded, so that it can wait in a
/// store's insert queue.
#[derive(Debug)]
pub(super) struct PreparedInsert {
    pub(super) id: String,
    pub(super) created_at: String,
    pub(super) request: String,
    pub(super) warnings: String,
    pub(super) expires_at: Option<i64>,
    pub(super) kind: RowKind,
    pub(super) name: Option<String>,
    pub(super) scenario_id: Option<String>,
    /// Where it starts in each condition of its scenario (one, without a
    /// scenario or conditions); the store takes the assigned one.
    pub(super) starts: Vec<PreparedStart>,
    /// How the store assigns it a condition: none for a scenario of one.
    pub(super) assignment: Option<Assignment>,
    pub(super) participant: Option<String>,
    pub(super) attributes: Option<String>,
    pub(super) consented_at: Option<String>,
    pub(super) secret: Option<String>,
    pub(super) abandon_after: Option<i64>,
    pub(super) abandons_at: Option<i64>,
    pub(super) max_sessions: Option<i64>,
    /// The digest of the key that opens it, and the key's kind.
    pub(super) key_digest: Option<(String, &'static str)>,
    pub(super) capacity: i64,
    /// The idempotency key and the body's hash.
    pub(super) key: Option<(String, String)>,
    /// When it was asked for, in milliseconds since the Unix epoch.
    pub(super) now: i64,
}

/// Where a new session starts in one condition, encoded.
#[derive(Debug)]
pub(super) struct PreparedStart {
    pub(super) condition: Option<String>,
    pub(super) options: String,
    pub(super) status: Status,
    pub(super) prior_version: Option<i64>,
    pub(super) step: Option<String>,
    pub(super) finished_at: Option<String>,
    pub(super) progress: Option<String>,
    /// How a session that starts finished ended, for its tallies.
    pub(super) outcome_kind: Option<&'static str>,
}

impl PreparedStart {
    fn of(
        new: &NewSession<'_>,
        condition: Option<&str>,
        start: Option<&Started<'_>>,
    ) -> Result<Self, StoreError> {
        let created_at = new.created_at;
        Ok(PreparedStart {
            condition: condition.map(str::to_owned),
            options: json_text(start.map_or(new.options, |s| s.options))?,
            status: start.map_or(Status::Queued, |s| s.status),
            prior_version: start.map(|s| s.prior_version),
            step: start.map(|s| json_text(s.step)).transpose()?,
            finished_at: start
                .filter(|s| s.status == Status::Finished)
                .map(|_| created_at.to_owned()),
            progress: start
                .and_then(|s| s.progress)
                .map(|p| json_text(&p))
                .transpose()?,
            outcome_kind: start
                .filter(|s| s.status == Status::Finished)
                .and_then(|s| super::tallies::outcome_kind(s.step)),
        })
    }
}

/// A value's JSON text, to bind to a JSON column.
pub(super) fn json_text<T: serde::Serialize + ?Sized>(value: &T) -> Result<String, StoreError> {
    Ok(serde_json::to_string(value)?)
}

impl PreparedInsert {
    pub(super) fn of(
        new: &NewSession<'_>,
        capacity: usize,
        key: Option<&IdempotencyKey<'_>>,
    ) -> Result<Self, StoreError> {
        let starts = match &new.of_scenario {
            None => vec![PreparedStart::of(new, None, None)?],
            Some(of) => (of.conditions.iter().enumerate())
                .map(|(i, name)| {
                    let start = of.starts.as_ref().and_then(|s| s.get(i));
                    PreparedStart::of(new, Some(name), start)
                })
                .collect::<Result<_, _>>()?,
        };
        Ok(PreparedInsert {
            id: new.id.to_owned(),
            created_at: new.created_at.to_owned(),
            request: new.request.to_owned(),
            warnings: json_text(new.warnings)?,
            expires_at: new.expires_at,
            kind: new.kind,
            name: new.name.map(str::to_owned),
            scenario_id: new.of_scenario.as_ref().map(|o| o.scenario_id.to_owned()),
            starts,
            assignment: new.of_scenario.as_ref().and_then(|o| o.assignment.clone()),
            participant: new.joined.participant.map(str::to_owned),
            attributes: new.joined.attributes.map(json_text).transpose()?,
            consented_at: new.joined.consented_at.map(str::to_owned),
            secret: new.secret.map(str::to_owned),
            abandon_after: new.joined.abandon_after,
            abandons_at: (new.joined.abandon_after).map(|after| now_millis().saturating_add(after)),
            max_sessions: new.joined.max_sessions,
            key_digest: new.key.map(|k| (k.digest.to_owned(), k.kind.as_str())),
            capacity: i64::try_from(capacity).unwrap_or(i64::MAX),
            key: key.map(|k| (k.key.to_owned(), k.body_hash.to_owned())),
            now: now_millis(),
        })
    }
}
