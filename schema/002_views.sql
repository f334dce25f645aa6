-- Sprout schema, version 2: views that make the common questions one sqlite3 query away (schema/README.md).

-- Progress of each sweep: job counts per state.
CREATE VIEW sweep_progress AS
SELECT s.name AS sweep, s.priority, s.state AS sweep_state, s.created,
       COUNT(j.key) AS total,
       COALESCE(SUM(j.state = 'pending'), 0) AS pending,
       COALESCE(SUM(j.state = 'leased'), 0) AS leased,
       COALESCE(SUM(j.state = 'done'), 0) AS done,
       COALESCE(SUM(j.state = 'failed'), 0) AS failed,
       COALESCE(SUM(j.state = 'diverged'), 0) AS diverged,
       COALESCE(SUM(j.state = 'cancelled'), 0) AS cancelled
FROM sweeps s
LEFT JOIN sweep_jobs m ON m.sweep = s.id
LEFT JOIN jobs j ON j.key = m.job
GROUP BY s.id;

-- Every job with its queue state, last error and the sweeps it belongs to.
CREATE VIEW job_status AS
SELECT j.id AS job_id, j.configuration, j.env, j.algorithm, j.method, j.seed, j.state, j.priority, j.attempts,
       j.lease_owner, j.lease_expiry, j.last_error_class, j.last_error, j.created, j.updated,
       (SELECT group_concat(s.name, ',') FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep WHERE m.job = j.key)
         AS sweeps
FROM jobs j;

-- Jobs that did not complete: failed (with the error) and diverged (with episode and reason).
CREATE VIEW failures AS
SELECT j.id AS job_id, j.configuration, j.env, j.algorithm, j.method, j.seed, j.state, j.attempts,
       CASE j.state WHEN 'diverged' THEN 'diverged' ELSE j.last_error_class END AS error_class,
       CASE j.state WHEN 'diverged' THEN r.diverged_reason ELSE j.last_error END AS message,
       r.diverged_episode, r.build_id
FROM jobs j LEFT JOIN results r ON r.job = j.key
WHERE j.state IN ('failed', 'diverged');

-- Current leases with their worker.
CREATE VIEW active_leases AS
SELECT j.id AS job_id, j.lease_owner AS worker, j.lease_expiry, j.attempts, w.last_seen AS worker_last_seen
FROM jobs j LEFT JOIN workers w ON w.id = j.lease_owner
WHERE j.state = 'leased';

-- Curve rows with the job's identity: the input of figures (filter on configuration, order by seed, episode).
CREATE VIEW curve_points AS
SELECT j.id AS job_id, j.configuration, j.env, j.algorithm, j.method, j.seed, c.episode, c.test_index, c.steps,
       c.train_return, c.train_discounted_return, c.stage, c.test_steps, c.test_return, c.test_discounted_return
FROM jobs j JOIN curves c ON c.job = j.key;

-- The test returns of each learning episode, averaged over its test episodes (tests = how many).
CREATE VIEW episode_tests AS
SELECT job, episode, AVG(test_return) AS test_return, AVG(test_discounted_return) AS test_discounted_return,
       COUNT(test_return) AS tests
FROM curves
GROUP BY job, episode;

-- The last tested learning episode of each job with a result (NULL when it ran no test episode).
CREATE VIEW job_final_episodes AS
SELECT j.key AS job,
       (SELECT MAX(c.episode) FROM curves c WHERE c.job = j.key AND c.test_return IS NOT NULL) AS final_episode
FROM jobs j JOIN results r ON r.job = j.key;

-- Per job with a result: final test return (of the last tested episode) and best test return (the episode with
-- the highest mean test return, the first one on ties), per configuration and seed. Each figure is a correlated
-- subquery over the job's own curve rows (a primary-key range), so a filter on configuration or seed reads only
-- those jobs' rows.
CREATE VIEW seed_returns AS
SELECT j.configuration, j.seed, j.id AS job_id, j.env, j.algorithm, j.method, r.status, r.build_id,
       f.final_episode,
       (SELECT AVG(c.test_return) FROM curves c WHERE c.job = j.key AND c.episode = f.final_episode)
         AS final_test_return,
       (SELECT AVG(c.test_discounted_return) FROM curves c WHERE c.job = j.key AND c.episode = f.final_episode)
         AS final_test_discounted_return,
       (SELECT MAX(t.v) FROM (SELECT AVG(c.test_return) AS v FROM curves c WHERE c.job = j.key
                              GROUP BY c.episode) t) AS best_test_return,
       (SELECT t.episode FROM (SELECT c.episode, AVG(c.test_return) AS v FROM curves c WHERE c.job = j.key
                                 AND c.test_return IS NOT NULL GROUP BY c.episode) t
        ORDER BY t.v DESC, t.episode LIMIT 1) AS best_episode,
       (SELECT MAX(t.v) FROM (SELECT AVG(c.test_discounted_return) AS v FROM curves c WHERE c.job = j.key
                              GROUP BY c.episode) t) AS best_test_discounted_return,
       (SELECT COUNT(*) FROM curves c WHERE c.job = j.key AND c.test_index = 0) AS episodes,
       (SELECT COUNT(*) FROM transfers t WHERE t.job = j.key) AS transfers,
       r.wall_time_s
FROM jobs j
JOIN results r ON r.job = j.key
JOIN job_final_episodes f ON f.job = j.key;

-- Per configuration: how many seeds finished, and the mean, min and max of their final and best test returns.
CREATE VIEW configuration_returns AS
SELECT configuration, env, algorithm, method,
       COUNT(*) AS seeds,
       SUM(status = 'diverged') AS diverged,
       AVG(final_test_return) AS mean_final_test_return,
       MIN(final_test_return) AS min_final_test_return,
       MAX(final_test_return) AS max_final_test_return,
       AVG(best_test_return) AS mean_best_test_return,
       COUNT(DISTINCT build_id) AS builds
FROM seed_returns
GROUP BY configuration;

-- Per sweep and configuration: seeds queued and finished (is a figure ready?).
CREATE VIEW sweep_configurations AS
SELECT s.name AS sweep, j.configuration, j.env, j.algorithm, j.method, m.block,
       COUNT(*) AS seeds,
       SUM(j.state = 'done') AS done,
       SUM(j.state = 'diverged') AS diverged,
       SUM(j.state IN ('pending', 'leased')) AS remaining,
       SUM(j.state IN ('failed', 'cancelled')) AS failed_or_cancelled
FROM sweeps s
JOIN sweep_jobs m ON m.sweep = s.id
JOIN jobs j ON j.key = m.job
GROUP BY s.id, j.configuration;

-- Configurations whose results come from more than one build (never mixed silently: check before a figure).
CREATE VIEW mixed_builds AS
SELECT j.configuration, COUNT(DISTINCT r.build_id) AS builds, group_concat(DISTINCT r.build_id) AS build_ids
FROM jobs j JOIN results r ON r.job = j.key
GROUP BY j.configuration
HAVING COUNT(DISTINCT r.build_id) > 1;
