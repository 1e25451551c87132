-- Idempotency keys of POST /v1/sessions: a repeat with the same
-- key and the same body within 24 hours gets the same session. Not tied to
-- the session row: a key outlives a deleted session (and then makes a new one).
CREATE TABLE idempotency_keys (
    key          TEXT    PRIMARY KEY,
    body_hash    TEXT    NOT NULL,          -- of the request body's bytes
    session_id   TEXT    NOT NULL,
    created_at   INTEGER NOT NULL           -- milliseconds since the Unix epoch
);

CREATE INDEX idempotency_keys_by_age ON idempotency_keys (created_at);
