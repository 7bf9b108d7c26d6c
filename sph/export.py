"""Particles of a case file as VTK files for ParaView: ``python -m sph export CASE.nc --vtu DIR``.

Each particle snapshot becomes ``particles_NNNN.vtu`` (points in 3D, z = 0 for planar cases,
one "vertex" cell per particle, point data velocity (3-vector), density, pressure, and in a
case with open ends the particle kind, whose count changes: each file holds the particles of
its snapshot, not the padding); the wall particles go to ``walls.vtu``; ``particles.pvd`` lists the snapshots with their times so
ParaView opens them as one time series.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import xarray as xr

COLLECTION = "particles.pvd"
WALLS = "walls.vtu"


class ExportError(ValueError):
    """The case file cannot be exported (missing, or no particle snapshots)."""


def _points(ds, prefix, index=None):
    """(n, 3) float array from ``{prefix}_x/_y`` and the optional ``{prefix}_z`` (else 0)."""
    def column(axis):
        name = f"{prefix}_{axis}"
        if name not in ds:
            return None
        values = ds[name].values
        return np.asarray(values if index is None else values[index], dtype=float)

    x, y, z = column("x"), column("y"), column("z")
    return np.column_stack([x, y, np.zeros_like(x) if z is None else z])


def _vertex_mesh(points, point_data=None):
    cells = [meshio.CellBlock("vertex", np.arange(len(points)).reshape(-1, 1))]
    return meshio.Mesh(points, cells, point_data=point_data or {})


def _write_collection(path, entries):
    """ParaView's .pvd: a VTKFile of type Collection, one DataSet (timestep, file) per entry."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time, file in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(float(time)), group="", part="0",
                      file=file)
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def export_vtu(case, directory) -> list[Path]:
    """Write the snapshots, the walls and the .pvd of ``case`` under ``directory``.

    Returns the written paths: the snapshot files in time order, ``walls.vtu`` (if the case
    has wall particles) and the .pvd last.
    """
    case, directory = Path(case), Path(directory)
    if not case.is_file():
        raise ExportError(f"case file {case} does not exist")
    with xr.open_dataset(case, decode_times=False, decode_timedelta=False) as ds:
        ds = ds.load()
    if "snapshot_time" not in ds or ds.sizes.get("snapshot", 0) == 0 or "position_x" not in ds:
        raise ExportError(f"case file {case} has no particle snapshots")
    directory.mkdir(parents=True, exist_ok=True)
    written, entries = [], []
    zeros = np.zeros(ds.sizes["particle"])
    for index, time in enumerate(ds["snapshot_time"].values):
        velocity = np.column_stack([
            ds[f"velocity_{axis}"].values[index] if f"velocity_{axis}" in ds else zeros
            for axis in "xyz"]).astype(float)
        data = {"velocity": velocity}
        data.update({name: np.asarray(ds[name].values[index], dtype=float)
                     for name in ("density", "pressure") if name in ds})
        points = _points(ds, "position", index)
        present = np.isfinite(points).all(axis=1)  # open ends: the snapshot's own particles
        if "particle_kind" in ds:
            data["kind"] = ds["particle_kind"].values[index].astype(np.int32)
            present &= data["kind"] >= 0
        data = {name: values[present] for name, values in data.items()}
        path = directory / f"particles_{index:04d}.vtu"
        meshio.write(path, _vertex_mesh(points[present], data))
        written.append(path)
        entries.append((time, path.name))
    if "wall_position_x" in ds:
        path = directory / WALLS
        meshio.write(path, _vertex_mesh(_points(ds, "wall_position")))
        written.append(path)
    path = directory / COLLECTION
    _write_collection(path, entries)
    written.append(path)
    return written
