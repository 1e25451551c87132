-- The number of rows in the sessions table, kept by a trigger, so that the
-- capacity check of an insert reads one row instead of counting them all:
-- only once this count reaches the capacity are the unexpired ones
-- counted exactly. Inserts hold the creation lock already, so the one
-- counter row adds no contention; rows deleted by a cascade fire the
-- trigger too.
CREATE TABLE row_counts (
    name  TEXT    PRIMARY KEY,
    n     BIGINT  NOT NULL
);

INSERT INTO row_counts (name, n) SELECT 'sessions', COUNT(*) FROM sessions;

CREATE FUNCTION count_session_rows() RETURNS trigger AS $$
BEGIN
    UPDATE row_counts SET n = n + CASE WHEN TG_OP = 'INSERT' THEN 1 ELSE -1 END
    WHERE name = 'sessions';
    RETURN NULL;
END;
$$ LANGUAGE plpgsql;

CREATE TRIGGER sessions_counted AFTER INSERT OR DELETE ON sessions
    FOR EACH ROW EXECUTE FUNCTION count_session_rows();
