#!/usr/bin/env python3
"""The experiments' table of docs/results.md from a Sprout database (issue 10).

Usage: experiments.py DB SWEEP [BASELINE_BLOCK] [--gait 300]

Per block of the sweep (in creation order; a block with several assignments, one row per assignment): the runs with
a result; the median best discounted test return up to
the last episode and up to each transfer's first episode (the paper's score), the exact two-sided rank-sum p-value
against the block's no-DL baseline over the same seeds (a block named X-no-dl is the baseline of the blocks that
start with X, or the block's own assignment with transfer.method=none; else BASELINE_BLOCK, default "no-dl"); before the first transfer (claim 1 of the paper), the median
best discounted test return of the block's runs up to their first transfer and of the same seeds' no-DL runs up to
the same episode, with the p-value; and per transfer the shock from the store's transfer_shocks
view: the median undiscounted test drop (before - after) and the runs that kept a gait (`sprout query shocks`
gives the same counts). Reads the database only.
"""
import sqlite3
import statistics
import sys

from rank_sum import exact_p


def median(values):
    return statistics.median(values) if values else float("nan")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    gait = float(sys.argv[sys.argv.index("--gait") + 1]) if "--gait" in sys.argv else 300.0
    if "--gait" in sys.argv:
        args.remove(sys.argv[sys.argv.index("--gait") + 1])
    db, sweep = args[0], args[1]
    default_baseline = args[2] if len(args) > 2 else "no-dl"
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    rows = con.execute(
        "SELECT m.block, m.label, j.key, j.seed FROM sweep_jobs m JOIN sweeps s ON s.id = m.sweep JOIN jobs j "
        "ON j.key = m.job JOIN results r ON r.job = j.key WHERE s.name = ? ORDER BY j.key", (sweep,)).fetchall()
    labels = {}
    for block, label, _, _ in rows:
        labels.setdefault(block, set()).add(label)
    blocks = {}
    for block, label, key, seed in rows:
        name = f"{block} {label}" if len(labels[block]) > 1 else block
        blocks.setdefault(name, {})[seed] = key

    def best(key, upto=None):
        sql = "SELECT MAX(test_discounted_return) FROM curves WHERE job = ?" + (" AND episode < ?" if upto else "")
        return con.execute(sql, (key, upto) if upto else (key,)).fetchone()[0]

    def shocks(key):
        return con.execute("SELECT stage, episode, test_before, test_after, test_max_window FROM transfer_shocks "
                           "WHERE job = ? ORDER BY stage", (key,)).fetchall()

    def first_transfer(key):
        row = con.execute("SELECT MIN(episode) FROM transfers WHERE job = ?", (key,)).fetchone()
        return row[0] if row else None

    print("| block | runs | best, final | p vs no DL | before T1: DL, no DL, p | T1: drop, gaits kept | "
          "T2: drop, gaits kept |")
    print("|---|---|---|---|---|---|---|")
    for block, seeds in blocks.items():
        # The baseline: the block's own transfer.method=none assignment, else a block X-no-dl for blocks X..., else
        # the default.
        prefix = block.split(" transfer.method=")[0]
        baseline = next((b for b in blocks if b == prefix + " transfer.method=none"), None) or next(
            (b for b in blocks if b.endswith("-no-dl") and block.startswith(b[:-len("-no-dl")])), default_baseline)
        finals = {s: best(k) for s, k in seeds.items()}
        cells = [block, str(len(seeds)), f"{median(list(finals.values())):.1f}"]
        base = blocks.get(baseline, {})
        common = sorted(set(seeds) & set(base))
        if block != baseline and len(common) >= 2:
            p = exact_p([finals[s] for s in common], [best(base[s]) for s in common])
            cells.append(f"{p:.3f} (n = {len(common)})")
        else:
            cells.append("")
        # Claim 1: each run up to its first transfer against the same seed's no-DL run up to the same episode.
        early, early_base = [], []
        for s in common if block != baseline else []:
            t1 = first_transfer(seeds[s])
            if t1:
                early.append(best(seeds[s], t1))
                early_base.append(best(base[s], t1))
        cells.append(f"{median(early):.1f}, {median(early_base):.1f}, {exact_p(early, early_base):.3f} (n = {len(early)})"
                     if len(early) >= 2 else "")
        per_transfer = {}
        for key in seeds.values():
            for stage, episode, before, after, window_max in shocks(key):
                if before is None or after is None:
                    continue
                t = per_transfer.setdefault(stage, {"drops": [], "gaits": 0, "kept": 0})
                t["drops"].append(before - after)
                if before >= gait:
                    t["gaits"] += 1
                    t["kept"] += window_max is not None and window_max >= before / 2
        for stage in (1, 2):
            t = per_transfer.get(stage)
            cells.append(f"{median(t['drops']):.0f}, {t['kept']} of {t['gaits']}" if t else "")
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
