-- Sessions: the stored request, the computed results and the current step.
CREATE TABLE sessions (
    seq          INTEGER PRIMARY KEY AUTOINCREMENT,
    id           TEXT    NOT NULL UNIQUE,
    created_at   TEXT    NOT NULL,
    updated_at   TEXT    NOT NULL,
    status       TEXT    NOT NULL CHECK (status IN ('queued', 'computing', 'awaiting_answer', 'finished', 'failed')),
    attempts     INTEGER NOT NULL DEFAULT 0,
    request      TEXT    NOT NULL,          -- the POSTed body, for recomputation
    options      TEXT    NOT NULL,          -- resolved options (JSON)
    warnings     TEXT    NOT NULL,          -- JSON array of strings
    progress     TEXT,                      -- JSON {phase, done, total}
    analysis     TEXT,                      -- the planner's analysis (JSON), to resume without recomputation
    results      TEXT,                      -- candidates, unachievable, maximal_sets, expected_cost (JSON)
    step         TEXT,                      -- next_query and outcome (JSON)
    failure      TEXT
);

CREATE INDEX sessions_by_status ON sessions (status, seq);

-- Answers: append-only, one per candidate and session.
CREATE TABLE answers (
    session_id   TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    position     INTEGER NOT NULL,
    state        TEXT    NOT NULL,
    is_subgoal   INTEGER NOT NULL CHECK (is_subgoal IN (0, 1)),
    answered_at  TEXT    NOT NULL,
    PRIMARY KEY (session_id, position),
    UNIQUE (session_id, state)
);
