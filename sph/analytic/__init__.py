"""Exact solutions the solver is checked against, one module per flow.

``poiseuille`` (start-up channel flow, the reference case), ``pipe`` (start-up flow in a
circular pipe), ``couette`` (impulsively started plane Couette flow) and ``taylor_green``
(decaying 2D Taylor-Green vortex). The channel functions are re-exported here because the
measurement code and older callers use ``from sph.analytic import poiseuille_velocity``.
"""
from __future__ import annotations

from . import couette, pipe, poiseuille, taylor_green
from .poiseuille import poiseuille_velocity, steady_velocity

__all__ = ["couette", "pipe", "poiseuille", "taylor_green", "poiseuille_velocity",
           "steady_velocity"]
