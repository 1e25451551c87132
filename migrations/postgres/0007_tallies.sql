-- The tallies of a scenario's sessions, by condition (docs/api.md, Stats):
-- every change that moves a figure (a join, a finish, an abandonment, a
-- deletion) moves its tally in the same transaction, so that reading the
-- stats sums nothing. Questions are whole numbers, so their sums and sums
-- of squares are exact and a deletion takes away exactly what a finish
-- added.
CREATE TABLE scenario_tallies (
    scenario_id      TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    condition        TEXT    NOT NULL,
    sessions         BIGINT  NOT NULL DEFAULT 0,
    finished         BIGINT  NOT NULL DEFAULT 0,
    abandoned        BIGINT  NOT NULL DEFAULT 0,  -- counted by the sweep
    questions        BIGINT  NOT NULL DEFAULT 0,  -- their sum over the finished sessions
    question_squares BIGINT  NOT NULL DEFAULT 0,  -- the sum of their squares
    achievable       BIGINT  NOT NULL DEFAULT 0,
    infeasible       BIGINT  NOT NULL DEFAULT 0,
    response_times   BIGINT  NOT NULL DEFAULT 0,  -- how many the finished sessions have
    PRIMARY KEY (scenario_id, condition)
);

-- Finished sessions by how many questions they were asked.
CREATE TABLE question_tallies (
    scenario_id TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    condition   TEXT    NOT NULL,
    questions   BIGINT  NOT NULL,
    sessions    BIGINT  NOT NULL,
    PRIMARY KEY (scenario_id, condition, questions)
);

-- Each candidate's answers in the finished sessions.
CREATE TABLE candidate_tallies (
    scenario_id TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    condition   TEXT    NOT NULL,
    state       TEXT    NOT NULL,
    asked       BIGINT  NOT NULL,
    confirmed   BIGINT  NOT NULL,
    denied      BIGINT  NOT NULL,
    PRIMARY KEY (scenario_id, condition, state)
);

-- The response times of the questions the finished sessions were asked,
-- each millisecond value with its count, and the counts of 256 ms wide
-- buckets: the median is found in the buckets, then in one bucket's
-- values, exactly.
CREATE TABLE response_time_tallies (
    scenario_id TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    condition   TEXT    NOT NULL,
    ms          BIGINT  NOT NULL,
    n           BIGINT  NOT NULL,
    PRIMARY KEY (scenario_id, condition, ms)
);
CREATE TABLE response_time_buckets (
    scenario_id TEXT    NOT NULL REFERENCES sessions (id) ON DELETE CASCADE,
    condition   TEXT    NOT NULL,
    bucket      BIGINT  NOT NULL,
    n           BIGINT  NOT NULL,
    PRIMARY KEY (scenario_id, condition, bucket)
);

-- A session past its time to answer is abandoned; the sweep counts it in
-- its scenario's tallies soon after, and notes when. The ones it has not
-- counted yet are counted on reading, from their index; the abandoned ones
-- no join has taken the place of have theirs.
ALTER TABLE sessions ADD COLUMN abandon_counted_at BIGINT;
CREATE INDEX sessions_abandoning ON sessions (scenario_id, abandons_at)
    WHERE status = 'awaiting_answer' AND abandons_at IS NOT NULL
      AND abandon_counted_at IS NULL;
CREATE INDEX sessions_abandoned ON sessions (scenario_id, abandons_at, seq)
    WHERE status = 'awaiting_answer' AND abandons_at IS NOT NULL AND replaced_by IS NULL;

-- The tallies of the sessions stored before.
CREATE TEMPORARY TABLE asked_counts AS
SELECT session_id, COUNT(*) AS n, COUNT(response_ms) AS timed
FROM answers WHERE asked IS NULL OR asked GROUP BY session_id;

INSERT INTO scenario_tallies (scenario_id, condition, sessions, finished, abandoned, questions,
                              question_squares, achievable, infeasible, response_times)
SELECT s.scenario_id, COALESCE(s.condition, 'default'), COUNT(*),
       SUM(CASE WHEN s.status = 'finished' THEN 1 ELSE 0 END),
       0,
       SUM(CASE WHEN s.status = 'finished' THEN COALESCE(q.n, 0) ELSE 0 END),
       SUM(CASE WHEN s.status = 'finished' THEN COALESCE(q.n, 0) * COALESCE(q.n, 0) ELSE 0 END),
       SUM(CASE WHEN s.status = 'finished'
                 AND COALESCE(s.step ->> 'step',
                              s.step -> 'outcome' ->> 'kind') = 'achievable'
                THEN 1 ELSE 0 END),
       SUM(CASE WHEN s.status = 'finished'
                 AND COALESCE(s.step ->> 'step',
                              s.step -> 'outcome' ->> 'kind') = 'infeasible'
                THEN 1 ELSE 0 END),
       SUM(CASE WHEN s.status = 'finished' THEN COALESCE(q.timed, 0) ELSE 0 END)
FROM sessions s LEFT JOIN asked_counts q ON q.session_id = s.id
WHERE s.scenario_id IS NOT NULL
GROUP BY s.scenario_id, COALESCE(s.condition, 'default');

INSERT INTO question_tallies (scenario_id, condition, questions, sessions)
SELECT s.scenario_id, COALESCE(s.condition, 'default'), COALESCE(q.n, 0), COUNT(*)
FROM sessions s LEFT JOIN asked_counts q ON q.session_id = s.id
WHERE s.scenario_id IS NOT NULL AND s.status = 'finished'
GROUP BY s.scenario_id, COALESCE(s.condition, 'default'), COALESCE(q.n, 0);

INSERT INTO candidate_tallies (scenario_id, condition, state, asked, confirmed, denied)
SELECT s.scenario_id, COALESCE(s.condition, 'default'), a.state,
       SUM(CASE WHEN a.asked IS NULL OR a.asked THEN 1 ELSE 0 END),
       SUM(CASE WHEN a.is_subgoal THEN 1 ELSE 0 END),
       SUM(CASE WHEN a.is_subgoal THEN 0 ELSE 1 END)
FROM answers a JOIN sessions s ON s.id = a.session_id
WHERE s.scenario_id IS NOT NULL AND s.status = 'finished'
GROUP BY s.scenario_id, COALESCE(s.condition, 'default'), a.state;

INSERT INTO response_time_tallies (scenario_id, condition, ms, n)
SELECT s.scenario_id, COALESCE(s.condition, 'default'), a.response_ms, COUNT(*)
FROM answers a JOIN sessions s ON s.id = a.session_id
WHERE s.scenario_id IS NOT NULL AND s.status = 'finished'
  AND (a.asked IS NULL OR a.asked) AND a.response_ms IS NOT NULL
GROUP BY s.scenario_id, COALESCE(s.condition, 'default'), a.response_ms;

INSERT INTO response_time_buckets (scenario_id, condition, bucket, n)
SELECT scenario_id, condition, ms / 256, SUM(n)
FROM response_time_tallies GROUP BY scenario_id, condition, ms / 256;

DROP TABLE asked_counts;
