-- Version 3: the shock of each transfer, read from the curves (issue 10). Undiscounted returns; the test return of
-- a learning episode is the mean over its test episodes. "before" is the last learning episode before the
-- transfer, "after" the first one with the new stage, and the window that episode and the 19 after it. Every
-- subquery is a primary-key range of curves.
CREATE VIEW transfer_shocks AS
SELECT j.id AS job_id, j.configuration, j.seed, t.job, t.stage, t.episode,
       (SELECT MAX(c.train_return) FROM curves c WHERE c.job = t.job AND c.episode = t.episode - 1) AS train_before,
       (SELECT AVG(c.test_return) FROM curves c WHERE c.job = t.job AND c.episode = t.episode - 1) AS test_before,
       (SELECT MAX(c.train_return) FROM curves c WHERE c.job = t.job AND c.episode = t.episode) AS train_after,
       (SELECT AVG(c.test_return) FROM curves c WHERE c.job = t.job AND c.episode = t.episode) AS test_after,
       (SELECT MAX(r) FROM (SELECT AVG(c.test_return) AS r FROM curves c
                            WHERE c.job = t.job AND c.episode BETWEEN t.episode AND t.episode + 19
                            GROUP BY c.episode)) AS test_max_window,
       (SELECT MIN(r) FROM (SELECT AVG(c.test_return) AS r FROM curves c
                            WHERE c.job = t.job AND c.episode BETWEEN t.episode AND t.episode + 19
                            GROUP BY c.episode)) AS test_min_window
FROM transfers t
JOIN jobs j ON j.key = t.job;
