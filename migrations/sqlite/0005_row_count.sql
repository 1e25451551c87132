-- The number of rows in the sessions table, kept by triggers, so that the
-- capacity check of an insert reads one row instead of counting them all:
-- only once this count reaches the capacity are the unexpired ones
-- counted exactly. (Rows deleted by a cascade fire the trigger too.)
CREATE TABLE row_counts (
    name  TEXT    PRIMARY KEY,
    n     INTEGER NOT NULL
);

INSERT INTO row_counts (name, n) SELECT 'sessions', COUNT(*) FROM sessions;

CREATE TRIGGER sessions_counted_on_insert AFTER INSERT ON sessions
BEGIN
    UPDATE row_counts SET n = n + 1 WHERE name = 'sessions';
END;

CREATE TRIGGER sessions_counted_on_delete AFTER DELETE ON sessions
BEGIN
    UPDATE row_counts SET n = n - 1 WHERE name = 'sessions';
END;
