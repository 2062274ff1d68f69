"""The report's aggregation, tables and figures on tiny synthetic CSVs with hand-computed answers."""

import json
import math
import struct

import numpy as np
import pandas as pd
import pytest

from vtao_lib.eval import stats, tables
from vtao_lib.experiments import TABLE1_METHODS, TABLE2_COLUMNS, TABLE2_METHODS, VARIANTS, table2_row
from vtao_lib.figures import new_figure, png_provenance, save_png
from vtao_lib.figures import report as figs

PROVENANCE = {"config": "seed: 0\n", "commit": "0123abc", "created_by": "tests/test_report.py"}
H, S, F = (True, True), (True, False), (False, False)  # honest success, success only, failure
# (method, seed, split, substeps_factor) -> outcomes of its episodes
OUTCOMES = {
    ("VTAO", 0, "seen", 1): [H, H, S, F],  # success 75 %, honest 50 %
    ("VTAO", 1, "seen", 1): [H, S, F, F],  # 50 %, 25 %
    ("VTAO", 2, "seen", 1): [H, H, H, H],  # 100 %, 100 %
    ("VTAO", 0, "unseen", 1): [H, F],
    ("VTAO", 1, "unseen", 1): [S, F],
    ("VTAO", 2, "unseen", 1): [F, F],
    ("VTAO", 0, "seen", 2): [F, F],  # the robustness check: 0 %, 50 %, 100 % honest
    ("VTAO", 1, "seen", 2): [H, F],
    ("VTAO", 2, "seen", 2): [H, H],
    ("Base", 0, "seen", 1): [F, F, F, F],  # success 0, 25, 0 %; never honest
    ("Base", 1, "seen", 1): [S, F, F, F],
    ("Base", 2, "seen", 1): [F, F, F, F],
}


def episode_rows(outcomes) -> list[dict]:
    rows = []
    for (method, seed, split, factor), episodes in outcomes.items():
        for k, (success, honest) in enumerate(episodes):
            bottle = k % 10 if split == "seen" else 10 + k % 5
            rows.append({
                "method": method, "seed": seed, "bottle": bottle, "split": split, "episode": k,
                "substeps_factor": factor, "cap_angle": 5.0 if success else 1.0,
                "explained_fraction": 0.9 if honest else 0.3, "max_penetration": 0.001,
                "max_contact_force": 5.0, "success": success, "honest_success": honest,
                "honest_success_v1": honest, "gate_failures": "" if honest else "explained",
                "stick_fraction": 0.8, "peak_cap_contact_force": 20.0, "peak_body_contact_force": 10.0,
                "peak_hinge_speed": 15.0, "peak_hand_joint_speed": 5.0, "max_hand_contact_force": 0.0,
                "max_bottle_tilt": 0.05, "max_bottle_shift": 0.01,
            })  # fmt: skip
    return rows


def write_eval_csvs(root, outcomes=OUTCOMES) -> list:
    df = pd.DataFrame(episode_rows(outcomes))
    paths = []
    for (method, seed), run in df.groupby(["method", "seed"]):
        path = root / method / f"{seed}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        run.to_csv(path, index=False)
        paths.append(path)
    return paths


@pytest.fixture
def episodes(tmp_path):
    return stats.load_episodes(write_eval_csvs(tmp_path))


@pytest.fixture
def aggregated(episodes):
    return stats.aggregate(stats.success_rates(episodes), n_boot=200)


def agg_row(aggregated, method, split="seen", factor=1):
    rows = aggregated[(aggregated.method == method) & (aggregated.split == split)]
    return rows[rows.substeps_factor == factor].iloc[0]


def test_aggregate_mean_and_sample_std_by_hand(aggregated):
    vtao = agg_row(aggregated, "VTAO")
    # success 75, 50, 100: mean 75, deviations 0, -25, 25 -> variance 1250 / 2 = 625, std 25
    assert vtao.success_mean == pytest.approx(75.0) and vtao.success_std == pytest.approx(25.0)
    assert vtao.success_text == "75±25"
    # honest 50, 25, 100: mean 175/3 = 58.33; squared deviations 69.44 + 1111.11 + 1736.11 = 2916.67 -> /2
    assert vtao.honest_success_mean == pytest.approx(175 / 3)
    assert vtao.honest_success_std == pytest.approx(math.sqrt(2916.6667 / 2), rel=1e-5)  # 38.19
    assert vtao.honest_success_text == "58±38"
    assert (vtao.seeds, vtao.episodes) == (3, 12)
    base = agg_row(aggregated, "Base")  # 0, 25, 0: mean 8.33, variance (69.44 * 2 + 277.78) / 2 = 208.33
    assert base.success_std == pytest.approx(math.sqrt(208.3333), rel=1e-5)
    assert base.success_text == "8±14" and base.honest_success_text == "0±0"


def test_bootstrap_interval_matches_a_plain_loop(episodes):
    rates = stats.success_rates(episodes)
    aggregated = stats.aggregate(rates, n_boot=500, seed=7)
    vtao = rates[(rates.method == "VTAO") & (rates.split == "seen") & (rates.substeps_factor == 1)]
    n = vtao.sort_values("seed").episodes.to_numpy()
    for metric, hits in (("success", [3, 2, 4]), ("honest_success", [2, 1, 4])):
        rng = np.random.default_rng(7)
        drawn = rng.integers(0, 3, size=(500, 3))  # seeds with replacement
        replicates = []
        for row in drawn:
            rates_of_draw = [rng.binomial(n[s], hits[s] / n[s]) / n[s] for s in row]  # episodes resampled
            replicates.append(100 * sum(rates_of_draw) / len(rates_of_draw))
        low, high = np.percentile(replicates, [2.5, 97.5])
        row = agg_row(aggregated, "VTAO")
        assert (row[f"{metric}_low"], row[f"{metric}_high"]) == pytest.approx((low, high))
        assert low <= row[f"{metric}_mean"] <= high


def test_format_rate_rounds_half_up_and_marks_one_seed(tmp_path):
    assert stats.format_rate(62.5, 3.5, 3) == "63±4"
    assert stats.format_rate(63.4, 4.49, 2) == "63±4"
    assert stats.format_rate(2 / 3 * 100, float("nan"), 1) == "67 (1 seed)"
    one_seed = {k: v for k, v in OUTCOMES.items() if k[1] == 0}
    aggregated = stats.aggregate(
        stats.success_rates(stats.load_episodes(write_eval_csvs(tmp_path, one_seed)))
    )
    vtao = agg_row(aggregated, "VTAO")
    assert math.isnan(vtao.success_std) and vtao.success_text == "75 (1 seed)"
    assert tables.main_table(aggregated).set_index("Method").loc["VTAO", "Data"] == "1 seed"


def test_honest_success_counts_only_honest_episodes(episodes):
    rates = stats.success_rates(episodes).set_index(["method", "seed", "split", "substeps_factor"])
    assert rates.loc[("VTAO", 0, "seen", 1), ["episodes", "successes", "honest_successes"]].tolist() == [
        4,
        3,
        2,
    ]
    assert rates.loc[("VTAO", 1, "unseen", 1), "honest_success"] == 0.0  # a success, but not honest
    assert rates.loc[("Base", 1, "seen", 1), ["success", "honest_success"]].tolist() == [25.0, 0.0]


def test_doubled_substeps_go_to_the_robustness_column_only(aggregated):
    row = tables.main_table(aggregated, robustness_factor=2).set_index("Method").loc["VTAO"]
    assert row["Honest seen, substeps x2"].startswith("50±50 [")  # 0, 50, 100 %
    assert row["Honest seen"].startswith("58±38 [") and row["Seen"].startswith("75±25 [")
    assert row["Unseen"].startswith("33±29 [")  # 50, 50, 0 %: variance (277.78 * 2 + 1111.11) / 2
    assert (
        tables.main_table(aggregated).set_index("Method").loc["Base", "Honest seen, substeps x2"] == "not run"
    )


def test_missing_methods_are_not_run_in_table_order(aggregated):
    main = tables.main_table(aggregated)
    assert main.Method.tolist() == list(TABLE1_METHODS)
    for method in set(TABLE1_METHODS) - {"VTAO", "Base"}:
        cells = main.set_index("Method").loc[method]
        assert (cells[["Honest seen", "Honest unseen", "Seen", "Unseen", "Data"]] == "not run").all()
    assert main.set_index("Method").loc["Base", "Unseen"] == "not run"  # Base has no unseen episodes


def test_aliases_fill_v1_and_v3(tmp_path):
    outcomes = {("VTA", 0, "seen", 1): [H, F], ("VTA", 1, "seen", 1): [H, H], ("VT", 0, "seen", 1): [S, F]}
    outcomes |= {("v3", 0, "seen", 1): [F, F]}  # v3 has runs of its own: they win over the alias
    aggregated = stats.aggregate(
        stats.success_rates(stats.load_episodes(write_eval_csvs(tmp_path, outcomes)))
    )
    table = tables.ablation_table(aggregated, aliases={"v1": "VTA", "v3": "VT"}).set_index("Method")
    vta = tables.main_table(aggregated).set_index("Method").loc["VTA"]
    assert table.loc["v1", "Honest seen"] == vta["Honest seen"] and table.loc["v1", "Seen"] == vta["Seen"]
    assert table.loc["v1", "Data"] == "VTA's runs (v1 = VTA), 2 seeds"
    assert table.loc["v3", "Data"] == "1 seed" and table.loc["v3", "Seen"].startswith("0 (1 seed)")
    assert tables.ablation_table(aggregated).set_index("Method").loc["v1", "Seen"] == "not run"


def test_tables_have_the_papers_columns_and_values(aggregated):
    ablation = tables.ablation_table(aggregated)
    result_columns = ["Honest seen", "Honest unseen", "Seen", "Paper seen", "Unseen", "Paper unseen"]
    assert ablation.columns.tolist() == ["Method", *TABLE2_COLUMNS, *result_columns, "Data"]
    assert ablation.Method.tolist() == ["Ours (VTAO)", *TABLE2_METHODS[1:]]
    rows = ablation.set_index("Method")
    assert rows.loc["v5", ["Paper seen", "Paper unseen"]].tolist() == ["35±25", "21±16"]
    assert rows.loc["Ours (VTAO)", ["Paper seen", "Paper unseen"]].tolist() == ["63±4", "51±7"]
    for name in TABLE2_METHODS[1:]:
        assert rows.loc[name, list(TABLE2_COLUMNS)].to_dict() == table2_row(VARIANTS[name])
        assert rows.loc[name, "Paper seen"] == VARIANTS[name].paper_seen
    main = tables.main_table(aggregated).set_index("Method")
    assert main.columns.tolist() == [*result_columns, "Honest seen, substeps x2", "Data"]
    assert main.loc["VTAO", ["Paper seen", "Paper unseen"]].tolist() == ["63±4", "51±7"]
    assert (main.drop(index="VTAO")[["Paper seen", "Paper unseen"]] == "not given").all().all()


def test_write_table_and_readme(aggregated, tmp_path):
    main = tables.main_table(aggregated)
    csv, md, sidecar = tables.write_table(
        main, tmp_path / "tables" / "main", PROVENANCE, "Main", tables.MAIN_CAPTION
    )
    assert pd.read_csv(csv, keep_default_na=False).equals(main)
    meta = json.loads(sidecar.read_text())
    assert (
        meta["commit"] == "0123abc"
        and meta["config"] == "seed: 0\n"
        and meta["columns"] == list(main.columns)
    )
    text = md.read_text()
    assert text.startswith("# Main\n") and "| VTAO | 58±38 [" in text and "commit `0123abc`" in text
    readme = tables.readme_main_table(main, PROVENANCE)
    assert tables.markdown_table(main) in readme and "results/default/tables/main.md" in readme
    assert sorted(p.name for p in (tmp_path / "tables").iterdir()) == ["main.csv", "main.json", "main.md"]


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda df: df.drop(columns="honest_success"), "missing column 'honest_success'"),
        (lambda df: df.iloc[:0], "no rows"),
        (lambda df: df.assign(success="maybe"), "column 'success'"),
        (lambda df: df.assign(split="test"), "column 'split'"),
        (lambda df: df.assign(success=False), "column 'honest_success'"),
    ],
)
def test_bad_csv_names_file_and_column(tmp_path, change, message):
    path = tmp_path / "VTAO" / "0.csv"
    path.parent.mkdir()
    change(pd.DataFrame(episode_rows({("VTAO", 0, "seen", 1): [H, F]}))).to_csv(path, index=False)
    with pytest.raises(ValueError, match=message) as err:
        stats.load_episodes([path])
    assert str(path) in str(err.value)


def test_a_run_in_two_files_is_refused(tmp_path):
    first, second = write_eval_csvs(tmp_path / "a"), write_eval_csvs(tmp_path / "b")
    with pytest.raises(ValueError, match="also in"):
        stats.load_episodes([first[0], second[0]])


def write_progress(root, method, seed, scale) -> list:
    paths = []
    for stage in (1, 2):
        iterations = np.arange(1, 6)
        success = np.minimum(1.0, scale * (iterations + 5 * (stage - 1)) / 10)
        success[0] = np.nan if stage == 1 else success[0]  # no finished episode yet
        df = pd.DataFrame({
            "stage": stage, "iteration": iterations, "timesteps": 256 * iterations,
            "episodes": 3 * iterations, "success": success, "honest_success": success / 2,
            "cap_angle": 4 * success,
            "explained_fraction": 0.5, "max_penetration": 0.002, "max_contact_force": 9.0,
            "steps_per_s": 100.0, "reward_right_angle": 0.1,
        })  # fmt: skip
        path = root / method / str(seed) / f"stage{stage}" / "progress.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(path, index=False)
        paths.append(path)
    return paths


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_progress_paths_and_stage_axis(tmp_path):
    write_progress(tmp_path, "VTAO", 0, 1.0)
    found = stats.progress_paths(tmp_path, ["VTAO", "Base"], [0, 1])
    assert found["Base"] == {} and list(found["VTAO"]) == [0] and len(found["VTAO"][0]) == 2
    curve, switch = stats.seed_curve(found["VTAO"][0])
    assert switch == 5 and curve.x.tolist() == list(range(1, 11))
    assert curve.success.iloc[5] == pytest.approx(60.0) and math.isnan(curve.success.iloc[0])


def test_figures_are_written_and_deterministic(aggregated, episodes, tmp_path):
    for method, scale in (("VTAO", 1.0), ("Base", 0.3), ("VTA", 0.8)):
        for seed in (0, 1):
            write_progress(tmp_path / "rl", method, seed, scale * (1 + 0.1 * seed))
    progress = stats.progress_paths(tmp_path / "rl", [*TABLE1_METHODS, "v1", "v2"], [0, 1])
    pretrain = {}
    for name in ("VTA", "VTAO"):
        fig = new_figure((90, 60))
        fig.add_subplot().plot([0, 1], [1, 0])
        pretrain[name] = save_png(fig, tmp_path / f"pretrain_{name}_image.png", PROVENANCE)
    per_bottle = stats.success_rates(episodes, per_bottle=True)
    draws = {
        "training": lambda p: figs.training_curves(progress, p, PROVENANCE),
        "ablation": lambda p: figs.ablation_panels(progress, p, PROVENANCE, aliases={"v1": "VTA"}),
        "bars": lambda p: figs.evaluation_bars(aggregated, p, PROVENANCE),
        "bottles": lambda p: figs.bottle_heatmap(per_bottle, p, PROVENANCE, methods=["VTAO", "Base", "V"]),
        "montage": lambda p: figs.reconstruction_montage(pretrain, p, PROVENANCE, columns=2),
    }
    for name, draw in draws.items():
        a, b = draw(tmp_path / "a" / f"{name}.png"), draw(tmp_path / "b" / f"{name}.png")
        assert a.read_bytes() == b.read_bytes(), name
        assert png_provenance(a) == PROVENANCE and b"Software" not in a.read_bytes()
    assert png_size(tmp_path / "a" / "training.png") == figs.TRAINING_PX
    assert png_size(tmp_path / "a" / "montage.png") == (
        2 * figs.MONTAGE_TILE_PX[0],
        figs.MONTAGE_TILE_PX[1],
    )
    assert png_size(tmp_path / "a" / "bottles.png") == (
        200 + 6 * figs.HEATMAP_COLUMN_PX,
        130 + 3 * 34,
    )  # bottles 0-3, 10, 11
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(f"{n}.png" for n in draws)
    with pytest.raises(ValueError, match="no training runs"):
        figs.training_curves({"V": {}}, tmp_path / "none.png", PROVENANCE)
