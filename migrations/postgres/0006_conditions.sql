-- Conditions (docs/api.md, Conditions). A session of a scenario belongs to
-- one of its scenario's conditions, by name (none in rows written before:
-- the one default condition). A scenario counts the joins its permuted
-- blocks have assigned, under the creation lock, so that every join takes
-- the next place in its block across processes. An abandoned session a
-- later join took the place of names that session.
ALTER TABLE sessions ADD COLUMN condition TEXT;
ALTER TABLE sessions ADD COLUMN joins BIGINT NOT NULL DEFAULT 0;
ALTER TABLE sessions ADD COLUMN replaced_by TEXT;

-- Each condition has its own versions of the prior.
ALTER TABLE scenario_priors ADD COLUMN condition TEXT NOT NULL DEFAULT 'default';
ALTER TABLE scenario_priors DROP CONSTRAINT scenario_priors_pkey;
ALTER TABLE scenario_priors ADD PRIMARY KEY (scenario_id, condition, version);
