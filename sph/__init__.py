"""Compact 2D weakly compressible SPH for start-up Poiseuille flow."""
import os

# On shared cores numba's OpenMP layer spins idle threads; passive waiting keeps
# 2 threads faster than 1 (measured, see README "Speed").
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"

from .solver import plan, run  # noqa: E402

__all__ = ["plan", "run", "__version__"]
