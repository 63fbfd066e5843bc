"""Parameter sweeps over Ray tasks (``pip install deform[sweep]``).

:func:`sweep` runs one scene at many points (each a dict of scene overrides:
material parameters, tool speeds, resolution, ...) as Ray tasks and gathers each
run's ``summary.json`` and chosen ``series.csv`` columns into a :class:`SweepResult`.
Ray is started locally (``ray.init()``, all cores) unless it already runs; to use a
cluster, call ``ray.init(address=...)`` first or pass ``address=`` (``"auto"`` joins
the cluster this machine is part of). ``docs/python.md`` says how to start a Ray
cluster on a Slurm allocation or a cloud.

Override keys are dotted paths into the scene file, where an array of tables
(``material``, ``collider``, ``probe``) is indexed by the entry's ``name`` and
``body`` by its position (0-based)::

    {"material.dough.youngs_modulus": 4e4,      # [[material]] name = "dough"
     "collider.left_finger.velocity": [0.3, 0, 0],
     "mpm.dx": 0.004,
     "body.0.radius": 0.02,
     "simulation.end_time": 0.05}

:func:`grid` builds the cartesian product of value lists. Every run writes its
files in a scratch folder of the worker (kept under ``out`` when given, on a
shared file system for clusters) and returns only the summary and the columns, so
workers need no shared disk.
"""

from __future__ import annotations

import copy
import csv
import itertools
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.9/3.10
    import tomli as tomllib

__all__ = ["grid", "apply_overrides", "run_point", "sweep", "SweepResult"]

_NAMED = ("material", "collider", "probe")


def grid(**axes: Sequence[Any]) -> list[dict[str, Any]]:
    """The cartesian product of the value lists, as a list of override dicts.
    Keys are override paths; pass them with ``**{"material.dough.mu": [...]}``."""
    keys = list(axes)
    return [dict(zip(keys, values)) for values in itertools.product(*(axes[k] for k in keys))]


def _entry(doc: dict[str, Any], table: str, key: str, path: str) -> dict[str, Any]:
    entries = doc.get(table)
    if not isinstance(entries, list):
        raise KeyError(f"override `{path}`: the scene has no [[{table}]] entries")
    if table in _NAMED:
        for e in entries:
            if e.get("name") == key:
                return e
        names = ", ".join(str(e.get("name")) for e in entries)
        raise KeyError(f"override `{path}`: no [[{table}]] named `{key}` (the scene has: {names})")
    try:
        return entries[int(key)]
    except (ValueError, IndexError):
        raise KeyError(
            f"override `{path}`: [[{table}]] entries are indexed 0..{len(entries) - 1}"
        ) from None


def apply_overrides(text: str, overrides: Mapping[str, Any], *, base_dir: str | None = None) -> str:
    """The scene ``text`` with ``overrides`` applied (see the module doc), as TOML
    text. Relative ``file`` (mesh) and ``plugin`` paths are made absolute against
    ``base_dir`` (the original scene's folder) so the copy can be written anywhere."""
    import tomli_w

    doc = tomllib.loads(text)
    doc = copy.deepcopy(doc)
    for path, value in overrides.items():
        parts = path.split(".")
        node: dict[str, Any] = doc
        if parts[0] in _NAMED or parts[0] == "body":
            if len(parts) < 3:
                raise KeyError(f"override `{path}`: expected {parts[0]}.<name or index>.<key>")
            node = _entry(doc, parts[0], parts[1], path)
            parts = parts[2:]
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise KeyError(f"override `{path}`: `{p}` is not a table")
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        node[parts[-1]] = value
    if base_dir is not None:
        for table, key in (("collider", "file"), ("material", "plugin")):
            for e in doc.get(table, []):
                if isinstance(e.get(key), str) and not os.path.isabs(e[key]):
                    e[key] = os.path.join(base_dir, e[key])
    return tomli_w.dumps(doc)


def _read_columns(series: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    with open(series, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out = {}
    for c in columns:
        if c not in header:
            raise KeyError(f"series.csv has no column `{c}` (it has: {', '.join(header)})")
        k = header.index(c)
        out[c] = np.array([float(r[k]) if r[k] else np.nan for r in body])
    return out


def run_point(
    scene_text: str,
    overrides: Mapping[str, Any],
    columns: Sequence[str],
    *,
    base_dir: str | None = None,
    threads: int = 1,
    keep: str | None = None,
) -> dict[str, Any]:
    """One point of a sweep, in this process: the scene with ``overrides`` run by
    :func:`deform.run` in a scratch folder; returns ``{"summary": dict, "series":
    {column: array}}``. ``keep``: copy the run's files (scene, frames, series,
    summary) to this folder."""
    from . import run

    text = apply_overrides(scene_text, overrides, base_dir=base_dir)
    with tempfile.TemporaryDirectory(prefix="deform-sweep-") as tmp:
        scene = Path(tmp) / "scene.toml"
        scene.write_text(text)
        out = Path(tmp) / "out"
        summary = run(str(scene), str(out), threads=threads)
        series = _read_columns(out / "series.csv", columns)
        if keep is not None:
            shutil.copytree(tmp, keep, dirs_exist_ok=True)
    return {"summary": summary, "series": series}


class SweepResult:
    """The table of a sweep: one row per point, in the order of the points.

    Each row (``result[i]`` or iteration) is a dict with the point's overrides (its
    keys), ``"summary"`` (the run's ``summary.json``) and ``"series"`` (a dict of the
    chosen ``series.csv`` columns as float64 arrays).
    """

    def __init__(self, points: Sequence[Mapping[str, Any]], runs: Sequence[Mapping[str, Any]]):
        self.rows = [{**p, "summary": r["summary"], "series": r["series"]} for p, r in zip(points, runs)]

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, i: int) -> dict[str, Any]:
        return self.rows[i]

    def __iter__(self):
        return iter(self.rows)

    def to_pandas(self):
        """A pandas DataFrame: the overrides, the summary's fields flattened as
        ``summary.<key>``, and each series column (an array per cell)."""
        import pandas as pd

        flat = []
        for row in self.rows:
            d = {k: v for k, v in row.items() if k not in ("summary", "series")}
            d.update({f"summary.{k}": v for k, v in row["summary"].items()})
            d.update(row["series"])
            flat.append(d)
        return pd.DataFrame(flat)


def sweep(
    scene: str | os.PathLike[str],
    points: Iterable[Mapping[str, Any]],
    columns: Sequence[str] = ("time",),
    *,
    address: str | None = None,
    threads_per_run: int = 1,
    out: str | os.PathLike[str] | None = None,
    use_ray: bool = True,
) -> SweepResult:
    """Runs ``scene`` at each of ``points`` (override dicts, e.g. from :func:`grid`)
    and gathers the results in point order.

    Each point is a Ray task asking for ``threads_per_run`` CPUs and running the
    solver on as many threads, so Ray keeps every CPU of the cluster busy. Ray is
    initialised if it is not yet (``ray.init(address=address)``: ``None`` starts a
    local instance with all cores). ``out``: keep each run's files in
    ``out/point_<k>`` (a folder every worker can write). ``use_ray=False`` runs the
    points one after another in this process (same results, bit for bit).
    """
    points = [dict(p) for p in points]
    scene = Path(scene)
    text = scene.read_text()
    base_dir = str(scene.resolve().parent)

    def keep(k: int) -> str | None:
        return None if out is None else os.fspath(Path(out) / f"point_{k}")

    args = [
        (text, p, list(columns), dict(base_dir=base_dir, threads=threads_per_run, keep=keep(k)))
        for k, p in enumerate(points)
    ]
    if not use_ray:
        runs = [run_point(t, p, c, **kw) for t, p, c, kw in args]
        return SweepResult(points, runs)

    import ray

    if not ray.is_initialized():
        ray.init(address=address)
    task = ray.remote(num_cpus=threads_per_run)(_task)
    runs = ray.get([task.remote(t, p, c, kw) for t, p, c, kw in args])
    return SweepResult(points, runs)


def _task(text: str, point: dict[str, Any], columns: list[str], kw: dict[str, Any]) -> dict[str, Any]:
    return run_point(text, point, columns, **kw)
