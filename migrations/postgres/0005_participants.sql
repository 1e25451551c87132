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
