"""Gap-out / max-out actuated signal timing: the default for junctions not commanded.

Each phase is served by the approach lanes that carry one of its movements. A green
is extended while those lanes have vehicles in the detection zone before the stop
line, up to the maximum green; then the next phase in cyclic order with a waiting
vehicle is requested (the core inserts yellow and all-red).

The lane rows serving each (junction, phase), here one junction of two phases over four rows:

>>> serve = np.array([[[True, True, False, False], [False, False, True, True]]])
>>> ptr, idx = serving_rows(serve)
>>> ptr.tolist(), idx.tolist()  # phase p's rows are idx[ptr[p]:ptr[p + 1]]
([0, 2, 4], [0, 1, 2, 3])
"""

from __future__ import annotations

import numpy as np
from numba import njit

from evcorridor.sim import kernel as K


def serving_rows(serve: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return CSR lists (ptr [J*P_max + 1], idx) of the lane rows serving each (junction, phase)."""
    flat = serve.reshape(-1, serve.shape[-1])
    counts = flat.sum(axis=1)
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64), np.nonzero(flat)[1].astype(np.int64)


@njit(cache=True, error_model="numpy")
def actuated_requests(sig_i, sig_f, zone, ptr, idx, n_phases, mask, min_green_s, max_green_s):
    """Set the requested phase of every junction in ``mask`` that shows a green (junction ``j`` has
    ``n_phases[j]`` phases; ``ptr`` rows are junction-major, P_max per junction)."""
    n_j = sig_i.shape[0]
    p_max = (ptr.shape[0] - 1) // n_j
    for j in range(n_j):
        if not mask[j] or sig_i[j, K.G_STATE] != K.GS_GREEN:
            continue
        cur = sig_i[j, K.G_PHASE]
        t = sig_f[j, 0]
        if t < min_green_s:
            sig_i[j, K.G_REQ] = cur
            continue
        if t < max_green_s and _has_demand(zone, ptr, idx, j * p_max + cur):
            sig_i[j, K.G_REQ] = cur
            continue
        want = cur
        n_p = n_phases[j]
        for k in range(1, n_p + 1):
            p = (cur + k) % n_p
            if p != cur and _has_demand(zone, ptr, idx, j * p_max + p):
                want = p
                break
        sig_i[j, K.G_REQ] = want


@njit(cache=True, error_model="numpy")
def _has_demand(zone, ptr, idx, row):
    for x in range(ptr[row], ptr[row + 1]):
        if zone[idx[x]] > 0.0:
            return True
    return False
