"""Every PNG goes through ``vtao_lib.figures.save_png``, which writes the provenance it is given (and refuses
one without commit, config and created_by); each figure module's tests read it back (``png_provenance``)."""

import ast
from pathlib import Path

import pytest

from vtao_lib.figures import new_figure, png_provenance, save_png

ROOT = Path(__file__).resolve().parents[1]
MADE_BY = {"commit": "0123abc", "config": "seed: 0\n", "created_by": "tests/test_figure_provenance.py"}


def _calls(path: Path, name: str) -> list[int]:
    """Lines of ``path`` calling a function or method named ``name``."""
    tree = ast.parse(path.read_text())
    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and name in (getattr(node.func, "attr", None), getattr(node.func, "id", None))
    ]


def test_only_save_png_writes_figures():
    sources = [*(ROOT / "vtao_lib").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py")]
    writers = {
        str(path.relative_to(ROOT)): lines
        for path in sources
        for lines in [_calls(path, "savefig") + _calls(path, "imsave")]
        if lines
    }
    assert writers == {
        "vtao_lib/figures/__init__.py": _calls(ROOT / "vtao_lib/figures/__init__.py", "savefig")
    }
    assert len(writers["vtao_lib/figures/__init__.py"]) == 1


def test_save_png_writes_the_provenance_atomically_and_refuses_an_incomplete_one(tmp_path):
    fig = new_figure((40, 30))
    path = save_png(fig, tmp_path / "a.png", MADE_BY, title="a test")
    assert png_provenance(path) == MADE_BY
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]  # no temp file left
    with pytest.raises(ValueError, match=r"b.png: the figure's provenance lacks \['config'\]"):
        save_png(fig, tmp_path / "b.png", {"commit": "0123abc", "created_by": "x"})
    assert not (tmp_path / "b.png").exists()
