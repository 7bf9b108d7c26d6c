"""Compact 2D weakly compressible SPH for start-up Poiseuille flow."""
import os

# On shared cores numba's OpenMP layer spins idle threads; passive waiting keeps
# 2 threads faster than 1 (measured, see README "Speed").
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
__all__ = ["plan", "run", "__version__"]


def __getattr__(name):
    # The solver (and numba) load on first use: sph.study (tables, figures) and the
    # notebooks need none of it.
    if name in ("plan", "run"):
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module 'sph' has no attribute {name!r}")
