"""The methods of the paper's experiments as data: Table 1 / Fig. 4 baselines and the Table 2 ablations.

Each :class:`Variant` says what its encoder sees and reconstructs during pre-training and what the RL
policy gets. ``table`` is "1" for the Table 1 / Fig. 4 comparison, "2" for the Table 2 ablation, "1,2"
for the method in both (VTAO, Table 2's "Ours").

Table 2's v1 and v3 are defined by the paper as VTA and VT (v1: "the VTA experiment (v1)", v3: "the VT
experiment (v3)"). They are separate variants with identical settings, so that each carries its own
table and the paper's Table 2 numbers; :func:`pretrain_source` maps them to VTA and VT, whose encoders
they use, and :data:`PRETRAINED_VARIANTS` holds each distinct pre-training once.

Action tokens (``action_tokens``) group the 24 joints of a hand (``vtao_lib.assets.hand_model.JOINT_NAMES``):
"joint" one token per joint (24 per hand), "hand" one token per hand (1 per hand), "finger" one token per
finger (5 per hand: th 5, ff 4, mf 4, rf 4, lf 5 joints). A finger's pose in the forearm frame depends on
the wrist, so the two wrist joints WRJ1/WRJ0 belong to every finger's group (7, 6, 6, 6, 7 joints).
"""

from __future__ import annotations

from dataclasses import dataclass

from vtao_lib.assets.hand_model import JOINT_NAMES

HANDS = ("right", "left")
"""Both hands, in the order of the data's tactile [40] and joint [48] vectors (right first)."""
SENSORS_PER_HAND = 20
JOINTS_PER_HAND = len(JOINT_NAMES)  # 24
ACTION_TOKEN_KINDS = ("joint", "hand", "finger")
FINGERS = ("th", "ff", "mf", "rf", "lf")
WRIST_JOINTS = ("WRJ1", "WRJ0")

TABLE2_COLUMNS = ("Tac", "Act", "PredictAct", "ActToken", "Obj")
TABLE1_COLUMNS = ("Modality", "Pretrain", "JointPretrain", "ReconBottle")
YES, NO = "✓", "×"
PRETRAINING_FIELDS = ("vision", "tactile_hands", "action_hands", "horizon", "action_tokens", "object")
"""The fields that define a pre-training run: variants equal on them share one encoder."""


FIGURE_KIND_OF_MODALITY = {"img": "image", "tac": "tactile", "act": "actions", "obj": "object"}


@dataclass(frozen=True)
class Variant:
    """One method of Table 1 / Fig. 4 or Table 2."""

    name: str
    vision: bool  # the encoder sees the RGB image
    tactile_hands: tuple[str, ...]  # hands whose 20 tactile sensors are tokens
    action_hands: tuple[str, ...]  # hands whose 24 joint angles are tokens
    horizon: int  # future actions A+1..A+horizon predicted (0: only the current action reconstructed)
    action_tokens: str  # "joint", "hand" or "finger" (module docstring)
    object: bool  # O is reconstructed from the 9 object mask tokens
    pretrained: bool  # has a pre-trained, frozen VTAO encoder
    policy_object_state: bool  # the policy gets the privileged object state (Base+Obj only)
    scratch_vision: bool  # V+T+A encoders trained end to end by RL (VTA-Scr)
    table: str  # "1", "2" or "1,2"
    description: str
    paper_seen: str | None = None  # the paper's success rate (%) on seen bottles, where the text gives it
    paper_unseen: str | None = None

    def __post_init__(self) -> None:
        for field in ("tactile_hands", "action_hands"):
            hands = getattr(self, field)
            if not set(hands) <= set(HANDS) or len(set(hands)) != len(hands):
                raise ValueError(f"variant {self.name}: {field} must be distinct hands of {HANDS}: {hands}")
        if self.action_tokens not in ACTION_TOKEN_KINDS:
            raise ValueError(f"variant {self.name}: action_tokens must be one of {ACTION_TOKEN_KINDS}")
        if self.horizon < 0 or (self.horizon and not self.action_hands):
            raise ValueError(f"variant {self.name}: horizon {self.horizon} needs action tokens")
        if self.pretrained and not (self.vision or self.tactile_hands or self.action_hands):
            raise ValueError(f"variant {self.name}: a pre-trained variant needs an input modality")

    @property
    def modalities(self) -> tuple[str, ...]:
        """The encoder's token groups among "img", "tac", "act", "obj" (empty without pre-training)."""
        if not self.pretrained:
            return ()
        present = {"img": self.vision, "tac": bool(self.tactile_hands), "act": bool(self.action_hands)}
        present["obj"] = self.object
        return tuple(m for m, used in present.items() if used)

    @property
    def figure_kinds(self) -> tuple[str, ...]:
        """The pre-training notebook's figures of this variant: "losses" and one per modality it has."""
        if not self.pretrained:
            return ()
        return ("losses", *(FIGURE_KIND_OF_MODALITY[m] for m in self.modalities))

    @property
    def pretraining(self) -> tuple:
        """The values of PRETRAINING_FIELDS: equal tuples share one encoder."""
        return tuple(getattr(self, field) for field in PRETRAINING_FIELDS)


def _hand_joint_groups(kind: str) -> list[list[int]]:
    """Joint indices (0-23 within one hand) of each action token of one hand."""
    if kind == "joint":
        return [[j] for j in range(JOINTS_PER_HAND)]
    if kind == "hand":
        return [list(range(JOINTS_PER_HAND))]
    wrist = [JOINT_NAMES.index(name) for name in WRIST_JOINTS]
    return [wrist + [j for j, n in enumerate(JOINT_NAMES) if n.startswith(f.upper())] for f in FINGERS]


def token_groups(variant: Variant) -> list[list[int]]:
    """Indices into the 48-joint vector (right 0-23, left 24-47) of each action token, in token order."""
    groups = []
    for hand in variant.action_hands:
        offset = HANDS.index(hand) * JOINTS_PER_HAND
        groups += [[offset + j for j in group] for group in _hand_joint_groups(variant.action_tokens)]
    return groups


def tactile_indices(variant: Variant) -> list[int]:
    """Indices into the 40-sensor vector (right 0-19, left 20-39) of the variant's tactile tokens."""
    sensors = range(SENSORS_PER_HAND)
    return [HANDS.index(hand) * SENSORS_PER_HAND + s for hand in variant.tactile_hands for s in sensors]


DUAL, RIGHT, NONE = HANDS, ("right",), ()
_ENCODER = dict(pretrained=True, policy_object_state=False, scratch_vision=False)
_VT = dict(vision=True, tactile_hands=DUAL, action_hands=NONE, horizon=0, action_tokens="joint", object=False)
_VTA = {**_VT, "action_hands": DUAL, "horizon": 5}
_NO_ENCODER = dict(
    vision=False, tactile_hands=NONE, action_hands=NONE, horizon=0, action_tokens="joint", object=False,
    pretrained=False, scratch_vision=False, table="1",
)  # fmt: skip

_ALL = (
    Variant("V", **{**_VT, "tactile_hands": NONE}, **_ENCODER, table="1",
            description="image-only MAE pre-training"),
    Variant("T", **{**_VT, "vision": False}, **_ENCODER, table="1",
            description="bimanual tactile-only masked pre-training"),
    Variant("A", **{**_VTA, "vision": False, "tactile_hands": NONE}, **_ENCODER, table="1",
            description="bimanual action-only: reconstruct the current and predict 5 future actions"),
    Variant("VT", **_VT, **_ENCODER, table="1", description="joint visuo-tactile pre-training"),
    Variant("VTA", **_VTA, **_ENCODER, table="1", description="joint V+T+A pre-training, 5-step prediction"),
    Variant("VTO", **{**_VT, "object": True}, **_ENCODER, table="1",
            description="joint V+T pre-training that also reconstructs the object state"),
    Variant("VTAO", **{**_VTA, "object": True}, **_ENCODER, table="1,2", paper_seen="63±4",
            paper_unseen="51±7", description="ours: V+T+A, 5-step action prediction, object reconstruction"),
    Variant("VTA-Scr", **{**_NO_ENCODER, "vision": True, "tactile_hands": DUAL, "action_hands": DUAL,
            "scratch_vision": True}, policy_object_state=False,
            description="no pre-training: ResNet (V) and MLPs (T, A) trained end to end by RL"),
    Variant("Base", **_NO_ENCODER, policy_object_state=False, description="RL on proprioception only"),
    Variant("Base+Obj", **_NO_ENCODER, policy_object_state=True,
            description="RL on proprioception and the privileged object state"),
    Variant("v1", **_VTA, **_ENCODER, table="2", paper_seen="54±23", paper_unseen="39±15",
            description="= VTA"),
    Variant("v2", **{**_VTA, "action_hands": RIGHT}, **_ENCODER, table="2", paper_seen="46±15",
            paper_unseen="32±9", description="VTA with right-hand action only (24 action tokens)"),
    Variant("v3", **_VT, **_ENCODER, table="2", paper_seen="41±3", paper_unseen="30±3", description="= VT"),
    Variant("v4", **{**_VT, "tactile_hands": RIGHT}, **_ENCODER, table="2", paper_seen="37±17",
            paper_unseen="20±7", description="VT with right-hand tactile only (20 tactile tokens)"),
    Variant("v5", **{**_VTA, "horizon": 0}, **_ENCODER, table="2", paper_seen="35±25", paper_unseen="21±16",
            description="VTA reconstructing only the current action"),
    Variant("v6", **{**_VTA, "horizon": 1}, **_ENCODER, table="2", paper_seen="44±8", paper_unseen="17±5",
            description="VTA with 1-step action prediction"),
    Variant("v7", **{**_VTA, "action_tokens": "hand"}, **_ENCODER, table="2", paper_seen="31±4",
            paper_unseen="18±9", description="VTA with one action token per hand (1x2)"),
    Variant("v8", **{**_VTA, "action_tokens": "finger"}, **_ENCODER, table="2", paper_seen="50±16",
            paper_unseen="26±8", description="VTA with one action token per finger (5x2)"),
)  # fmt: skip

VARIANTS: dict[str, Variant] = {v.name: v for v in _ALL}
"""Every method by name: Table 1 / Fig. 4 (V .. Base+Obj), then Table 2 (v1 .. v8)."""
NAME_ALIASES = {"Ours": "VTAO"}
"""Table 2 calls VTAO "Ours"; :func:`get_variant` accepts it."""
TABLE1_METHODS = tuple(n for n, v in VARIANTS.items() if "1" in v.table.split(","))
TABLE2_METHODS = tuple(n for n, v in VARIANTS.items() if "2" in v.table.split(","))


def get_variant(name: str | Variant) -> Variant:
    """The variant called ``name`` (or ``name`` itself when it is a Variant)."""
    if isinstance(name, Variant):
        return name
    name = NAME_ALIASES.get(name, name)
    if name not in VARIANTS:
        raise ValueError(f"unknown variant {name!r}; expected one of {list(VARIANTS)} (or 'Ours' for VTAO)")
    return VARIANTS[name]


def pretrain_source(name: str) -> str:
    """The variant whose pre-training run provides ``name``'s encoder (v1 -> VTA, v3 -> VT, else itself)."""
    variant = get_variant(name)
    if not variant.pretrained:
        raise ValueError(f"variant {variant.name} has no pre-trained encoder")
    return next(v.name for v in VARIANTS.values() if v.pretrained and v.pretraining == variant.pretraining)


PRETRAINED_VARIANTS = tuple(dict.fromkeys(pretrain_source(n) for n, v in VARIANTS.items() if v.pretrained))
"""The distinct pre-training runs, in VARIANTS order (v1 and v3 reuse VTA and VT)."""


def _hands_cell(hands: tuple[str, ...]) -> str:
    return {DUAL: "dual", RIGHT: "right", NONE: NO}[hands]


def table2_row(variant: Variant) -> dict[str, str]:
    """The variant's settings in the words of the paper's Table 2 columns."""
    if not variant.action_hands:
        predict, tokens = NO, NO
    else:
        predict = f"{variant.horizon}steps" if variant.horizon else "NoPredict"
        per_hand = len(_hand_joint_groups(variant.action_tokens))
        tokens = f"{per_hand}x2" if len(variant.action_hands) == 2 else str(per_hand)
    cells = (_hands_cell(variant.tactile_hands), _hands_cell(variant.action_hands), predict, tokens)
    return dict(zip(TABLE2_COLUMNS, (*cells, YES if variant.object else NO), strict=True))


def table1_row(variant: Variant) -> dict[str, str]:
    """The variant's settings in the words of the paper's Table 1 columns."""
    letters = [("V", variant.vision), ("T", variant.tactile_hands), ("A", variant.action_hands)]
    modality = "+".join(letter for letter, used in letters if used) or NO
    joint = variant.pretrained and len([m for m in variant.modalities if m != "obj"]) > 1
    flags = (variant.pretrained, joint, variant.object)
    return dict(zip(TABLE1_COLUMNS, (modality, *(YES if f else NO for f in flags)), strict=True))
