"""The case Dataset (CF-style) and its atomic netCDF4 write."""
from __future__ import annotations

import contextlib
import datetime
import glob
import os
import signal
import socket
import stat
import tempfile
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import __version__
from .params import PARAMETERS, ParameterError

if TYPE_CHECKING:  # imported where used: a refused case exits before paying for xarray
    import xarray as xr

# name: (dims, units, long_name); "profile" is renamed to the scene's profile coordinate
AXES = "xyz"
VARIABLES = {
    "error_l2": (("time",), "1", "relative L2 velocity error over fluid particles (relative "
                 "to the norm the attribute error_l2_normalisation names)"),
    "error_max": (("time",), "1", "maximum velocity error divided by the reference speed"),
    "error_thesis": (("time",), "1", "mean relative error of the binned profile (thesis metric)"),
    "velocity_profile": (("time", "profile"), "m s-1", "binned x velocity along the profile"),
    "velocity_profile_exact": (("time", "profile"), "m s-1",
                               "exact x velocity averaged over the same particles"),
    "mean_velocity_x": (("time",), "m s-1", "mass-weighted mean x velocity of the fluid"),
    "max_density_deviation": (("time",), "1", "maximum |rho/rho0 - 1| over the fluid"),
    "closest_pair_spacing": (("time",), "1", "distance of the closest two fluid particles "
                             "(with open ends: of one between the inlet and outlet planes "
                             "to its nearest) divided by the initial spacing dx"),
    "simulated_time": (("time",), "s", "time of the step at which the output was taken "
                       "(the first step to reach the output time; the errors are measured "
                       "against the exact solution at this time)"),
    "max_mach_number": (("time",), "1", "maximum fluid particle speed divided by the sound "
                        "speed c0"),
    "snapshot_time": (("snapshot",), "s", "time of the particle snapshot"),
    **{f"position_{c}": (("snapshot", "particle"), "m", f"fluid particle {c} position")
       for c in AXES},
    **{f"velocity_{c}": (("snapshot", "particle"), "m s-1", f"fluid particle {c} velocity")
       for c in AXES},
    "density": (("snapshot", "particle"), "kg m-3", "fluid particle density"),
    "pressure": (("snapshot", "particle"), "Pa", "fluid particle pressure"),
    **{f"wall_position_{c}": (("wall_particle",), "m", f"wall particle {c} position")
       for c in AXES},
}
#: what a scene with open ends records (sph.open_ends, sph.measure): over time, and along x
OPEN_SERIES = {
    "particles_in_domain": ("1", "fluid particles in the domain, buffers included"),
    "particles_fluid": ("1", "fluid particles between the inlet and outlet planes"),
    "particles_inlet": ("1", "particles in the inlet buffer"),
    "particles_outlet": ("1", "particles in the outlet buffer"),
    "particles_created": ("1", "particles created at the inlet since t = 0"),
    "particles_removed": ("1", "particles removed beyond the buffers since t = 0"),
    "mass_in_domain": ("kg m-1", "mass of the fluid particles (per unit depth in 2D)"),
    "mass_balance_error": ("1", "(mass in domain - (initial + created - removed)) / initial"),
    "flow_rate": ("m2 s-1", "flow rate per unit depth through the middle of the channel"),
    "pressure_at_inlet": ("Pa", "mean pressure of the fluid within one support of the inlet"),
    "pressure_at_outlet": ("Pa", "mean pressure of the fluid within one support of the outlet"),
    "centreline_offset2": ("m2", "mean squared distance of the centre-line particles from the axis"),
}
OPEN_LINES = {
    "centreline_along_x": ("m s-1", "x velocity of the fluid near the axis, per bin along x"),
    "pressure_along_x": ("Pa", "mean pressure of the fluid per bin along x"),
    "development_along_x": ("1", "centre-line speed over the developed one of the bin's own "
                            "flux (1 where the profile has developed), per bin along x"),
}
PARTICLE_KIND = ("1", "particle kind: 0 fluid, 1 inlet buffer, 2 outlet buffer, -1 absent "
                 "(the count changes; snapshots are padded)")
DERIVED_UNITS = {"dx": "m", "h": "m", "support_radius": "m", "segment_length": "m", "dt": "s",
                 "explicit_dt": "s", "accuracy_dt": "s", "reference_dt": "s",
                 "c0": "m s-1", "divergence_time": "s", "reference_speed": "m s-1",
                 "wall_seconds": "s", "compile_seconds": "s", "relaxation_seconds": "s",
                 "shift_diffusivity": "m2 s-1",
                 "background_pressure_applied": "Pa", "buffer_depth_m": "m",
                 "pressure_drop_applied": "Pa", "pressure_gradient_force": "m s-2",
                 "durst_entrance_length": "m"}


def attribute(value):
    """netCDF attributes hold no None or bool."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return ""
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    return value


def to_dataset(records, snapshots, scene, params, derived) -> xr.Dataset:
    time = np.array([r["time"] for r in records], dtype=float)
    dim = scene.dim
    n_fluid = max((len(s["position"]) for s in snapshots), default=0)  # open ends: varies

    def series(name):
        return np.array([r[name] for r in records], dtype=float).reshape(len(records))

    def snap(field, column=None, fill=np.nan):
        out = np.full((len(snapshots), n_fluid), fill, dtype=float)
        for k, s in enumerate(snapshots):
            values = s[field] if column is None else s[field][:, column]
            out[k, : len(values)] = values
        return out

    data = {name: series(name) for name in
            ("error_l2", "error_max", "error_thesis", "mean_velocity_x", "max_density_deviation",
             "max_mach_number", "closest_pair_spacing", "simulated_time")}
    data["snapshot_time"] = np.array([s["time"] for s in snapshots], dtype=float)
    for k in range(dim):
        data[f"position_{AXES[k]}"] = snap("position", k)
        data[f"velocity_{AXES[k]}"] = snap("velocity", k)
        data[f"wall_position_{AXES[k]}"] = scene.wall_position[:, k]
    data["density"], data["pressure"] = snap("density"), snap("pressure")
    variables = {name: (VARIABLES[name][0], values, {"units": VARIABLES[name][1],
                                                     "long_name": VARIABLES[name][2]})
                 for name, values in data.items()}
    coords = {"time": ("time", time, {"units": "s", "long_name": "simulated time",
                                      "standard_name": "time"})}
    profile = scene.profile
    if profile is not None:
        bins = len(profile.edges) - 1
        for name in ("velocity_profile", "velocity_profile_exact"):
            values = np.array([r[name] for r in records], dtype=float).reshape(len(records), bins)
            dims = tuple(profile.name if d == "profile" else d for d in VARIABLES[name][0])
            variables[name] = (dims, values, {"units": VARIABLES[name][1],
                                              "long_name": VARIABLES[name][2]})
        coords[profile.name] = (profile.name, 0.5 * (profile.edges[1:] + profile.edges[:-1]),
                                {"units": "m", "long_name": profile.long_name})
    for name, (units, long_name) in scene.extra_variables.items():
        variables[name] = (("time",), series(name), {"units": units, "long_name": long_name})
    if scene.open_ends is not None:
        for name, (units, long_name) in OPEN_SERIES.items():
            variables[name] = (("time",), series(name), {"units": units, "long_name": long_name})
        centres = 0.5 * (scene.axial.edges[1:] + scene.axial.edges[:-1])
        for name, (units, long_name) in OPEN_LINES.items():
            values = np.array([r[name] for r in records], dtype=float).reshape(
                len(records), len(centres))
            variables[name] = (("time", "x"), values, {"units": units, "long_name": long_name})
        coords["x"] = ("x", centres, {"units": "m", "long_name": scene.axial.long_name})
        variables["particle_kind"] = (("snapshot", "particle"), snap("kind", fill=-1).astype(
            np.int8), {"units": PARTICLE_KIND[0], "long_name": PARTICLE_KIND[1]})
    import xarray as xr

    ds = xr.Dataset(variables, coords=coords)
    ds.attrs.update({name: attribute(params[name]) for name in PARAMETERS if name in params})
    ds.attrs.update({name: attribute(value) for name, value in derived.items()})
    ds.attrs["profile_coordinate"] = profile.name if profile is not None else ""
    ds.attrs["units_of_attributes"] = "; ".join(
        [f"{n}: {p.unit}" for n, p in PARAMETERS.items() if p.unit != "-"]
        + [f"{n}: {u}" for n, u in DERIVED_UNITS.items()]
        + [f"{n}: {u}" for n, u in scene.attribute_units.items()])
    ds.attrs.update(
        Conventions="CF-1.8", title=f"SPH {params['scene']} case, kernel {params['kernel']}",
        sph_version=__version__, source="sph (weakly compressible SPH)", **platform_provenance(),
        history=f"{datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}"
                f" created by sph {__version__}")
    return ds


def platform_provenance() -> dict[str, str]:
    """What the bits depend on besides the config: package versions, the CPU numba
    compiled the loops for and the SIMD targets numpy dispatches to (README, "Same numbers
    on another machine")."""
    import platform

    import llvmlite
    import numba
    import numpy as np
    from llvmlite import binding

    targets = numpy_cpu_targets()
    numpy_simd = " ".join(targets[0] + targets[1]) if targets else "unknown"
    return dict(
        software_versions=f"python {platform.python_version()}, numpy {np.__version__}, "
                          f"numba {numba.__version__}, llvmlite {llvmlite.__version__}",
        compiled_for_cpu=numba.config.CPU_NAME or binding.get_host_cpu_name(),
        numpy_simd=numpy_simd, machine=platform.machine())


def numpy_cpu_targets() -> tuple[list[str], list[str]] | None:
    """(numpy's build baseline, the SIMD targets above it that this CPU runs and numpy
    dispatches to), from numpy's private tables (numpy._core, numpy.core in 1.x); None
    where neither has them."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:
        try:
            from numpy.core import _multiarray_umath as umath  # numpy 1.x
        except ImportError:
            return None
    try:
        baseline = list(umath.__cpu_baseline__)
        dispatched = [name for name in umath.__cpu_dispatch__
                      if umath.__cpu_features__.get(name) and name not in baseline]
    except AttributeError:
        return None
    return baseline, dispatched


#: kernel file systems: nothing written there is a file, and as root some even take a
#: new one (a tmpfs under /sys/fs/cgroup did here), so they are refused by path
KERNEL_FILE_SYSTEMS = (Path("/proc"), Path("/sys"))
#: how much of the target's name a temporary's name keeps (file names end at 255 bytes)
NAME_KEPT = 100
#: status of a file while it is written; the real one is set last (write_dataset)
WRITING = "incomplete (being written)"


def check_output_path(path) -> Path:
    """Refuse (ParameterError naming --out), before any work, an output path that is
    not a regular file or a new name (a directory, device, FIFO or socket), lies in /proc
    or /sys, or whose folder does not take a new file: a temporary file is created there,
    written and removed (in the nearest folder of the path that exists: write_dataset
    creates the missing ones, a refused case leaves none)."""
    path = Path(path)

    def refuse(allowed):
        return ParameterError("--out", str(path), allowed)

    try:
        mode = path.stat().st_mode  # follows a symbolic link to what it names
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    except OSError as error:
        raise refuse(f"a usable file path ({error.strerror})") from None
    if mode is not None and stat.S_ISDIR(mode):
        raise refuse("a file path (this is a directory)")
    if mode is not None and not stat.S_ISREG(mode):
        raise refuse(f"a regular file or a path that does not exist yet (this is a "
                     f"{_file_kind(mode)})")
    folder = path.absolute().parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise refuse(f"a path whose folders can be created ({folder} is not a directory)")
    real = folder.resolve()
    for system in KERNEL_FILE_SYSTEMS:
        if real == system or system in real.parents:
            raise refuse(f"a path outside {' and '.join(map(str, KERNEL_FILE_SYSTEMS))} "
                         f"({real} is on a kernel file system, not a place for files)")
    try:
        with _signals_held():
            handle, probe = _temporary(path, folder)
            try:
                os.write(handle, b"\0")
            finally:
                os.close(handle)
                os.unlink(probe)
    except OSError as error:
        raise refuse(f"a path in a folder that takes new files ({folder}: "
                     f"{error.strerror})") from None
    return path


def _file_kind(mode: int) -> str:
    for test, kind in ((stat.S_ISCHR, "character device"), (stat.S_ISBLK, "block device"),
                       (stat.S_ISFIFO, "FIFO"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return kind
    return "special file"


def _temporary_prefix(path: Path) -> str:
    return f".{path.name[:NAME_KEPT]}."


def _temporary(path: Path, folder: Path) -> tuple[int, str]:
    """A new temporary file for ``path`` in ``folder``: hidden, ending in .tmp (so no
    ``*.nc`` pattern or target matches it) and naming its writer, pid@host, so that a
    later write can tell a stale one (write_dataset removes those)."""
    owner = f"{os.getpid()}@{socket.gethostname()}."
    return tempfile.mkstemp(prefix=_temporary_prefix(path) + owner, suffix=".tmp", dir=folder)


def _remove_stale_temporaries(path: Path) -> None:
    """Remove the temporaries of ``path`` that no running process on this host writes:
    those a SIGKILL, a power cut or a lost node left (one target is never written from
    two hosts at once: Snakemake locks its outputs)."""
    prefix, host = _temporary_prefix(path), socket.gethostname()
    for candidate in path.parent.glob(glob.escape(prefix) + "*.tmp"):
        owner = candidate.name[len(prefix):].rsplit(".", 2)[0]  # pid@host.XXXXXXXX.tmp
        pid, _, where = owner.partition("@")
        if where == host and pid.isdigit() and _running(int(pid)):
            continue
        candidate.unlink(missing_ok=True)


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def write_dataset(ds: xr.Dataset, path) -> Path:
    """Write compressed netCDF4 under a temporary name, then rename over ``path``.

    Whatever interrupts it (an error, or a SIGTERM/SIGINT whose handler raises),
    ``path`` keeps its previous content and no temporary file is left: the steps
    that create, rename and remove the temporary file run with those signals held
    back until they are done. A SIGKILL can leave the temporary file; its name
    matches no case, its ``status`` reads "incomplete" (the real one is written last)
    and the next write to ``path`` removes it. The file gets the mode the umask gives
    (mkstemp's is 0600).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_temporaries(path)
    encoding = {name: {"zlib": True, "complevel": 4} for name in ds.data_vars}
    status = ds.attrs.get("status")
    temporary = None
    try:
        with _signals_held():
            handle, temporary = _temporary(path, path.parent)
            os.close(handle)
        staged = ds if status is None else ds.assign_attrs(status=WRITING)
        staged.to_netcdf(temporary, engine="netcdf4", encoding=encoding)
        if status is not None:
            import netCDF4

            with netCDF4.Dataset(temporary, "a") as written:
                written.setncattr("status", status)
        os.chmod(temporary, 0o666 & ~_umask())
        with _signals_held():
            os.replace(temporary, path)
            temporary = None
    except BaseException:
        with _signals_held():
            if temporary is not None:
                Path(temporary).unlink(missing_ok=True)
        raise
    return path


HELD_SIGNALS = (signal.SIGTERM, signal.SIGINT)


@contextlib.contextmanager
def _signals_held():
    """SIGTERM and SIGINT are recorded, not acted on, inside the block, then
    delivered to the previous handlers once it is left (main thread only: elsewhere
    Python runs no signal handlers and the block is a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []
    previous = {sig: signal.signal(sig, lambda signum, frame: pending.append(signum))
                for sig in HELD_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        for signum in dict.fromkeys(pending):
            signal.raise_signal(signum)


def _umask() -> int:
    try:  # Linux >= 4.7: read it without changing it
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def read_dataset(path) -> xr.Dataset:
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()
