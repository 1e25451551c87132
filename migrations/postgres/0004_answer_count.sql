-- Each session's number of answers, kept in its row, so that an answer is
-- stored at its position in one statement: the update that steps the
-- session checks the count on the row it locks, and after waiting for
-- another transaction's lock it checks the row that transaction committed.
-- Only the statement that appends answers writes it, in the same
-- statement.
ALTER TABLE sessions ADD COLUMN answer_count BIGINT NOT NULL DEFAULT 0;

UPDATE sessions SET answer_count = counted.n
FROM (SELECT session_id, COUNT(*) AS n FROM answers GROUP BY session_id) AS counted
WHERE sessions.id = counted.session_id;
