"""Small-problem assignment: which track takes which measurement (or none).

scipy is not available and the problems are tiny (a juggle has <= 4 balls, a frame a handful of
blobs), so the optimal assignment is found by exhaustive search with pruning; above a size limit
it falls back to greedy (cheapest admissible pair first), which is what matters only if the
scene is flooded with spurious blobs.
"""

from __future__ import annotations

import math

import numpy as np

# (measurements + 1) ** tracks assignments at most are searched exhaustively.
EXHAUSTIVE_LIMIT = 20000


def assign(cost: np.ndarray, miss_cost: float) -> list[int]:
    """Minimum-total-cost assignment of rows (tracks) to columns (measurements).

    cost: (n_rows, n_cols); inf marks a pair outside the gate. Each row takes at most one column
    and each column at most one row; leaving a row unassigned costs miss_cost. Returns, per row,
    the column index or -1.
    """
    cost = np.asarray(cost, dtype=float)
    n, m = cost.shape
    if n == 0:
        return []
    if m == 0:
        return [-1] * n
    if (m + 1) ** n > EXHAUSTIVE_LIMIT:
        return _greedy(cost, miss_cost)
    best_total = math.inf
    best: list[int] = [-1] * n
    choice = [-1] * n
    used = [False] * m

    def search(row: int, total: float) -> None:
        nonlocal best_total, best
        if total >= best_total:
            return  # costs are >= 0, so this branch cannot improve
        if row == n:
            best_total, best = total, choice.copy()
            return
        for col in range(m):
            c = cost[row, col]
            if not used[col] and math.isfinite(c):
                used[col], choice[row] = True, col
                search(row + 1, total + c)
                used[col] = False
        choice[row] = -1
        search(row + 1, total + miss_cost)

    search(0, 0.0)
    return best


def _greedy(cost: np.ndarray, miss_cost: float) -> list[int]:
    n, m = cost.shape
    out = [-1] * n
    order = np.argsort(cost, axis=None)
    rows_done, cols_done = set(), set()
    for flat in order:
        r, c = divmod(int(flat), m)
        if not cost[r, c] < miss_cost:
            break  # sorted: every later pair is dearer than leaving its row unassigned
        if r not in rows_done and c not in cols_done:
            out[r] = c
            rows_done.add(r)
            cols_done.add(c)
    return out
