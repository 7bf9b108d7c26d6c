"""Check that two pipeline runs produced the same case data.

    python tests/slurm/compare_outputs.py RESULTS_A RESULTS_B

Every netCDF file under A must exist under B (same relative path) and the other
way round; in each pair the data variables and coordinates must be equal
(values, dims, NaNs in the same places) and so must the attributes, except the
ones that depend on when and how fast the run went (wall-clock time, history).
CSV tables are compared the same way, column by column.
Exit status 0 when equal, 1 with a list of the differences otherwise.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import xarray as xr

#: attributes, variables and table columns that legitimately differ between two runs of
#: the same case (how long it took, numba's compilation included, when, where: a Slurm job
#: sees the cores of its allocation, so cpu_cores_available, threads_used and a threads
#: warning differ, and the nodes' CPUs may differ: the same bits are then the check)
VOLATILE = {"wall_seconds", "compile_seconds", "relaxation_seconds", "history",
            "date_created", "hostname", "cpu_cores_available", "threads_used", "warnings",
            "compiled_for_cpu", "numpy_simd", "machine"}


def _equal(a: xr.DataArray, b: xr.DataArray) -> bool:
    if a.dims != b.dims or a.shape != b.shape:
        return False
    x, y = a.values, b.values
    if x.dtype.kind in "fc":
        return bool(np.array_equal(x, y, equal_nan=True))
    return bool(np.array_equal(x, y))


def _same_attr(x, y) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype.kind in "fc" and y.dtype.kind in "fc":
        return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True))
    return x.shape == y.shape and bool(np.array_equal(x, y))


def compare_file(a: Path, b: Path) -> list[str]:
    problems = []
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        for kind, va, vb in (("variable", da.data_vars, db.data_vars),
                             ("coordinate", da.coords, db.coords)):
            if set(va) != set(vb):
                problems.append(f"{kind}s differ: {sorted(set(va) ^ set(vb))}")
            for name in sorted((set(va) & set(vb)) - VOLATILE):
                if not _equal(va[name], vb[name]):
                    problems.append(f"{kind} {name} differs")
        attrs_a = {k: v for k, v in da.attrs.items() if k not in VOLATILE}
        attrs_b = {k: v for k, v in db.attrs.items() if k not in VOLATILE}
        for key in sorted(set(attrs_a) | set(attrs_b)):
            if key not in attrs_a or key not in attrs_b:
                problems.append(f"attribute {key} only in one file")
            elif not _same_attr(attrs_a[key], attrs_b[key]):
                problems.append(f"attribute {key}: {attrs_a[key]!r} != {attrs_b[key]!r}")
        if not da.data_vars:
            problems.append("no data variables")
    return problems


def compare_csv(a: Path, b: Path) -> list[str]:
    import pandas as pd

    ta, tb = pd.read_csv(a), pd.read_csv(b)
    if list(ta.columns) != list(tb.columns):
        return [f"columns differ: {sorted(set(ta.columns) ^ set(tb.columns))}"]
    if len(ta) != len(tb):
        return [f"{len(ta)} rows != {len(tb)} rows"]
    return [f"column {c} differs" for c in ta.columns
            if c not in VOLATILE and not ta[c].equals(tb[c])]


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root_a, root_b = map(Path, argv)
    failures = []
    counts = {}
    for pattern, compare in (("*.nc", compare_file), ("*.csv", compare_csv)):
        files_a = {p.relative_to(root_a) for p in root_a.rglob(pattern)}
        files_b = {p.relative_to(root_b) for p in root_b.rglob(pattern)}
        counts[pattern] = len(files_a & files_b)
        if pattern == "*.nc" and not files_a:
            failures.append(f"no netCDF files under {root_a}")
        for only in sorted(files_a ^ files_b):
            failures.append(f"{only}: only under {root_a if only in files_a else root_b}")
        for rel in sorted(files_a & files_b):
            failures.extend(f"{rel}: {p}" for p in compare(root_a / rel, root_b / rel))
    if failures:
        print("outputs differ:\n  " + "\n  ".join(failures))
        return 1
    print(f"{counts['*.nc']} netCDF files and {counts['*.csv']} CSV tables carry the same "
          f"data under {root_a} and {root_b}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
