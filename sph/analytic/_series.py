"""Adaptive truncation of the Fourier-type series of the start-up solutions.

A series sum_k a_k phi_k(x) with |phi_k| <= 1 is summed in growing chunks of terms while the
bound |a_k| (exponential decay included) is at least ``TERM_TOLERANCE`` x the velocity scale,
the same rule as ``sph.analytic.poiseuille``. The bounds used here decrease with k, so the
first term below the tolerance ends the sum.
"""
from __future__ import annotations

import warnings

import numpy as np

TERM_TOLERANCE = 1e-12  # stop when the next term bound falls below this x the velocity scale


def truncated_sum(shape, term, bound, scale, max_terms, name):
    """sum_k term(k) over k = 0, 1, ... (``term(k)`` is an array of ``shape``).

    ``bound(k)`` is the bound of the k-th terms (array in, array out). Warns if ``max_terms``
    terms are used and the bound is still above the tolerance (t too small for the cap).
    """
    total = np.zeros(shape)
    start, chunk = 0, 64
    while start < max_terms:
        k = np.arange(start, min(start + chunk, max_terms))
        keep = bound(k) >= TERM_TOLERANCE * abs(scale)
        if keep.any():
            total = total + term(k[keep])
        if not keep[-1]:
            return total
        start += k.size
        chunk = min(2 * chunk, 4096)
    warnings.warn(f"{name}: series truncated at {max_terms} terms with the next term above "
                  f"{TERM_TOLERANCE:g} x the velocity scale (time too close to 0)",
                  RuntimeWarning, stacklevel=3)
    return total
