"""``python -m sph export CASE.nc --vtu DIR``: snapshots, walls and the .pvd read back."""
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
import xarray as xr

from sph.cli import main
from sph.export import ExportError, export_vtu

TIMES = [0.0, 0.25, 1.5]


def tiny_case(path, three_d=False, snapshots=3, particles=5, walls=4):
    """A hand-made case file with the solver's particle variables (no simulation)."""
    rng = np.random.default_rng(1)
    shape = (snapshots, particles)
    variables = {name: (("snapshot", "particle"), rng.normal(size=shape))
                 for name in ("position_x", "position_y", "velocity_x", "velocity_y", "pressure")}
    variables["density"] = (("snapshot", "particle"), 1000 + rng.normal(size=shape))
    variables["snapshot_time"] = (("snapshot",), np.array(TIMES[:snapshots]), {"units": "s"})
    variables["wall_position_x"] = (("wall_particle",), rng.normal(size=walls))
    variables["wall_position_y"] = (("wall_particle",), rng.normal(size=walls))
    if three_d:
        for name in ("position_z", "velocity_z"):
            variables[name] = (("snapshot", "particle"), rng.normal(size=shape))
        variables["wall_position_z"] = (("wall_particle",), rng.normal(size=walls))
    ds = xr.Dataset(variables)
    ds.to_netcdf(path, engine="netcdf4")
    return ds


@pytest.mark.parametrize("three_d", [False, True])
def test_files_read_back_equal_the_case(tmp_path, three_d):
    ds = tiny_case(tmp_path / "case.nc", three_d)
    written = export_vtu(tmp_path / "case.nc", tmp_path / "vtu")
    names = [p.name for p in written]
    assert names == ["particles_0000.vtu", "particles_0001.vtu", "particles_0002.vtu",
                     "walls.vtu", "particles.pvd"]
    assert all(p.is_file() for p in written)

    def column(name, index=None):
        if name not in ds:
            return np.zeros(ds.sizes["wall_particle" if index is None else "particle"])
        return ds[name].values if index is None else ds[name].values[index]

    for index in range(3):
        mesh = meshio.read(written[index])
        np.testing.assert_array_equal(
            mesh.points, np.column_stack([column(f"position_{a}", index) for a in "xyz"]))
        np.testing.assert_array_equal(
            mesh.point_data["velocity"],
            np.column_stack([column(f"velocity_{a}", index) for a in "xyz"]))
        np.testing.assert_array_equal(mesh.point_data["density"], ds["density"].values[index])
        np.testing.assert_array_equal(mesh.point_data["pressure"], ds["pressure"].values[index])
        assert mesh.cells[0].type == "vertex"
        np.testing.assert_array_equal(mesh.cells[0].data.ravel(), np.arange(5))
    walls = meshio.read(written[3])
    np.testing.assert_array_equal(walls.points,
                                  np.column_stack([column(f"wall_position_{a}") for a in "xyz"]))


def test_pvd_lists_every_snapshot_with_its_time(tmp_path):
    tiny_case(tmp_path / "case.nc")
    written = export_vtu(tmp_path / "case.nc", tmp_path / "vtu")
    root = ET.parse(written[-1]).getroot()
    assert root.get("type") == "Collection"
    datasets = root.find("Collection").findall("DataSet")
    assert [d.get("file") for d in datasets] == [p.name for p in written[:3]]
    assert [float(d.get("timestep")) for d in datasets] == TIMES
    assert all((written[-1].parent / d.get("file")).is_file() for d in datasets)


def test_cli_export(tmp_path, capsys):
    tiny_case(tmp_path / "case.nc")
    assert main(["export", str(tmp_path / "case.nc"), "--vtu", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "particles.pvd").is_file()


def test_cli_export_missing_or_empty_case(tmp_path, capsys):
    assert main(["export", str(tmp_path / "none.nc"), "--vtu", str(tmp_path / "out")]) == 2
    assert "does not exist" in capsys.readouterr().err
    tiny_case(tmp_path / "empty.nc", snapshots=0)
    assert main(["export", str(tmp_path / "empty.nc"), "--vtu", str(tmp_path / "out")]) == 2
    assert "no particle snapshots" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    with pytest.raises(ExportError):
        export_vtu(tmp_path / "empty.nc", tmp_path / "out")
