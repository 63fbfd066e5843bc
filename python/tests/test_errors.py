"""Every exception type from a bad scene, a bad parameter and a bad call, with the
command line's message and location; panics become exceptions; the GIL is released
while stepping."""

from __future__ import annotations

import json
import math
import threading
import time
from pathlib import Path

import pytest

import deform

from conftest import cli


def variant(pinch_scene: str, tmp_path: Path, name: str, old: str, new: str) -> str:
    text = Path(pinch_scene).read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return str(path)


def cli_error(deform_bin: str, *args: str) -> str:
    """The command line's error line without `error: `, and its exit code."""
    p = cli(deform_bin, *args, check=False)
    assert p.returncode == 2, p
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    return line[len("error: ") :]


# -- SceneError: a bad scene --------------------------------------------------------


def test_bad_scene_value_is_a_located_scene_error(deform_bin, pinch_scene, tmp_path):
    path = variant(pinch_scene, tmp_path, "bad_dx.toml", "dx = 0.006", "dx = -0.006")
    expected = cli_error(deform_bin, "run", path, "--out", str(tmp_path / "o"))
    with pytest.raises(deform.SceneError) as e:
        deform.Simulation(path)
    assert str(e.value) == expected
    assert str(e.value).startswith(f"{path}:18:")  # line of `dx`
    with pytest.raises(deform.SceneError) as e2:
        deform.run(path, out=str(tmp_path / "o2"))
    assert str(e2.value) == expected


def test_toml_syntax_error_from_text_is_located():
    with pytest.raises(deform.SceneError, match=r"^my_scene:2:"):
        deform.Simulation.from_toml("[simulation]\nend_time = = 1\n", origin="my_scene")


def test_missing_scene_file_is_a_scene_error(tmp_path):
    with pytest.raises(deform.SceneError, match="cannot read"):
        deform.Simulation(str(tmp_path / "nope.toml"))


# -- MaterialError: a bad parameter -------------------------------------------------


def test_bad_material_parameter_is_a_located_material_error(deform_bin, pinch_scene, tmp_path):
    path = variant(pinch_scene, tmp_path, "bad_nu.toml", "poisson_ratio = 0.4", "poisson_ratio = 0.7")
    expected = cli_error(deform_bin, "run", path, "--out", str(tmp_path / "o"))
    with pytest.raises(deform.MaterialError) as e:
        deform.Simulation(path)
    assert str(e.value) == expected
    assert str(e.value).startswith(f"{path}:25:")  # line of poisson_ratio
    assert "poisson_ratio" in str(e.value)
    with pytest.raises(deform.MaterialError) as e2:
        deform.run(path, out=str(tmp_path / "o2"))
    assert str(e2.value) == expected


def test_bad_curve_parameter_is_the_cli_material_error(deform_bin):
    expected = cli_error(
        deform_bin, "curves", "--material", "neo-hookean", "--param", "mu=-1", "--param", "lambda=3"
    )
    with pytest.raises(deform.MaterialError) as e:
        deform.curves("neo-hookean", {"mu": -1.0, "lambda": 3.0}, "uniaxial", [1.0, 1.1])
    assert str(e.value) == expected
    with pytest.raises(deform.MaterialError, match="unknown material model `rubbery`"):
        deform.curves("rubbery", {}, "uniaxial", [1.0])
    with pytest.raises(ValueError, match="mode"):
        deform.curves("neo-hookean", {"mu": 1.0, "lambda": 1.0}, "sideways", [1.0])


# -- StepError: a bad call ----------------------------------------------------------


def test_bad_tool_calls_are_step_errors(pinch_scene):
    sim = deform.Simulation(pinch_scene)
    with pytest.raises(deform.StepError, match="no tool named `thumb`.*left_finger"):
        sim.set_tool_velocity("thumb", [0.0, 0.0, 0.0])
    with pytest.raises(deform.StepError, match="no tool named"):
        sim.tool_wrench("thumb")
    with pytest.raises(deform.StepError, match="finite"):
        sim.set_tool_velocity("left_finger", [math.nan, 0.0, 0.0])
    with pytest.raises(deform.StepError, match="finite"):
        sim.set_tool_pose("left_finger", [0.05, 0.05, math.inf])
    with pytest.raises(deform.StepError, match="corrupt|magic|not a"):
        sim.restore(b"not a checkpoint at all")
    sim.step(2)  # still usable
    assert sim.steps == 2


def test_a_failing_step_is_a_step_error_with_the_cli_message(deform_bin, pinch_scene, tmp_path):
    # A finger driven at 40 m/s: the sticky nodes move faster than the fixed dt allows.
    path = variant(
        pinch_scene,
        tmp_path,
        "fast_finger.toml",
        """motion = "keyframes"
keyframes = [
  { time = 0.0, position = [0.044, 0.048, 0.08] },
  { time = 0.03, position = [0.059, 0.048, 0.08] },
  { time = 0.04, position = [0.059, 0.048, 0.08] },
  { time = 0.09, position = [0.059, 0.058, 0.08] },
]""",
        """motion = "kinematic"
velocity = [40.0, 0.0, 0.0]""",
    )
    p = cli(deform_bin, "run", path, "--out", str(tmp_path / "o"), "--quiet", check=False)
    assert p.returncode == 1
    message = json.loads((tmp_path / "o" / "summary.json").read_text())["message"]
    sim = deform.Simulation(path)
    with pytest.raises(deform.StepError) as e:
        sim.step(1000)
    ours = str(e.value)
    # summary.json: "step N from t = T s failed: <error>; the last good frame is at ..."
    assert message.startswith(ours + "; the last good frame"), (ours, message)
    assert "stable limit" in ours
    with pytest.raises(deform.StepError) as e2:
        deform.run(path, out=str(tmp_path / "o2"))
    cli_line = p.stderr.strip().splitlines()[-1][len("error: ") :]
    assert str(e2.value) == cli_line.replace(str(tmp_path / "o"), str(tmp_path / "o2"))


def test_negative_step_count_is_a_value_error(pinch_scene):
    with pytest.raises(ValueError):
        deform.Simulation(pinch_scene).step(-1)


# -- panics and the GIL -------------------------------------------------------------


@pytest.mark.parametrize("place", ["call", "pool"])
def test_a_rust_panic_becomes_an_internal_error(place):
    with pytest.raises(deform.InternalError, match="deliberate panic"):
        deform._deform._panic_for_tests(place)
    assert issubclass(deform.InternalError, deform.DeformError)
    assert issubclass(deform.DeformError, Exception)
    # The interpreter and the module go on.
    assert deform.materials()


def test_every_exception_derives_from_deform_error():
    for e in (deform.SceneError, deform.MaterialError, deform.StepError, deform.InternalError):
        assert issubclass(e, deform.DeformError)


def test_step_releases_the_gil(pinch_scene):
    sim = deform.Simulation(pinch_scene, threads=1)
    span = {}

    def stepper():
        span["start"] = time.perf_counter()
        sim.step(40)
        span["end"] = time.perf_counter()

    ticks = []
    t = threading.Thread(target=stepper)
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
    t.join()
    inside = [x for x in ticks if span["start"] < x < span["end"]]
    # With the GIL held for the whole call this thread could not run at all while
    # the 40 steps ran; released per step, it keeps ticking.
    assert len(inside) > 100, (len(inside), span["end"] - span["start"])
