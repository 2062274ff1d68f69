"""A workflow job's notebook goes into place only when papermill succeeds (vtao_lib/jobs/notebook.py)."""

import json

from vtao_lib.jobs.notebook import run_notebook


def _notebook(path, code: str) -> str:
    cells = [
        {"cell_type": "code", "metadata": {"tags": ["parameters"]}, "source": "x = 1", "outputs": [],
         "execution_count": None},
        {"cell_type": "code", "metadata": {}, "source": code, "outputs": [], "execution_count": None},
    ]  # fmt: skip
    nb = {"cells": cells, "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
          "language": "python"}}, "nbformat": 4, "nbformat_minor": 5}  # fmt: skip
    path.write_text(json.dumps(nb))
    return str(path)


def test_a_failed_run_keeps_the_last_good_notebook_and_sets_the_partial_one_aside(tmp_path):
    out = tmp_path / "nb" / "report.ipynb"
    good = _notebook(tmp_path / "good.ipynb", "print(x * 7)")
    assert run_notebook(good, str(out), ["-p", "x", "6"]) == 0
    assert "42" in out.read_text()  # the parameter reached the notebook
    before = out.read_bytes()
    bad = _notebook(tmp_path / "bad.ipynb", "raise RuntimeError('the report failed here')")
    assert run_notebook(bad, str(out), []) != 0
    assert out.read_bytes() == before  # the last good notebook, untouched
    assert "the report failed here" in (tmp_path / "nb" / "report.failed.ipynb").read_text()
    assert sorted(p.name for p in out.parent.iterdir()) == ["report.failed.ipynb", "report.ipynb"]  # no temp
