"""Where an artifact came from: the git commit of the code and the configuration that made it."""

from __future__ import annotations

import subprocess
from pathlib import Path

import yaml

from vtao_lib.config import Config, to_dict

REPO = Path(__file__).resolve().parents[1]


# What makes an output: code, configuration, notebooks and the environment; never the outputs themselves.
CODE_PATHS = (
    "vtao_lib", "config", "notebooks", "benchmarks", "profiles", "Snakefile", "workflow", "environment.lock",
    "pyproject.toml", "Makefile",
)  # fmt: skip


def git_commit(repo: Path = REPO) -> str:
    """HEAD of the checkout, "+dirty" when tracked code or configuration (``CODE_PATHS``) differs from it
    (changed results do not count), "unknown" outside git."""
    try:
        head = subprocess.run(
            ["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no", "--", *CODE_PATHS],
            capture_output=True, text=True, check=True,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def config_text(cfg: Config) -> str:
    """The resolved configuration as YAML."""
    return yaml.safe_dump(to_dict(cfg), sort_keys=False)


def provenance(cfg: Config, created_by: str) -> dict:
    """{"config": YAML text, "commit": str, "created_by": str} for an artifact's metadata."""
    return {"config": config_text(cfg), "commit": git_commit(), "created_by": created_by}
