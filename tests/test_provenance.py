"""Provenance: the commit an output was made at, dirty only when code or configuration differ from it."""

import subprocess

from vtao_lib.provenance import git_commit


def _git(repo, *args):
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True).stdout


def test_changed_results_are_not_dirty_changed_code_is(tmp_path):
    repo = tmp_path / "repo"
    (repo / "vtao_lib").mkdir(parents=True)
    (repo / "results").mkdir()
    (repo / "vtao_lib" / "model.py").write_text("A = 1\n")
    (repo / "results" / "table.md").write_text("| a |\n")
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "first")
    head = _git(repo, "rev-parse", "HEAD").strip()
    assert git_commit(repo) == head
    (repo / "results" / "table.md").write_text("| b |\n")  # the workflow rewrote an output
    assert git_commit(repo) == head
    (repo / "vtao_lib" / "model.py").write_text("A = 2\n")  # the code changed
    assert git_commit(repo) == head + "+dirty"
    assert git_commit(tmp_path / "nowhere") == "unknown"
