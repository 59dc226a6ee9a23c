"""Every ```python block in README.md and docs/*.md runs, in order, one namespace per file."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)


def _files_with_snippets() -> list[Path]:
    return [p for p in DOCS if _BLOCK.search(p.read_text())]


@pytest.mark.parametrize("path", _files_with_snippets(), ids=lambda p: p.name)
def test_snippets_run(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "__doc_snippet__"}
    for i, block in enumerate(_BLOCK.findall(path.read_text()), start=1):
        code = compile(block, f"{path.name}[snippet {i}]", "exec")
        exec(code, namespace)
