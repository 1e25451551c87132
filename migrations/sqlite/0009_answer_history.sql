-- Answers people give: "not sure" (is_subgoal NULL) and answers changed or
-- withdrawn, which stay in the history with the time a change replaced them.
-- Only the current answers (replaced_at NULL) are one per candidate.
-- SQLite changes a column's constraints only by rebuilding its table.
CREATE TABLE answers_history (
    session_id   TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    position     INTEGER NOT NULL,
    state        TEXT    NOT NULL,
    is_subgoal   INTEGER CHECK (is_subgoal IN (0, 1)),
    answered_at  TEXT    NOT NULL,
    asked        INTEGER,
    asked_at     TEXT,
    response_ms  INTEGER,
    replaced_at  TEXT,
    PRIMARY KEY (session_id, position)
);

INSERT INTO answers_history
    (session_id, position, state, is_subgoal, answered_at, asked, asked_at, response_ms)
SELECT session_id, position, state, is_subgoal, answered_at, asked, asked_at, response_ms
FROM answers;

DROP TABLE answers;
ALTER TABLE answers_history RENAME TO answers;

CREATE UNIQUE INDEX answers_current ON answers (session_id, state) WHERE replaced_at IS NULL;

-- Every change to a session's answers (given, changed, withdrawn) counts:
-- it is the position of the session's next answer.
ALTER TABLE sessions ADD COLUMN answer_count INTEGER NOT NULL DEFAULT 0;
UPDATE sessions SET answer_count = (SELECT COUNT(*) FROM answers WHERE session_id = sessions.id);
