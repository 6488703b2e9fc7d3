"""The human-overlap count of every step, compiled (``mjcrowd.jit``).

``events.HumanOverlapCounter`` counts the human pairs whose discs overlap
after a step with five numpy calls; ``count_overlaps`` is one call with the
same comparison: the centre distance through the C library's ``hypot``
(what ``np.hypot`` calls), under the pair's reach.
"""

from __future__ import annotations

import math

from mjcrowd.jit import njit


@njit
def count_overlaps(positions, first, second, reach):
    """Pairs (first[k], second[k]) of ``positions`` (N, 2) closer than ``reach[k]``."""
    count = 0
    for k in range(first.shape[0]):
        i, j = first[k], second[k]
        if math.hypot(positions[i, 0] - positions[j, 0], positions[i, 1] - positions[j, 1]) < reach[k]:
            count += 1
    return count
