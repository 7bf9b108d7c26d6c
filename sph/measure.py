"""Measurements at output times: the binned velocity profile and three errors."""
from __future__ import annotations

import numpy as np

from .analytic import poiseuille_velocity


def bin_edges(half_width: float, bins: int) -> np.ndarray:
    return np.linspace(-half_width, half_width, bins + 1)


def measure(position, velocity, t, half_width, nu, body_force, v0, edges):
    """Profile across y and the errors against the analytic series at time t.

    error_l2: ||v - v_exact|| / ||v_exact|| over fluid particles (primary metric);
    error_max: max |v - v_exact| / v0;
    error_thesis: mean over bins of |u_bin - u_exact,bin| / |u_exact,bin| (the thesis's
    section measurement, here over the whole periodic segment since the flow is uniform in x).
    Each bin's exact value is the analytic velocity averaged over the same particles.
    """
    y = position[:, 1]
    exact = poiseuille_velocity(y, t, half_width, nu, body_force)
    dev_x, dev_y = velocity[:, 0] - exact, velocity[:, 1]
    dev2 = dev_x**2 + dev_y**2
    norm = np.sqrt(np.sum(exact**2))
    error_l2 = np.sqrt(np.sum(dev2)) / norm if norm > 0 else np.nan
    error_max = np.sqrt(dev2.max()) / v0
    which = np.clip(np.searchsorted(edges, y, side="right") - 1, 0, len(edges) - 2)
    count = np.bincount(which, minlength=len(edges) - 1).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        profile = np.bincount(which, velocity[:, 0], minlength=len(edges) - 1) / count
        profile_exact = np.bincount(which, exact, minlength=len(edges) - 1) / count
        relative = np.abs(profile - profile_exact) / np.abs(profile_exact)
    relative = relative[np.isfinite(relative)]
    error_thesis = relative.mean() if relative.size else np.nan
    return dict(error_l2=error_l2, error_max=error_max, error_thesis=error_thesis,
                velocity_profile=profile, velocity_profile_exact=profile_exact)
