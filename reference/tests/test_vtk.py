"""`study --vtk` read back by VTK's own XML readers, every value against the CSV of the same run.

The binary is target/release/elpmp-bench (or $ELPMP_BENCH); .ci/run builds it before this suite
runs. Without it the tests are skipped, except under CI, where that is a failure."""

import csv
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPolyDataReader

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ELPMP_BENCH", REPO / "target" / "release" / "elpmp-bench"))


def study(tmp_path_factory, case, schemes, resolutions=None):
    if not BIN.is_file():
        if os.environ.get("CI"):
            pytest.fail(f"{BIN} is missing: build it with `cargo build --release`")
        pytest.skip(f"{BIN} is missing: build it with `cargo build --release`")
    out = tmp_path_factory.mktemp(case.replace(":", "-")) / "study"
    args = [str(BIN), "study", case, "--vtk", "--schemes", schemes, "--out", str(out)]
    if resolutions:
        args += ["--resolutions", resolutions]
    subprocess.run(args, cwd=REPO, check=True, capture_output=True, text=True)
    return out


def rows(path, **where):
    with open(path, newline="") as f:
        return [r for r in csv.DictReader(f) if all(r[k] == v for k, v in where.items())]


def collection(pvd):
    """(time, part, path) of every dataset of a .pvd file."""
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), int(d.get("part")), pvd.parent / d.get("file")) for d in root.iter("DataSet")]


def read(path):
    reader = vtkXMLPolyDataReader() if path.suffix == ".vtp" else vtkXMLImageDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    return reader.GetOutput()


def arrays(data):
    return {data.GetArrayName(i): vtk_to_numpy(data.GetArray(i)) for i in range(data.GetNumberOfArrays())}


def cell_grid(image, name):
    """A cell array of ImageData as [nx, ny, nz]."""
    nx, ny, nz = (d - 1 for d in image.GetDimensions())
    return arrays(image.GetCellData())[name].reshape((nz, ny, nx) + (-1,)).squeeze(-1).transpose(2, 1, 0)


@pytest.fixture(scope="module")
def slab(tmp_path_factory):
    return study(tmp_path_factory, "slab", "elpmp,bquick", "30")


@pytest.fixture(scope="module")
def mixing(tmp_path_factory):
    return study(tmp_path_factory, "mixing-layer:coarse", "elpmp,bquick")


@pytest.mark.parametrize("scheme, parts", [("elpmp", {0, 1}), ("bquick", {0})])
def test_slab_collection_lists_every_output_time(slab, scheme, parts):
    entries = collection(slab / "vtk" / f"{scheme}-30.pvd")
    times = sorted({float(r["time_s"]) for r in rows(slab / "outputs.csv", scheme=scheme, resolution="30")})
    assert sorted({t for t, _, _ in entries}) == times
    assert len(times) == 5
    for t in times:
        assert {p for tt, p, _ in entries if tt == t} == parts
    for t, _, f in entries:
        field = arrays(read(f).GetFieldData())
        assert field["TIME"][0] == t


def test_slab_particles_are_the_csv_samples(slab):
    """Every particle in the first z layer, in the CSV's order, position, phase, T and reference
    bit for bit; ids are the sample indices; the particles fill the whole box."""
    profiles = slab / "profiles.csv"
    for t, part, f in collection(slab / "vtk" / "elpmp-30.pvd"):
        if part != 1:
            continue
        poly = read(f)
        xyz = vtk_to_numpy(poly.GetPoints().GetData())
        a = arrays(poly.GetPointData())
        assert poly.GetNumberOfVerts() == len(xyz) == 30 * 10 * 3
        np.testing.assert_array_equal(a["id"], np.arange(len(xyz)))
        layer = xyz[:, 2] < 0.05
        want = [r for r in rows(profiles, scheme="elpmp", resolution="30") if float(r["time_s"]) == t]
        assert len(want) == layer.sum() > 0
        for col, got in [("x_m", xyz[layer, 0]), ("y_m", xyz[layer, 1]), ("z_m", xyz[layer, 2]),
                         ("t_K", a["T"][layer]), ("t_exact_K", a["T_reference"][layer]),
                         ("phase", a["phase"][layer])]:
            np.testing.assert_array_equal(got, np.array([float(r[col]) for r in want]), err_msg=f"{col} at {t}")
        field = arrays(poly.GetFieldData())
        assert 0 <= field["consistency_mean"][0] <= field["consistency_max"][0] < 0.1
        # each particle's |phi - 1|: its largest and mean are the step's measured ones
        c = a["consistency"]
        assert len(c) == len(xyz)
        assert c.max() == field["consistency_max"][0]
        assert abs(c.mean() - field["consistency_mean"][0]) <= 1e-12 * field["consistency_mean"][0]


def test_slab_mesh_is_the_finite_volume_cells(slab):
    """BQUICK's cells are its samples: the mesh T of cell (i, j, 0) is the CSV's T at that
    cell's centre, and the phase fraction is its phase; the shear v(x) is the velocity."""
    for t, _, f in collection(slab / "vtk" / "bquick-30.pvd"):
        image = read(f)
        assert image.GetDimensions() == (31, 11, 4)
        dx = image.GetSpacing()[0]
        T, phase, vel = (cell_grid(image, "T"), cell_grid(image, "phase_fraction"),
                         arrays(image.GetCellData())["velocity"])
        want = [r for r in rows(slab / "profiles.csv", scheme="bquick", resolution="30") if float(r["time_s"]) == t]
        assert len(want) == 30 * 10
        for r in want:
            i, j = int(float(r["x_m"]) / dx), int(float(r["y_m"]) / dx)
            # to_mesh's weighted mean of one cell, w T / w, may round T by an ulp
            assert T[i, j, 0] == pytest.approx(float(r["t_K"]), rel=1e-15)
            assert phase[i, j, 0] == float(r["phase"])
        # Eq. 13 of the case: v = (2 x_m - x) / (2 x_m) dx / dt with x_m = 0.75 m, in y only,
        # the same along y and z, linear in x down to 0 at the wall x = 1.5 m
        assert vel.shape == (30 * 10 * 3, 3)
        assert np.all(vel[:, 0] == 0) and np.all(vel[:, 2] == 0)
        v = vel[:, 1].reshape(3, 10, 30)
        assert np.all(v == v[:1, :1, :])
        x = (np.arange(30) + 0.5) * dx
        np.testing.assert_allclose(v[0, 0] / (1.5 - x), v[0, 0, 0] / (1.5 - x[0]), rtol=1e-9)
        assert v[0, 0, 0] > 0


def test_slab_particle_mesh_is_the_particles_mean(slab):
    """The particles' T on the mesh: the heat-capacity-weighted mean of the particles in each cell."""
    for t, part, f in collection(slab / "vtk" / "elpmp-30.pvd"):
        if part != 0:
            continue
        image = read(f)
        dx = image.GetSpacing()[0]
        poly = read(f.with_name(f.name.replace("mesh_", "particles_").replace(".vti", ".vtp")))
        xyz = vtk_to_numpy(poly.GetPoints().GetData())
        a = arrays(poly.GetPointData())
        idx = np.floor(xyz / dx).astype(int)
        T = cell_grid(image, "T")
        num, den = np.zeros(T.shape), np.zeros(T.shape)
        np.add.at(num, tuple(idx.T), a["heat_capacity"] * a["T"])
        np.add.at(den, tuple(idx.T), a["heat_capacity"])
        with np.errstate(invalid="ignore"):
            mean = num / den
        # a cell without a particle is NaN in both
        np.testing.assert_allclose(T, mean, rtol=0, atol=1e-12)
        assert np.isfinite(T).sum() > 0.9 * T.size


def test_mixing_layer_mesh_is_the_fields_csv(mixing):
    """The mesh T averaged over z is fields.csv (both schemes, every output); the velocity at the
    start is the tanh layer's, -dU/2 below and +dU/2 above."""
    fields = mixing / "fields.csv"
    for scheme in ("elpmp", "bquick"):
        entries = [e for e in collection(mixing / "vtk" / f"{scheme}-48.pvd") if e[1] == 0]
        assert len(entries) == 6
        for t, _, f in entries:
            image = read(f)
            T = cell_grid(image, "T")
            finite = np.isfinite(T)
            mean = np.where(finite.any(axis=2), np.where(finite, T, 0).sum(axis=2) / np.maximum(finite.sum(axis=2), 1),
                            np.nan)
            want = [r for r in rows(fields, scheme=scheme, resolution="48") if float(r["time_s"]) == t]
            assert len(want) == 48 * 48
            for r in want:
                got, exp = mean[int(r["i"]), int(r["j"])], float(r["t_K"])
                assert got == pytest.approx(exp, abs=1e-9) or (np.isnan(got) and np.isnan(exp))
            assert image.GetCellData().GetArray("velocity").GetNumberOfComponents() == 3
        u = cell_grid_vector(read(entries[0][2]), "velocity")[..., 0]
        assert u[:, 0, :].mean() == pytest.approx(-0.5, abs=1e-3)
        assert u[:, -1, :].mean() == pytest.approx(0.5, abs=1e-3)


def cell_grid_vector(image, name):
    nx, ny, nz = (d - 1 for d in image.GetDimensions())
    return arrays(image.GetCellData())[name].reshape(nz, ny, nx, 3).transpose(2, 1, 0, 3)
