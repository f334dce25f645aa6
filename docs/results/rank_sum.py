#!/usr/bin/env python3
"""Exact two-sided Mann-Whitney (rank-sum) test between two groups of per-run values.

Reads lines "LABEL VALUE" on stdin (two distinct labels), e.g. the best discounted test return of each seed from
`sprout query --db DB --csv sql "..."` (docs/results.md has the command), and prints both medians and the exact
p-value over every split of the pooled values (ties get mid-ranks).
"""
import itertools
import sys
from collections import defaultdict


def exact_p(a, b):
    pooled = a + b
    n = len(a)
    observed = abs(sum(rank(pooled)[:n]) - n * (len(pooled) + 1) / 2)
    ranks = rank(pooled)
    count = total = 0
    for idx in itertools.combinations(range(len(pooled)), n):
        total += 1
        if abs(sum(ranks[i] for i in idx) - n * (len(pooled) + 1) / 2) >= observed - 1e-12:
            count += 1
    return count / total


def rank(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def main():
    groups = defaultdict(list)
    labels = []
    for line in sys.stdin:
        if not line.strip():
            continue
        label, value = line.rsplit(None, 1)
        if label not in groups:
            labels.append(label)
        groups[label].append(float(value))
    if len(labels) != 2:
        sys.exit(f"rank_sum.py: expected two labels on stdin, got {labels}")
    a, b = groups[labels[0]], groups[labels[1]]
    med = lambda v: sorted(v)[len(v) // 2] if len(v) % 2 else sum(sorted(v)[len(v) // 2 - 1:len(v) // 2 + 1]) / 2
    print(f"{labels[0]}: n={len(a)} median={med(a):.2f}; {labels[1]}: n={len(b)} median={med(b):.2f}; "
          f"exact two-sided rank-sum p={exact_p(a, b):.3f}")


if __name__ == "__main__":
    main()
