-- The SQLite schema (migrations/sqlite), as one migration, for any number of
-- processes on one database: JSON as `json` (its text kept as written, key
-- order included), and a lease on every computation.
CREATE TABLE sessions (
    seq          BIGSERIAL PRIMARY KEY,
    id           TEXT    NOT NULL UNIQUE,
    created_at   TEXT    NOT NULL,
    updated_at   TEXT    NOT NULL,
    status       TEXT    NOT NULL CHECK (status IN ('queued', 'computing', 'awaiting_answer', 'finished', 'failed')),
    attempts     INTEGER NOT NULL DEFAULT 0,
    request      TEXT    NOT NULL,          -- the POSTed body, for recomputation
    options      JSON    NOT NULL,          -- resolved options
    warnings     JSON    NOT NULL,          -- array of strings
    progress     JSON,                      -- {phase, done, total}
    analysis     TEXT,                      -- the planner's analysis, to resume without recomputation
    results      JSON,                      -- candidates, unachievable, maximal_sets, expected_cost
    step         JSON,                      -- next_query and outcome
    failure      TEXT,
    -- Milliseconds since the Unix epoch after which the session is gone
    -- (NULL: never). Set at creation and moved on by every answer.
    expires_at   BIGINT,
    -- The process computing the session, and until when (the database's
    -- clock) its claim holds unless renewed.
    lease_owner  TEXT,
    lease_until  TIMESTAMPTZ
);

CREATE INDEX sessions_by_status ON sessions (status, seq);
CREATE INDEX sessions_by_expiry ON sessions (expires_at) WHERE expires_at IS NOT NULL;

-- Answers: append-only, one per candidate and session.
CREATE TABLE answers (
    session_id   TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    position     BIGINT  NOT NULL,
    state        TEXT    NOT NULL,
    is_subgoal   BOOLEAN NOT NULL,
    answered_at  TEXT    NOT NULL,
    PRIMARY KEY (session_id, position),
    UNIQUE (session_id, state)
);

-- Idempotency keys of POST /v1/sessions.
CREATE TABLE idempotency_keys (
    key          TEXT    PRIMARY KEY,
    body_hash    TEXT    NOT NULL,          -- of the request body's bytes
    session_id   TEXT    NOT NULL,
    created_at   BIGINT  NOT NULL           -- milliseconds since the Unix epoch
);

CREATE INDEX idempotency_keys_by_age ON idempotency_keys (created_at);

-- Every committed change of a session is announced on the channel
-- `implicit_goals`, so that waits and event streams in every process wake:
-- 'q:<id>' when it is queued, 'c:<id>' for any other change or a deletion.
-- A renewal of a lease alone changes nothing a client sees, and is silent.
CREATE FUNCTION announce_session_change() RETURNS trigger AS $$
BEGIN
    IF TG_OP = 'DELETE' THEN
        PERFORM pg_notify('implicit_goals', 'c:' || OLD.id);
        RETURN NULL;
    END IF;
    IF TG_OP = 'UPDATE'
       AND (NEW.status, NEW.updated_at, NEW.progress::text, NEW.step::text, NEW.failure,
            NEW.expires_at)
           IS NOT DISTINCT FROM
           (OLD.status, OLD.updated_at, OLD.progress::text, OLD.step::text, OLD.failure,
            OLD.expires_at) THEN
        RETURN NULL;
    END IF;
    PERFORM pg_notify('implicit_goals',
                      CASE WHEN NEW.status = 'queued' THEN 'q:' ELSE 'c:' END || NEW.id);
    RETURN NULL;
END;
$$ LANGUAGE plpgsql;

CREATE TRIGGER sessions_announce_change
    AFTER INSERT OR UPDATE OR DELETE ON sessions
    FOR EACH ROW EXECUTE FUNCTION announce_session_change();
