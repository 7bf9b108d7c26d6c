"""Compact weakly compressible SPH: channel, pipe, Couette and Taylor-Green scenes."""
import hashlib
import os
from pathlib import Path

# On shared cores numba's OpenMP layer spins idle threads; passive waiting keeps
# 2 threads faster than 1 (measured with `python -m sph bench --threads 2`).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def _numba_cache_dir() -> str:
    """numba keys a cached loop on its own file only, but the loops inline functions from
    other modules (the kernels into sph.equations): after an edit there it would load a
    stale loop. A cache folder per digest of the loop modules cannot."""
    here = Path(__file__).parent
    digest = hashlib.sha256()
    for name in ("equations", "integrator", "kernels", "neighbours", "regularisation",
                 "viscous"):
        digest.update((here / f"{name}.py").read_bytes())
    for base in (here / "__pycache__", Path.home() / ".cache" / "sph"):
        folder = base / f"numba-{digest.hexdigest()[:12]}"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            return str(folder)
        except OSError:
            continue
    return ""


if "NUMBA_CACHE_DIR" not in os.environ and (_folder := _numba_cache_dir()):
    os.environ["NUMBA_CACHE_DIR"] = _folder

__version__ = "0.1.0"
__all__ = ["plan", "run", "__version__"]


def __getattr__(name):
    # The solver (and numba) load on first use: sph.study (tables, figures) and the
    # notebooks need none of it.
    if name in ("plan", "run"):
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module 'sph' has no attribute {name!r}")
