"""Exact solutions the solver is checked against, one module per flow.

``poiseuille`` (start-up channel flow, the reference case), ``pipe`` (start-up flow in a
circular pipe), ``couette`` (impulsively started plane Couette flow) and ``taylor_green``
(decaying 2D Taylor-Green vortex). Pulsatile flows from rest: ``pulsatile_channel``,
``pulsatile_pipe`` (Womersley) and ``oscillating_couette`` (Stokes' second problem in a gap),
driven by a ``pulsatile.Waveform``; ``pulsatile`` also holds the Womersley number and
``harmonic_fit``. The channel functions are re-exported here because the measurement code and
older callers use ``from sph.analytic import poiseuille_velocity``.
"""
from __future__ import annotations

from . import (couette, oscillating_couette, pipe, poiseuille, pulsatile, pulsatile_channel,
               pulsatile_pipe, taylor_green)
from .poiseuille import poiseuille_velocity, steady_velocity
from .pulsatile import Waveform, angular_frequency, harmonic_fit, womersley_number

__all__ = ["couette", "oscillating_couette", "pipe", "poiseuille", "pulsatile",
           "pulsatile_channel", "pulsatile_pipe", "taylor_green", "poiseuille_velocity",
           "steady_velocity", "Waveform", "angular_frequency", "harmonic_fit",
           "womersley_number"]
