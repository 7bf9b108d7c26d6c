"""Exact solutions the solver is checked against, one module per flow.

``poiseuille`` is start-up channel flow, the reference case. Its functions are re-exported
here because the measurement code and older callers use
``from sph.analytic import poiseuille_velocity``.
"""
from __future__ import annotations

from . import poiseuille
from .poiseuille import poiseuille_velocity, steady_velocity

__all__ = ["poiseuille", "poiseuille_velocity", "steady_velocity"]
