"""The committed record and a run: the comparison at the end of a run, and ``make record``'s promotion."""

from pathlib import Path

import pandas as pd
import pytest

from vtao_lib.eval.record_diff import compare, main, read_episodes
from vtao_lib.jobs.record import record


def _episodes(folder: Path, method: str, honest, raw, caps, substeps=1, gate_v2=True) -> None:
    rows = [
        {"method": method, "seed": 0, "bottle": i // 2, "split": "seen", "episode": i % 2,
         "substeps_factor": substeps, "cap_angle": cap, "success": r, "honest_success": h}
        for i, (h, r, cap) in enumerate(zip(honest, raw, caps, strict=True))
    ]  # fmt: skip
    frame = pd.DataFrame(rows)
    if gate_v2:
        frame["gate_failures"] = ""
    path = folder / method / "0.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():  # a second substeps factor in the same file
        frame = pd.concat([pd.read_csv(path, keep_default_na=False), frame])
    frame.to_csv(path, index=False)


def test_the_run_is_compared_with_the_record_method_by_method(tmp_path, capsys):
    run, rec = tmp_path / "run", tmp_path / "record"
    _episodes(run, "VTAO", honest=[1, 0, 1, 0], raw=[1, 1, 1, 0], caps=[5.0, 4.5, 6.0, 0.5])
    _episodes(run, "VTAO", honest=[0, 0, 0, 0], raw=[0, 0, 0, 0], caps=[0, 0, 0, 0], substeps=2)  # not read
    _episodes(rec, "VTAO", honest=[1, 0, 0, 0], raw=[1, 1, 1, 0], caps=[5.0, 4.5, 4.1, 0.4])
    _episodes(run, "Base", honest=[0, 0], raw=[0, 0], caps=[0.1, 0.3])
    _episodes(rec, "Base", honest=[0, 0], raw=[0, 0], caps=[0.1, 0.3])
    _episodes(rec, "VT", honest=[1, 1], raw=[1, 1], caps=[4.2, 4.4])
    table = compare(read_episodes(run), read_episodes(rec)).set_index("method")
    vtao = table.loc["VTAO"]
    assert vtao["episodes (run / record)"] == "4 / 4"
    assert vtao["honest % (run / record)"] == "50 / 25"  # 2 of 4 against 1 of 4
    assert vtao["raw % (run / record)"] == "75 / 75"
    assert (
        vtao["cap rad (run / record)"] == "4.00 / 3.50"
    )  # (5 + 4.5 + 6 + 0.5) / 4, (5 + 4.5 + 4.1 + 0.4) / 4
    assert vtao["verdicts changed"] == "1 of 4" and vtao["status"] == "differs"
    assert table.loc["Base", "status"] == "same rates" and table.loc["Base", "verdicts changed"] == "0 of 2"
    assert table.loc["VT", "status"] == "only in the record"
    assert table.loc["VT", "episodes (run / record)"] == "0 / 2"
    assert main([str(run), str(rec), "--out", str(tmp_path / "diff.md")]) == 0
    printed = capsys.readouterr().out
    assert printed == (tmp_path / "diff.md").read_text()
    assert "1 differs, 1 same rates, 1 only in the record." in printed and "predates gate v2" not in printed


def test_a_record_from_before_gate_v2_or_none_is_said(tmp_path, capsys):
    run, rec = tmp_path / "run", tmp_path / "record"
    _episodes(run, "Base", honest=[0, 0], raw=[0, 0], caps=[0.1, 0.3])
    _episodes(rec, "Base", honest=[1, 0], raw=[1, 0], caps=[4.1, 0.3], gate_v2=False)
    main([str(run), str(rec)])
    assert "The record predates gate v2: its honest column is gate v1's verdict." in capsys.readouterr().out
    main([str(run), str(tmp_path / "none")])
    out = capsys.readouterr().out
    assert "No committed record at" in out and "| Base | seen | 2 / 0 |" in out and "only in the run" in out
    with pytest.raises(SystemExit, match="the run's eval folder does not exist"):
        main([str(tmp_path / "missing"), str(rec)])


def test_record_replaces_the_record_whole_and_refuses_an_unfinished_run(tmp_path):
    run, dest = tmp_path / "out" / "default", tmp_path / "results" / "default"
    (run / "tables").mkdir(parents=True)
    (run / "tables" / "main.md").write_text("| new |\n")
    (dest / "eval").mkdir(parents=True)
    (dest / "eval" / "old.csv").write_text("the last record\n")
    with pytest.raises(ValueError, match=r"missing tables/ablation.md, tables/record_diff.md"):
        record(run, dest)
    assert (dest / "eval" / "old.csv").read_text() == "the last record\n"  # nothing touched
    for name in ("ablation.md", "record_diff.md"):
        (run / "tables" / name).write_text(name)
    (run / "figures").mkdir()
    (run / "figures" / "scene.png").write_bytes(b"png")
    assert record(run, dest) == [
        "figures/scene.png",
        "tables/ablation.md",
        "tables/main.md",
        "tables/record_diff.md",
    ]
    assert not (dest / "eval").exists()  # the old record's files do not linger beside the new one's
    assert (dest / "tables" / "main.md").read_text() == "| new |\n"
