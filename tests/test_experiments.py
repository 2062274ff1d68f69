"""The methods of Table 1 / Fig. 4 and Table 2 are defined as the paper defines them."""

import pytest

from vtao_lib.experiments import (
    PRETRAINED_VARIANTS,
    TABLE1_METHODS,
    TABLE2_METHODS,
    VARIANTS,
    get_variant,
    pretrain_source,
    table1_row,
    table2_row,
    tactile_indices,
    token_groups,
)

# The paper's Table 2, column by column ("Ours" is VTAO).
PAPER_TABLE2 = {
    "VTAO": ("dual", "dual", "5steps", "24x2", "✓", "63±4", "51±7"),
    "v1": ("dual", "dual", "5steps", "24x2", "×", "54±23", "39±15"),
    "v2": ("dual", "right", "5steps", "24", "×", "46±15", "32±9"),
    "v3": ("dual", "×", "×", "×", "×", "41±3", "30±3"),
    "v4": ("right", "×", "×", "×", "×", "37±17", "20±7"),
    "v5": ("dual", "dual", "NoPredict", "24x2", "×", "35±25", "21±16"),
    "v6": ("dual", "dual", "1steps", "24x2", "×", "44±8", "17±5"),
    "v7": ("dual", "dual", "5steps", "1x2", "×", "31±4", "18±9"),
    "v8": ("dual", "dual", "5steps", "5x2", "×", "50±16", "26±8"),
}
# The paper's Table 1: Modality, Pretrain, JointPretrain, ReconBottle.
PAPER_TABLE1 = {
    "VTA-Scr": ("V+T+A", "×", "×", "×"),
    "V": ("V", "✓", "×", "×"),
    "T": ("T", "✓", "×", "×"),
    "A": ("A", "✓", "×", "×"),
    "VT": ("V+T", "✓", "✓", "×"),
    "VTA": ("V+T+A", "✓", "✓", "×"),
    "VTO": ("V+T", "✓", "✓", "✓"),
    "VTAO": ("V+T+A", "✓", "✓", "✓"),
}


def test_variant_names_and_tables():
    fig4 = ["V", "T", "A", "VT", "VTA", "VTO", "VTAO", "VTA-Scr", "Base", "Base+Obj"]
    table2 = [f"v{i}" for i in range(1, 9)]
    assert list(VARIANTS) == fig4 + table2
    assert all(v.name == name for name, v in VARIANTS.items())
    assert list(TABLE1_METHODS) == fig4
    assert list(TABLE2_METHODS) == ["VTAO", *table2]
    assert get_variant("Ours") is VARIANTS["VTAO"]


def test_table2_columns_and_numbers_match_the_paper():
    for name, (*columns, seen, unseen) in PAPER_TABLE2.items():
        variant = VARIANTS[name]
        assert tuple(table2_row(variant).values()) == tuple(columns), name
        assert (variant.paper_seen, variant.paper_unseen) == (seen, unseen), name


def test_table1_columns_match_the_paper():
    for name, columns in PAPER_TABLE1.items():
        assert tuple(table1_row(VARIANTS[name]).values()) == columns, name
    assert VARIANTS["A"].horizon == 5  # "current reconstruction + 5-frame prediction"
    assert all(VARIANTS[n].paper_seen is None for n in TABLE1_METHODS if n != "VTAO")


def test_rl_only_variants():
    for name in ("VTA-Scr", "Base", "Base+Obj"):
        assert not VARIANTS[name].pretrained and VARIANTS[name].modalities == ()
    assert VARIANTS["VTA-Scr"].scratch_vision
    assert [n for n, v in VARIANTS.items() if v.policy_object_state] == ["Base+Obj"]


def test_aliases_share_one_pretraining():
    assert pretrain_source("v1") == "VTA" and pretrain_source("v3") == "VT"
    assert VARIANTS["v1"].pretraining == VARIANTS["VTA"].pretraining
    assert "v1" not in PRETRAINED_VARIANTS and "v3" not in PRETRAINED_VARIANTS
    expected = ["V", "T", "A", "VT", "VTA", "VTO", "VTAO", "v2", "v4", "v5", "v6", "v7", "v8"]
    assert list(PRETRAINED_VARIANTS) == expected
    assert all(pretrain_source(n) == n for n in PRETRAINED_VARIANTS)
    with pytest.raises(ValueError, match="no pre-trained encoder"):
        pretrain_source("Base")


def test_unknown_name_lists_valid_names():
    with pytest.raises(ValueError, match=r"'VTAOX'.*'VTA-Scr'.*'v8'"):
        get_variant("VTAOX")


def test_token_groups():
    assert token_groups(VARIANTS["VTAO"]) == [[j] for j in range(48)]
    assert token_groups(VARIANTS["v2"]) == [[j] for j in range(24)]
    assert token_groups(VARIANTS["v7"]) == [list(range(24)), list(range(24, 48))]
    assert token_groups(VARIANTS["VT"]) == []
    fingers = token_groups(VARIANTS["v8"])
    assert [len(g) for g in fingers] == [7, 6, 6, 6, 7] * 2  # th 5, ff/mf/rf 4, lf 5, + 2 wrist joints
    for hand, groups in ((0, fingers[:5]), (24, fingers[5:])):
        assert all(g[:2] == [hand, hand + 1] for g in groups)  # WRJ1, WRJ0 in every finger's group
        assert sorted({j for g in groups for j in g}) == list(range(hand, hand + 24))
        assert sum(len(g) - 2 for g in groups) == 22  # the finger joints are not shared


def test_tactile_indices():
    assert tactile_indices(VARIANTS["VTAO"]) == list(range(40))
    assert tactile_indices(VARIANTS["v4"]) == list(range(20))
    assert tactile_indices(VARIANTS["A"]) == []
