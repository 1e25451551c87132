//! Who may do what (docs/api.md, Keys): the operator (the `--api-token`,
//! or anyone on a loopback address when the service has none), a
//! scenario's join key (its join view and joining it) and a session key
//! (that session only). A key is looked up by its digest, never by a scan,
//! and kept for the next request ([`crate::key_cache`]).

use crate::key_cache::Opens;
use crate::keys::{self, IssuedKey};
use crate::problem::Problem;
use crate::state::AppState;
use crate::store::records::KeyKind;

/// Who a request comes from, by the key it carries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Access {
    /// The operator: everything.
    Operator,
    /// The holder of this scenario's join key.
    Join(String),
    /// The holder of this session's key.
    Session(String),
}

/// What an operation needs of who asks.
#[derive(Debug, Clone, Copy)]
pub enum Needs<'a> {
    /// The operator.
    Operator,
    /// This session's key (or the operator).
    Session(&'a str),
    /// This scenario's join key (or the operator): its join view.
    JoinView(&'a str),
    /// This session's key (or the operator), to draw its task: the
    /// operation then checks that its scenario shows the drawing
    /// ([`may_draw`]).
    Drawing(&'a str),
    /// Any join key (or the operator): creating a session, whose body
    /// names the scenario ([`may_start`] checks it).
    Join,
}

/// Who a request with `bearer` (the key of `Authorization: Bearer`, none
/// without the header) comes from: `401` for no key where the service has
/// a token, or for a key that opens nothing.
pub async fn resolve(state: &AppState, bearer: Option<&str>) -> Result<Access, Problem> {
    let token = state.settings.api_token.as_deref();
    let Some(given) = bearer else {
        return match token {
            // Without a token the service listens on loopback only.
            None => Ok(Access::Operator),
            Some(_) => Err(Problem::unauthorized(
                "this service needs a key: send `Authorization: Bearer <key>` with the \
                 operator's token (every route), a scenario's join key (its join view and \
                 joining it) or a session key (that session)",
            )),
        };
    };
    if token.is_some_and(|token| keys::is_token(given, token)) {
        return Ok(Access::Operator);
    }
    let digest = keys::digest(given);
    let opens = match state.keys.get(&digest) {
        Some(opens) => Some(opens),
        None => {
            let found = state.store.access(&digest).await?;
            let opens = found.map(|row| match row.kind {
                KeyKind::Join => Opens::Join(row.session_id),
                KeyKind::Session => Opens::Session(row.session_id),
            });
            if let Some(opens) = &opens {
                state.keys.keep(&digest, opens.clone());
            }
            opens
        }
    };
    match opens {
        Some(Opens::Join(scenario)) => Ok(Access::Join(scenario)),
        Some(Opens::Session(session)) => Ok(Access::Session(session)),
        None => Err(Problem::unauthorized(
            "this key opens nothing here: it is not the operator's token, nor a scenario's \
             current join key (a replaced one stops working), nor the key of a session that \
             still exists",
        )),
    }
}

/// `Ok` when `access` may do what `needs` says, else the `403` that says
/// what its key is for.
pub fn permit(access: &Access, needs: Needs<'_>) -> Result<(), Problem> {
    match (access, needs) {
        (Access::Operator, _) => Ok(()),
        (Access::Session(own), Needs::Session(id) | Needs::Drawing(id)) if own == id => Ok(()),
        (Access::Join(own), Needs::JoinView(id)) if own == id => Ok(()),
        (Access::Join(_), Needs::Join) => Ok(()),
        (other, _) => Err(refusal(other)),
    }
}

/// `Ok` when `access` may start a session of `scenario` (`None`: a
/// session of its own models, the operator's only).
pub fn may_start(access: &Access, scenario: Option<&str>) -> Result<(), Problem> {
    match (access, scenario) {
        (Access::Operator, _) => Ok(()),
        (Access::Join(own), Some(id)) if own == id => Ok(()),
        (other, _) => Err(refusal(other)),
    }
}

/// `Ok` when `access` may read the models of a session of a scenario
/// whose rules say `shows_drawing`: the operator always, its session key
/// only when the scenario draws the task for its participants.
pub fn may_draw(access: &Access, shows_drawing: bool) -> Result<(), Problem> {
    match access {
        Access::Session(_) if !shows_drawing => Err(refusal(access)),
        _ => Ok(()),
    }
}

/// The `403` of a key used for what it does not open.
fn refusal(access: &Access) -> Problem {
    match access {
        Access::Join(id) => Problem::forbidden(format!(
            "this is the join key of scenario {id}: it opens that scenario's join view \
             (GET /v1/scenarios/{id}/join) and joining it (POST /v1/sessions with \
             {{\"scenario\": \"{id}\"}}), nothing else"
        )),
        Access::Session(id) => Problem::forbidden(format!(
            "this is the key of session {id}: it opens that session only (its GET, /query, \
             /questions, /policy, /events and answers, and /request when its scenario shows \
             the drawing)"
        )),
        Access::Operator => Problem::forbidden("the operator may do everything"),
    }
}

/// A new key for a session created before (its creation repeated, or its
/// participant back): the keys given before stay valid.
pub(super) async fn another_key(state: &AppState, id: &str) -> Result<IssuedKey, Problem> {
    let key = IssuedKey::random();
    state
        .store
        .add_key(&key.digest, KeyKind::Session, id)
        .await?;
    Ok(key)
}
