-- Participants (docs/api.md, Keys and joining). A scenario keeps a secret
-- from which its join keys and the published form of participant ids are
-- derived (src/keys.rs), and the generation of its current join key.
ALTER TABLE sessions ADD COLUMN secret TEXT;
ALTER TABLE sessions ADD COLUMN join_generation BIGINT NOT NULL DEFAULT 0;

-- A session of a scenario: who joined (an id unique in the scenario), what
-- they brought along (a JSON object of strings) and when they consented.
ALTER TABLE sessions ADD COLUMN participant TEXT;
ALTER TABLE sessions ADD COLUMN attributes TEXT;
ALTER TABLE sessions ADD COLUMN consented_at TEXT;

-- A session of a scenario is kept as study data: it never expires. With no
-- answer for its scenario's abandon_after (milliseconds, copied from the
-- scenario) it is abandoned: at abandons_at, moved on by every answer. A
-- scenario expires only at the expires_at it sets, and takes no more joins
-- once closed.
ALTER TABLE sessions ADD COLUMN abandon_after BIGINT;
ALTER TABLE sessions ADD COLUMN abandons_at BIGINT;
ALTER TABLE sessions ADD COLUMN closed_at TEXT;

UPDATE sessions SET expires_at = NULL WHERE kind = 'scenario' OR scenario_id IS NOT NULL;
UPDATE sessions SET abandon_after = 86400000, abandons_at = (extract(epoch FROM now()) * 1000)::bigint + 86400000
WHERE scenario_id IS NOT NULL AND status IN ('queued', 'awaiting_answer');

-- When an answer's question was shown (the step before it: the session's
-- creation or the previous answer; none for a volunteered answer), and the
-- person's time to answer as their client measured it.
ALTER TABLE answers ADD COLUMN asked_at TEXT;
ALTER TABLE answers ADD COLUMN response_ms BIGINT;

CREATE UNIQUE INDEX sessions_by_participant ON sessions (scenario_id, participant)
    WHERE participant IS NOT NULL;

-- The keys that open a scenario's join (kind 'join', session_id the
-- scenario's) or one session (kind 'session'), by the hex SHA-256 of the
-- key: a key itself is never stored. They go with what they open.
CREATE TABLE access_keys (
    digest      TEXT    PRIMARY KEY,
    kind        TEXT    NOT NULL CHECK (kind IN ('join', 'session')),
    session_id  TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    created_at  BIGINT  NOT NULL           -- milliseconds since the Unix epoch
);

CREATE INDEX access_keys_by_session ON access_keys (session_id);

-- Closing a scenario and replacing its join key change its body too.
CREATE OR REPLACE FUNCTION announce_session_change() RETURNS trigger AS $$
BEGIN
    IF TG_OP = 'DELETE' THEN
        PERFORM pg_notify('implicit_goals', 'c:' || OLD.id);
        RETURN NULL;
    END IF;
    IF TG_OP = 'UPDATE'
       AND (NEW.status, NEW.updated_at, NEW.progress::text, NEW.step::text, NEW.failure,
            NEW.expires_at, NEW.closed_at, NEW.join_generation)
           IS NOT DISTINCT FROM
           (OLD.status, OLD.updated_at, OLD.progress::text, OLD.step::text, OLD.failure,
            OLD.expires_at, OLD.closed_at, OLD.join_generation) THEN
        RETURN NULL;
    END IF;
    PERFORM pg_notify('implicit_goals',
                      CASE WHEN NEW.status = 'queued' THEN 'q:' ELSE 'c:' END || NEW.id);
    RETURN NULL;
END;
$$ LANGUAGE plpgsql;
