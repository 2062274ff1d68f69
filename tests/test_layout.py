"""The package's layering (README "Layout"): imports run one way, and no module imports a training script."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "vtao_lib"
LAYER = {
    **dict.fromkeys(
        (
            "atomic",
            "cli",
            "config",
            "experiments",
            "provenance",
            "run_identity",
            "notebook_paths",
            "assets",
            "jobs",
        ),
        0,
    ),
    **dict.fromkeys(("sim", "data", "models"), 1),
    **dict.fromkeys(("pretrain", "rl", "study"), 2),
    "eval": 3,
    "figures": 4,
}
TRAINING_SCRIPTS = {"vtao_lib.pretrain", "vtao_lib.rl.curriculum"}


def _imports(path: Path) -> list[str]:
    """The vtao_lib modules a file imports (``from vtao_lib import x`` counts as ``vtao_lib.x``)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("vtao_lib"):
            names = [f"vtao_lib.{a.name}" for a in node.names] if node.module == "vtao_lib" else [node.module]
            found += names
        elif isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith("vtao_lib")]
    return found


def test_every_top_level_part_has_a_layer():
    parts = {p.stem for p in PACKAGE.iterdir() if (p.suffix == ".py" or p.is_dir()) and p.stem[0] != "_"}
    assert parts == set(LAYER)


def test_imports_run_one_way_and_never_into_a_training_script():
    wrong = []
    for path in PACKAGE.rglob("*.py"):
        module = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if path.parent == PACKAGE and path.stem == "__init__":
            continue
        layer = LAYER[path.relative_to(PACKAGE).parts[0].removesuffix(".py")]
        for target in _imports(path):
            if LAYER[target.split(".")[1]] > layer:
                wrong.append(f"{module} imports {target} (a higher layer)")
            if target in TRAINING_SCRIPTS and target != module:
                wrong.append(f"{module} imports the training script {target}")
    assert not wrong, "\n".join(wrong)


def _sim_imports(path: Path) -> list[str]:
    return [t for t in _imports(path) if t.startswith("vtao_lib.sim.")]


def test_the_backends_stand_apart_and_the_seam_imports_no_backend():
    sim = PACKAGE / "sim"
    wrong = [
        f"sim/mujoco/{p.name} imports {t}"
        for p in (sim / "mujoco").glob("*.py")
        for t in _sim_imports(p)
        if t.startswith("vtao_lib.sim.pybullet")
    ]
    wrong += [
        f"sim/pybullet/{p.name} imports {t}"
        for p in (sim / "pybullet").glob("*.py")
        for t in _sim_imports(p)
        if t.startswith("vtao_lib.sim.mujoco")
    ]
    wrong += [
        f"sim/backend.py imports {t}"
        for t in _sim_imports(sim / "backend.py")
        if ".pybullet" in t or ".mujoco" in t
    ]
    assert not wrong, "\n".join(wrong)
