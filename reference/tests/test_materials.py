"""Sanity of cantera's properties (not tuned): air at 300 K and 1 atm against textbook values,
and the committed reference/data/materials.toml against a fresh run."""

import tomllib

import pytest

import materials


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    path = tmp_path_factory.mktemp("m") / "materials.toml"
    materials.write(path, 300.0, 101325.0)
    with path.open("rb") as f:
        return tomllib.load(f)


def test_air_300K_1atm(fresh):
    a = fresh["air"]
    assert rel(a["c_p"], 1005.0) < 0.03
    assert rel(a["c_v"], 718.0) < 0.03
    assert rel(a["rho"], 1.177) < 0.03
    assert rel(a["k"], 0.026) < 0.05
    assert rel(a["mu"], 1.85e-5) < 0.05
    assert rel(a["c_p"] / a["c_v"], 1.4) < 0.01


def test_water_300K_1atm(fresh):
    w = fresh["water"]
    assert rel(w["rho"], 996.5) < 0.01
    assert rel(w["c_p"], 4180.0) < 0.01
    assert rel(w["k"], 0.61) < 0.03
    assert rel(w["mu"], 8.5e-4) < 0.05


def test_heptane_vapour(fresh):
    h = fresh["n-heptane"]
    # ideal gas: rho = p M / (R T), M = 100.2 g/mol; c_p - c_v = R/M
    assert rel(h["rho"], 101325.0 * 0.100203 / (8.314462618 * 300.0)) < 1e-3
    assert rel(h["c_p"] - h["c_v"], 8.314462618 / 0.100203) < 1e-3
    assert 1500.0 < h["c_p"] < 1800.0
    # not available from cantera: left out rather than invented
    assert "k" not in h and "mu" not in h


def test_committed_file_is_reproduced(fresh):
    with open(materials.DATA, "rb") as f:
        committed = tomllib.load(f)
    assert committed.keys() == fresh.keys()
    for fluid in committed:
        assert committed[fluid].keys() == fresh[fluid].keys()
        for key, v in committed[fluid].items():
            assert rel(v, fresh[fluid][key]) < 1e-12, (fluid, key)
