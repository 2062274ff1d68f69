"""Where an artifact came from: the git commit of the code and the configuration that made it.

A process whose outputs cannot name their commit refuses to make them: :func:`git_commit` raises
:class:`ProvenanceError` saying why git could not tell (a checkout owned by another user, one that is not a
git checkout, no git). ``VTAO_ALLOW_UNTRACKED=1`` records the commit as "untracked" instead, with a warning.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import yaml

from vtao_lib.config import Config, to_dict

REPO = Path(__file__).resolve().parents[1]

ALLOW_UNTRACKED = "VTAO_ALLOW_UNTRACKED"

UNTRACKED = "untracked"
"""The commit recorded, with ``VTAO_ALLOW_UNTRACKED=1``, when git cannot tell."""

# What makes an output: code, configuration, notebooks and the environment; never the outputs themselves.
CODE_PATHS = (
    "vtao_lib", "config", "notebooks", "benchmarks", "profiles", "Snakefile", "workflow", "environment.lock",
    "pyproject.toml", "Makefile",
)  # fmt: skip


class ProvenanceError(RuntimeError):
    """git cannot tell the commit of the checkout, so an output would not trace to its code."""


def git_commit(repo: Path = REPO) -> str:
    """HEAD of the checkout, "+dirty" when tracked code or configuration (``CODE_PATHS``) differs from it
    (changed results do not count); raises :class:`ProvenanceError` when git cannot tell, or returns
    "untracked" with a warning under ``VTAO_ALLOW_UNTRACKED=1``."""
    try:
        head = _git(repo, "rev-parse", "HEAD")
        dirty = _git(repo, "status", "--porcelain", "--untracked-files=no", "--", *CODE_PATHS)
    except ProvenanceError as error:
        if os.environ.get(ALLOW_UNTRACKED) != "1":
            raise
        warnings.warn(f"{error}; recording commit {UNTRACKED!r} ({ALLOW_UNTRACKED}=1)", stacklevel=2)
        return UNTRACKED
    return head + ("+dirty" if dirty else "")


def _git(repo: Path, *args: str) -> str:
    """The stripped output of ``git -C repo *args``; a :class:`ProvenanceError` naming why it failed."""
    hatch = f"(or set {ALLOW_UNTRACKED}=1 to record the commit as {UNTRACKED!r})"
    try:
        done = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
    except OSError as error:
        raise ProvenanceError(
            f"cannot run git to read the commit of {repo} ({error}): install git {hatch}"
        ) from error
    if done.returncode == 0:
        return done.stdout.strip()
    said = done.stderr.strip()
    if "dubious ownership" in said or "unsafe repository" in said:
        named = re.search(r"safe\.directory (\S+)", said)  # git names the folder to trust
        trusted = named[1] if named else repo
        raise ProvenanceError(
            f"git refuses to read {repo}: 'dubious ownership' (the checkout belongs to another user). "
            f"Trust it with: git config --global --add safe.directory {trusted} {hatch}"
        )
    if "not a git repository" in said:
        raise ProvenanceError(
            f"{repo} is not a git checkout (e.g. unpacked from an archive), so its outputs cannot name the "
            f"commit of their code: clone the repository with git {hatch}"
        )
    raise ProvenanceError(f"git cannot tell the commit of {repo}: {said} {hatch}")


@functools.cache
def run_commit() -> str:
    """The commit of this checkout as this process first read it: the code it imported, recorded by every
    output it makes even if the checkout changes later. A command calls it before any work."""
    return git_commit()


def require_commit(command: str) -> str:
    """:func:`run_commit` at a command's start: exits naming ``command`` and git's reason when git cannot
    tell, before any work."""
    try:
        return run_commit()
    except ProvenanceError as error:
        sys.exit(f"{command}: refusing to start: {error}")


def config_text(cfg: Config) -> str:
    """The resolved configuration as YAML."""
    return yaml.safe_dump(to_dict(cfg), sort_keys=False)


def config_digest(cfg: Config) -> str:
    """ "sha256:<hex>" of :func:`config_text`: names a resolved configuration where its text is too long."""
    return "sha256:" + hashlib.sha256(config_text(cfg).encode()).hexdigest()


def provenance(cfg: Config, created_by: str) -> dict:
    """{"config": YAML text, "commit": str, "created_by": str} for an artifact's metadata."""
    return {"config": config_text(cfg), "commit": run_commit(), "created_by": created_by}
