"""The pinch loop of docs/python.md runs as printed and reads a grip force."""

from __future__ import annotations

import contextlib
import io
import re

from conftest import REPO


def test_the_documented_pinch_loop_runs():
    text = (REPO / "docs" / "python.md").read_text()
    section = text.split("## A pinch loop", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert len(code.strip().splitlines()) <= 22
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "docs/python.md", "exec"), {})
    grips = [float(g) for g in re.findall(r"grip\s+(-?[\d.]+) N", out.getvalue())]
    assert len(grips) == 18  # 360 steps, a line every 20
    assert max(grips) > 0.5
