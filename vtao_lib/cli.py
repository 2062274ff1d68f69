"""The command line shared by the per-method commands (pre-training, RL stages, evaluation)."""

from __future__ import annotations

import argparse
from pathlib import Path


def method_parser(doc: str | None, seed: bool) -> argparse.ArgumentParser:
    """A parser with the module's docstring as help and the arguments every per-method command takes:
    ``--config`` (the resolved profile), ``--variant`` (a method of Table 1 or Table 2) and, with
    ``seed``, ``--seed``; ``--out`` is the caller's, whose meaning differs."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, required=True)
    parser.add_argument("--variant", required=True)
    if seed:
        parser.add_argument("--seed", type=int, required=True)
    return parser
