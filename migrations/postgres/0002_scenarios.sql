-- Scenarios: one task computed once and put to many people. A scenario is
-- a row of kind 'scenario' in the sessions table, so that it is queued,
-- claimed, computed, waited on and expired exactly as a session is; the
-- sessions of a scenario point at it and are deleted with it. A session of
-- a scenario is never computed itself: while its scenario computes it
-- stays 'queued' (and is never claimed), and it takes the scenario's
-- results once they exist.
ALTER TABLE sessions ADD COLUMN kind TEXT NOT NULL DEFAULT 'session';
ALTER TABLE sessions ADD COLUMN scenario_id TEXT REFERENCES sessions (id) ON DELETE CASCADE;
ALTER TABLE sessions ADD COLUMN prior_version BIGINT;   -- the scenario's prior it asks under
ALTER TABLE sessions ADD COLUMN name TEXT;
ALTER TABLE sessions ADD COLUMN finished_at TEXT;        -- RFC 3339, once finished

CREATE INDEX sessions_by_scenario ON sessions (scenario_id, seq) WHERE scenario_id IS NOT NULL;

-- Whether an answer was to the question asked or volunteered.
ALTER TABLE answers ADD COLUMN asked BOOLEAN;

-- The learned priors of a scenario, one row per version from 1 (version 0
-- is the declared prior and is not stored).
CREATE TABLE scenario_priors (
    scenario_id   TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    version       BIGINT  NOT NULL,
    sessions_used BIGINT  NOT NULL,
    prior         TEXT    NOT NULL,     -- {"classes", "log_likelihood", "bic"} (JSON)
    created_at    TEXT    NOT NULL,
    PRIMARY KEY (scenario_id, version)
);
