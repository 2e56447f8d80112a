"""Every ```python block of docs/python.md and of the README's Python section runs.

The blocks of one file run in order in one namespace (a later block may use an earlier one's
names), from a scratch folder that sees the repository's `experiments/`, so that what they
write lands there and not in the clone.
"""

from __future__ import annotations

import re

import pytest

from conftest import ROOT

FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)


def python_blocks(text: str) -> list:
    return FENCE.findall(text)


def readme_python_section() -> str:
    text = (ROOT / "README.md").read_text()
    m = re.search(r"^## From Python\n(.*?)(?=^## )", text, re.M | re.S)
    assert m, "README.md has no `## From Python` section"
    return m.group(1)


SOURCES = {
    "docs/python.md": lambda: (ROOT / "docs" / "python.md").read_text(),
    "README.md#from-python": readme_python_section,
}


def test_the_fence_pattern_finds_blocks_and_only_python_ones():
    text = "```python\na = 1\n```\n\n```sh\nls\n```\n```python\nb = a\n```\n"
    assert python_blocks(text) == ["a = 1\n", "b = a\n"]


@pytest.mark.parametrize("source", sorted(SOURCES))
def test_every_python_block_runs(source, tmp_path, monkeypatch):
    blocks = python_blocks(SOURCES[source]())
    assert blocks, f"{source}: no ```python block"
    (tmp_path / "experiments").symlink_to(ROOT / "experiments")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    for i, block in enumerate(blocks):
        code = compile(block, f"{source} (python block {i + 1})", "exec")
        exec(code, namespace)
