"""Shared fixtures: the `deform` command-line binary the Python results are compared
with, the packaged scenes, and the number format of `series.csv`."""

from __future__ import annotations

import os
import subprocess
from decimal import Decimal
from pathlib import Path

import pytest

import deform

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def deform_bin() -> str:
    """The `deform` binary: $DEFORM_BIN, else the workspace's release build
    (`python/ci.sh` builds it)."""
    path = Path(os.environ.get("DEFORM_BIN", REPO / "target" / "release" / "deform"))
    if not path.exists():
        pytest.fail(
            f"no deform binary at {path}: run `cargo build --release -p deform-cli` "
            "or set DEFORM_BIN"
        )
    return str(path)


@pytest.fixture(scope="session")
def pinch_scene() -> str:
    return deform.scene_path("pinch_coarse")


def cli(deform_bin: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Runs `deform args...`; returns the completed process (text output)."""
    p = subprocess.run([deform_bin, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"deform {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p


def _digits(x: float) -> tuple[bool, str, int]:
    """Sign, the shortest round-trip digits (no trailing zeros) and the exponent of
    the last digit, from Python's repr (the same shortest digits Rust prints)."""
    sign, digits, exp = Decimal(repr(float(x))).as_tuple()
    d = "".join(map(str, digits))
    stripped = d.rstrip("0")
    if not stripped:
        return bool(sign), "0", 0
    return bool(sign), stripped, exp + len(d) - len(stripped)


def rust_display(x: float) -> str:
    """Rust's `{}` of an f64: shortest round-trip digits, positional, no `.0`."""
    neg, d, exp = _digits(x)
    s = "-" if neg else ""
    if d == "0":
        return s + "0"
    if exp >= 0:
        return s + d + "0" * exp
    n = len(d)
    if -exp < n:
        return s + d[: n + exp] + "." + d[n + exp :]
    return s + "0." + "0" * (-exp - n) + d


def rust_exp(x: float) -> str:
    """Rust's `{:e}` of an f64: shortest digits as d.ddd, `e`, the exponent."""
    neg, d, exp = _digits(x)
    s = "-" if neg else ""
    e = exp + len(d) - 1
    mant = d[0] + ("." + d[1:] if len(d) > 1 else "")
    return f"{s}{mant}e{e}"


def series_num(x: float) -> str:
    """A number as `series.csv` writes it: positional for 1e-4 <= |x| < 1e15 and 0,
    scientific otherwise."""
    a = abs(x)
    if x == 0.0 or 1e-4 <= a < 1e15:
        return rust_display(x)
    return rust_exp(x)
