"""`deform.curves` equals `deform curves`, and `deform.materials` lists the catalogue of
`deform materials`."""

from __future__ import annotations

import numpy as np
import pytest

import deform

from conftest import cli, rust_display

CASES = [
    ("neo-hookean", {"mu": 100.0, "lambda": 27.78}, "uniaxial", "nominal"),
    ("neo-hookean", {"youngs_modulus": 3.0e4, "poisson_ratio": 0.45}, "equibiaxial", "cauchy"),
    ("fixed-corotated", {"mu": 100.0, "lambda": 400.0}, "planar", "nominal"),
    ("stvk", {"mu": 100.0, "lambda": 27.78}, "principal", "nominal"),
]


@pytest.mark.parametrize("model,params,mode,stress", CASES)
def test_curves_equal_the_command_line(deform_bin, model, params, mode, stress):
    args = ["curves", "--material", model]
    for k, v in params.items():
        args += ["--param", f"{k}={v!r}"]
    args += ["--mode", mode, "--stress", stress, "--stretch", "0.3:3.0:0.05"]
    lines = cli(deform_bin, *args).stdout.splitlines()
    assert lines[0] == f"stretch,{model}"
    rows = [line.split(",") for line in lines[1:]]
    stretches = [float(r[0]) for r in rows]
    ours = deform.curves(model, params, mode, stretches, stress=stress)
    assert isinstance(ours, np.ndarray) and ours.dtype == np.float64
    assert ours.shape == (len(rows),)
    for (s, cell), x in zip(rows, ours):
        assert rust_display(x) == cell, (s, cell, x)
    assert len(rows) > 40


def test_failed_points_are_nan_where_the_cli_leaves_them_out(deform_bin):
    # StVK in uniaxial tension: beyond a stretch of about 3.2 the lateral solve has no
    # solution; the command line names each omitted stretch on stderr.
    args = ["curves", "--material", "stvk", "--param", "mu=100", "--param", "lambda=27.78"]
    p = cli(deform_bin, *args, "--stretch", "2.0:6.0:0.1")
    listed = [float(line.split(",")[0]) for line in p.stdout.splitlines()[1:]]
    omitted = [
        float(line.split("stretch ")[1].split(" omitted")[0])
        for line in p.stderr.splitlines()
        if "omitted" in line
    ]
    assert omitted and listed
    ours = deform.curves("stvk", {"mu": 100, "lambda": 27.78}, "uniaxial", listed + omitted)
    assert not np.isnan(ours[: len(listed)]).any()
    assert np.isnan(ours[len(listed) :]).all()


def test_materials_lists_the_catalogue(deform_bin):
    text = cli(deform_bin, "materials").stdout
    ms = deform.materials()
    elastic = [m for m in ms if m["kind"] == "elastic"]
    plastic = [m for m in ms if m["kind"] == "plastic"]
    assert {"neo-hookean", "fixed-corotated"} <= {m["name"] for m in elastic}
    assert "von-mises" in {m["name"] for m in plastic}
    for m in elastic:
        assert f"{m['name']}  ({m['origin']})" in text
        for p in m["params"]:
            assert p["name"] in text and p["unit"] is not None
    for m in plastic:
        assert f'plasticity = "{m["name"]}"' in text
