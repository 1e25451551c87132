-- Expiry: milliseconds since the Unix epoch after which a session is gone
-- (NULL: never). Set at creation and moved on by every answer.
ALTER TABLE sessions ADD COLUMN expires_at INTEGER;

CREATE INDEX sessions_by_expiry ON sessions (expires_at) WHERE expires_at IS NOT NULL;
