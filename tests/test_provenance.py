"""Provenance: the commit an output was made at, dirty only when code or configuration differ from it, and a
refusal naming why when git cannot tell."""

import os
import shlex
import subprocess

import pytest

from vtao_lib import provenance as prov
from vtao_lib.config import load_config
from vtao_lib.provenance import ProvenanceError, git_commit


def _git(repo, *args, env=None):
    done = subprocess.run(
        ["git", "-C", str(repo), *args], capture_output=True, text=True, check=True, env=env
    )
    return done.stdout


def _repo(root):
    """A repository with one commit of code and one of results; returns (path, HEAD)."""
    repo = root / "repo"
    (repo / "vtao_lib").mkdir(parents=True)
    (repo / "results").mkdir()
    (repo / "vtao_lib" / "model.py").write_text("A = 1\n")
    (repo / "results" / "table.md").write_text("| a |\n")
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "first")
    return repo, _git(repo, "rev-parse", "HEAD").strip()


@pytest.fixture
def own_git_config(tmp_path, monkeypatch):
    """git reads only an empty global config of the test's (no system config, no safe.directory = *)."""
    config = tmp_path / "gitconfig"
    config.write_text("")
    monkeypatch.setenv("GIT_CONFIG_GLOBAL", str(config))
    monkeypatch.setenv("GIT_CONFIG_NOSYSTEM", "1")
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    monkeypatch.delenv(prov.ALLOW_UNTRACKED, raising=False)
    return config


def test_changed_results_are_not_dirty_changed_code_is(tmp_path, own_git_config):
    repo, head = _repo(tmp_path)
    assert git_commit(repo) == head
    (repo / "results" / "table.md").write_text("| b |\n")  # the workflow rewrote an output
    assert git_commit(repo) == head
    (repo / "vtao_lib" / "model.py").write_text("A = 2\n")  # the code changed
    assert git_commit(repo) == head + "+dirty"


def test_not_a_checkout_is_refused_unless_allowed(tmp_path, own_git_config, monkeypatch):
    unpacked = tmp_path / "unpacked"  # e.g. a release tarball: the files without .git
    (unpacked / "vtao_lib").mkdir(parents=True)
    with pytest.raises(ProvenanceError, match="is not a git checkout") as refused:
        git_commit(unpacked)
    assert str(unpacked) in str(refused.value) and "VTAO_ALLOW_UNTRACKED=1" in str(refused.value)
    monkeypatch.setenv(prov.ALLOW_UNTRACKED, "1")
    with pytest.warns(UserWarning, match="is not a git checkout.*recording commit 'untracked'"):
        assert git_commit(unpacked) == "untracked"


def test_missing_git_is_refused(tmp_path, own_git_config, monkeypatch):
    repo, _ = _repo(tmp_path)
    monkeypatch.setenv("PATH", str(tmp_path / "no_bin"))
    with pytest.raises(ProvenanceError, match="cannot run git"):
        git_commit(repo)


@pytest.mark.skipif(os.geteuid() != 0, reason="handing the checkout to another user needs root")
def test_dubious_ownership_names_the_fix_and_the_fix_works(tmp_path, own_git_config):
    repo, head = _repo(tmp_path)
    for path in [repo, *repo.rglob("*")]:
        os.chown(path, 12345, 12345, follow_symlinks=False)  # another user's checkout
    with pytest.raises(ProvenanceError, match="dubious ownership") as refused:
        git_commit(repo)
    fix = str(refused.value).split("Trust it with: ")[1].split(" (or set")[0]
    assert fix == f"git config --global --add safe.directory {repo}"
    subprocess.run(shlex.split(fix), check=True)  # into the test's own global config
    assert git_commit(repo) == head


def test_dubious_ownership_message_of_git_is_recognised(tmp_path, monkeypatch):
    """The same refusal from git's own words, for a test run without root."""
    said = (
        f"fatal: detected dubious ownership in repository at '{tmp_path}'\nTo add an exception for this "
        f"directory, call:\n\n\tgit config --global --add safe.directory {tmp_path}\n"
    )
    failed = subprocess.CompletedProcess([], 128, stdout="", stderr=said)
    monkeypatch.setattr(prov.subprocess, "run", lambda *args, **kwargs: failed)
    monkeypatch.delenv(prov.ALLOW_UNTRACKED, raising=False)
    with pytest.raises(
        ProvenanceError, match=f"Trust it with: git config --global --add safe.directory {tmp_path}"
    ):
        git_commit(tmp_path)


@pytest.fixture
def fresh_run_commit():
    prov.run_commit.cache_clear()
    yield
    prov.run_commit.cache_clear()


def test_a_command_refuses_to_start_naming_itself_and_the_reason(monkeypatch, fresh_run_commit):
    def refuse(repo=prov.REPO):
        raise ProvenanceError(f"{repo} is not a git checkout")

    monkeypatch.setattr(prov, "git_commit", refuse)
    with pytest.raises(SystemExit, match=f"^vtao_lib.pretrain: refusing to start: {prov.REPO} is not a git"):
        prov.require_commit("vtao_lib.pretrain")


def test_outputs_record_the_commit_this_process_first_read(fresh_run_commit):
    head = _git(prov.REPO, "rev-parse", "HEAD").strip()
    first = prov.run_commit()
    assert first.removesuffix("+dirty") == head
    assert prov.provenance(load_config(), "a test")["commit"] == first
