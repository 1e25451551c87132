-- Conditions (docs/api.md, Conditions). A session of a scenario belongs to
-- one of its scenario's conditions, by name (none in rows written before:
-- the one default condition). A scenario counts the joins its permuted
-- blocks have assigned, under the one writer, so that every join takes the
-- next place in its block. An abandoned session a later join took the
-- place of names that session.
ALTER TABLE sessions ADD COLUMN condition TEXT;
ALTER TABLE sessions ADD COLUMN joins INTEGER NOT NULL DEFAULT 0;
ALTER TABLE sessions ADD COLUMN replaced_by TEXT;

-- Each condition has its own versions of the prior.
CREATE TABLE condition_priors (
    scenario_id   TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    condition     TEXT    NOT NULL,
    version       INTEGER NOT NULL,
    sessions_used INTEGER NOT NULL,
    prior         TEXT    NOT NULL,     -- {"classes", "log_likelihood", "bic"} (JSON)
    created_at    TEXT    NOT NULL,
    PRIMARY KEY (scenario_id, condition, version)
);
INSERT INTO condition_priors (scenario_id, condition, version, sessions_used, prior, created_at)
SELECT scenario_id, 'default', version, sessions_used, prior, created_at FROM scenario_priors;
DROP TABLE scenario_priors;
ALTER TABLE condition_priors RENAME TO scenario_priors;
