"""A Python pinch loop reads the same wrenches as `deform run`: every row of the
loop, formatted as `series.csv` formats numbers, equals the command line's row byte
for byte (and `deform.run` writes the command line's file byte for byte)."""

from __future__ import annotations

from pathlib import Path

import deform

from conftest import cli, series_num


def python_series(scene: str, threads: int) -> list[str]:
    """The pinch loop: step the scene to its end time, one `series.csv` row per step
    from the stepping API (wrenches negated: series.csv has the force on the
    material, tool_wrench the force on the tool)."""
    sim = deform.Simulation(scene, threads=threads)
    tools = sim.tool_names
    rows = []
    end = 0.09  # the scene's end_time; fixed dt = 2.5e-4 s, so 360 steps
    n = round(end / sim.dt)
    for _ in range(n):
        dt = sim.dt
        sim.step()
        d = sim.diagnostics()
        wrenches = [sim.tool_wrench(t) for t in tools]
        cells = [str(sim.steps), series_num(sim.time), series_num(dt)]
        cells += [series_num(d["kinetic_energy"]), series_num(d["elastic_energy"])]
        cells += [series_num(x) for x in (*d["momentum"], *d["center_of_mass"])]
        cells += [series_num(-x) for f, _ in wrenches for x in f]
        cells += [series_num(-x) for _, t in wrenches for x in t]
        rows.append(",".join(cells))
    return rows


def test_pinch_loop_equals_deform_run_series(deform_bin, pinch_scene, tmp_path: Path):
    cli(deform_bin, "run", pinch_scene, "--out", str(tmp_path / "cli"), "--threads", "2", "--quiet")
    lines = (tmp_path / "cli" / "series.csv").read_text().splitlines()
    header, rows = lines[0], lines[1:]
    assert header.split(",")[11:17] == [
        "table_fx", "table_fy", "table_fz", "left_finger_fx", "left_finger_fy", "left_finger_fz",
    ]
    ours = python_series(pinch_scene, threads=1)
    assert len(ours) == len(rows) == 360
    for k, (a, b) in enumerate(zip(ours, rows)):
        assert a == b, f"row {k + 1} differs:\n python {a}\n deform {b}"
    # The trace is not trivially zero: the fingers squeeze the dough (grip > 1 N at
    # some step) and the table carries it.
    left_fx = [float(r.split(",")[14]) for r in rows]
    assert max(left_fx) > 1.0


def test_deform_run_writes_the_cli_files(deform_bin, pinch_scene, tmp_path: Path):
    cli(deform_bin, "run", pinch_scene, "--out", str(tmp_path / "cli"), "--threads", "1", "--quiet")
    summary = deform.run(pinch_scene, out=str(tmp_path / "py"), threads=2)
    a = (tmp_path / "cli" / "series.csv").read_bytes()
    b = (tmp_path / "py" / "series.csv").read_bytes()
    assert a == b
    assert summary["steps"] == 360
    assert summary["stop_reason"] == "completed"
    assert summary["frames"] == len(list((tmp_path / "py").glob("frame_*.vtu")))
    for f in sorted((tmp_path / "cli").glob("*.vtu")):
        assert f.read_bytes() == (tmp_path / "py" / f.name).read_bytes()
