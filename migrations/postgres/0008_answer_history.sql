-- Answers people give: "not sure" (is_subgoal NULL) and answers changed or
-- withdrawn, which stay in the history with the time a change replaced them.
-- Only the current answers (replaced_at NULL) are one per candidate.
ALTER TABLE answers ALTER COLUMN is_subgoal DROP NOT NULL;
ALTER TABLE answers ADD COLUMN replaced_at TEXT;
ALTER TABLE answers DROP CONSTRAINT answers_session_id_state_key;
CREATE UNIQUE INDEX answers_current ON answers (session_id, state) WHERE replaced_at IS NULL;
