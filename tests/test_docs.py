"""The guides' code runs as written: each ```python block of docs/writing-a-controller.md, in order, in
one namespace (a block that starts indented is a fragment of a class shown above it, and is skipped)."""

from __future__ import annotations

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", page.read_text(), flags=re.S | re.M)


def test_the_code_of_writing_a_controller_runs_as_written():
    blocks = python_blocks(DOCS / "writing-a-controller.md")
    whole = [b for b in blocks if not b[:1].isspace()]
    assert len(whole) >= 5  # the class, its Params, a queued port, the tuning, the block test
    namespace: dict = {"__name__": "writing_a_controller"}
    for block in whole:
        exec(compile(block, "docs/writing-a-controller.md", "exec"), namespace)  # noqa: S102
    assert namespace["out"]["rpm"].shape == (5,) and namespace["g"].kp > 0
