"""The processed VTAO dataset in HDF5 (robomimic layout), schema ``vtao-dataset`` version 2.

File attrs: ``schema``, ``version``, ``config`` (the caller's YAML/JSON text), ``commit``, ``created_by``.
``data/`` (attrs ``total`` frames, ``frame_rate`` Hz) holds ``demo_<k>`` groups, k = trajectory id, with
attrs ``trajectory``, ``bottle_id``, ``num_samples`` (+ the caller's extra scalars) and datasets:

- ``rgb`` (N, S, S, 3) uint8, one frame per chunk (``RGB_COMPRESSION``);
- ``tactile`` (N, 40) uint8 in {0, 1}, right hand's 20 sensors then the left's;
- ``joint_pos`` (N, 48) float32 rad, right hand's 24 joints then the left's (A);
- ``object_state`` (N, 9) float32, camera frame: position (m), rotation vector (rad), width/height/depth (m);
- ``timestamps`` (N,) float64 s since the trajectory's first kept frame (starts at 0, increasing);
- optional ``hand_keypoints`` (N, 2, 21, 3) float32 m, camera frame (hand 0 right, 1 left).

``mask/train`` and ``mask/valid`` list demo names (fixed-length bytes); the split is by trajectory.
Shards (``write_shard``) have no masks; ``merge_shards`` joins them and draws the split.

Every demo dataset carries HDF5's fletcher32 checksum (version 2; version 1 had none): a flipped byte fails
its read with the file, demo and key named (``open_h5``, ``read_array``) instead of passing on garbage.
"""

import re
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import h5py
import numpy as np

from vtao_lib.atomic import replacing

SCHEMA = "vtao-dataset"
SCHEMA_VERSION = 2
# key -> (shape after the frame axis, dtype); "S" is the image side, the same in every demo.
DEMO_ARRAYS = {
    "rgb": (("S", "S", 3), np.uint8),
    "tactile": ((40,), np.uint8),
    "joint_pos": ((48,), np.float32),
    "object_state": ((9,), np.float32),
    "timestamps": ((), np.float64),
}
OPTIONAL_DEMO_ARRAYS = {"hand_keypoints": ((2, 21, 3), np.float32)}
FILE_ATTRS = ("config", "commit", "created_by")
# Rendered frames: lzf is ~8-10x smaller than none; a random one-frame read costs ~40 us (96 px) and
# ~210 us (224 px) against ~10 and ~40 us uncompressed: small next to a training step.
RGB_COMPRESSION = "lzf"
_DEMO_NAME = re.compile(r"demo_(\d+)")


class DatasetSchemaError(ValueError):
    """A dataset file that does not follow the schema; the message names the demo and the key."""


@contextmanager
def open_h5(path: str | Path) -> Iterator[h5py.File]:
    """An HDF5 file opened for reading; one that is not HDF5 (truncated, overwritten) fails naming it."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"{path}: no such dataset file")
    try:
        h5 = h5py.File(path, "r")
    except OSError as err:
        raise DatasetSchemaError(
            f"{path}: not a readable HDF5 file (truncated or corrupt?); expected a dataset written by "
            f"vtao_lib.data.store ({err})"
        ) from err
    try:
        yield h5
    finally:
        h5.close()


def read_array(dataset: h5py.Dataset, where: str, index=()) -> np.ndarray:
    """``dataset[index]``; a read that fails (checksum mismatch, truncated file) names ``where``."""
    try:
        return dataset[index]
    except OSError as err:
        raise DatasetSchemaError(
            f"{where}: cannot be read: its checksum fails or the file is truncated; rebuild it ({err})"
        ) from err


def demo_name(trajectory: int) -> str:
    return f"demo_{int(trajectory)}"


def _plain(value):
    """numpy scalars (as h5py returns attrs) as Python values, for messages."""
    return value.item() if isinstance(value, np.generic) else value


def _fail(condition: bool, where: str, problem: str) -> None:
    if not condition:
        raise DatasetSchemaError(f"{where}: {problem}")


def _check_demo(where: str, group: h5py.Group, side: dict) -> int:
    """Checks one demo group and returns its length; side["S"] is bound by the first rgb seen."""
    _fail(isinstance(group, h5py.Group), where, "must be a group")
    for key in ("trajectory", "bottle_id", "num_samples"):
        _fail(key in group.attrs, where, f"missing attribute {key!r}")
    length = int(group.attrs["num_samples"])
    _fail(length >= 1, where, "a demo needs at least one frame")
    match = _DEMO_NAME.fullmatch(group.name.rsplit("/", 1)[-1])
    _fail(match is not None, where, "demo groups must be named demo_<trajectory>")
    _fail(
        int(match.group(1)) == int(group.attrs["trajectory"]), where, "trajectory attribute differs from name"
    )
    for key, (shape, dtype) in {**DEMO_ARRAYS, **OPTIONAL_DEMO_ARRAYS}.items():
        if key in OPTIONAL_DEMO_ARRAYS and key not in group:
            continue
        _fail(isinstance(group.get(key), h5py.Dataset), f"{where}/{key}", "missing dataset")
        array = group[key]
        _fail(array.dtype == dtype, f"{where}/{key}", f"dtype must be {np.dtype(dtype)}, got {array.dtype}")
        _fail(array.fletcher32, f"{where}/{key}", "written without its fletcher32 checksum")
        if "S" in shape and "S" not in side and array.ndim == 4:
            side["S"] = array.shape[1]
        expected = (length, *(side.get(d, -1) if isinstance(d, str) else d for d in shape))
        _fail(
            array.shape[0] == length,
            f"{where}/{key}",
            f"length {array.shape[0]} does not match num_samples {length}",
        )
        _fail(array.shape == expected, f"{where}/{key}", f"shape must be {expected}, got {array.shape}")
    times = read_array(group["timestamps"], f"{where}/timestamps")  # (N,)
    _fail(
        times[0] == 0.0 and bool(np.all(np.diff(times) > 0)),
        f"{where}/timestamps",
        "must start at 0 and increase strictly",
    )
    return length


def _check_masks(where: str, h5: h5py.File, demos: set[str]) -> None:
    split = {}
    for name in ("train", "valid"):
        mask = h5.get(f"mask/{name}")
        _fail(isinstance(mask, h5py.Dataset) and mask.dtype.kind == "S", f"{where}: mask/{name}", "missing")
        split[name] = {n.decode() for n in mask[()]}
        unknown = sorted(split[name] - demos)
        _fail(not unknown, f"{where}: mask/{name}", f"names demos that are not in data/: {unknown}")
    _fail(not split["train"] & split["valid"], f"{where}: mask", "train and valid overlap")
    _fail(split["train"] | split["valid"] == demos, f"{where}: mask", "train and valid must cover every demo")


def check_schema(h5file: h5py.File | str | Path, require_masks: bool = True) -> None:
    """Raise DatasetSchemaError unless the file follows the schema (masks optional for shards)."""
    if not isinstance(h5file, h5py.File):
        with open_h5(h5file) as h5:
            return check_schema(h5, require_masks)
    where = Path(h5file.filename).name
    attrs = h5file.attrs
    _fail(
        attrs.get("schema") == SCHEMA and attrs.get("version") == SCHEMA_VERSION,
        where,
        f"expected schema {SCHEMA!r} version {SCHEMA_VERSION}, "
        f"got {_plain(attrs.get('schema'))!r} version {_plain(attrs.get('version'))!r}",
    )
    for key in FILE_ATTRS:
        _fail(key in attrs, where, f"missing file attribute {key!r}")
    data = h5file.get("data")
    _fail(isinstance(data, h5py.Group), where, "missing group data/")
    for key in ("total", "frame_rate"):
        _fail(key in data.attrs, f"{where}: data", f"missing attribute {key!r}")
    side: dict = {}
    total = sum(_check_demo(f"{where}: {name}", data[name], side) for name in data)
    _fail(
        int(data.attrs["total"]) == total, f"{where}: data", f"total {data.attrs['total']} != {total} frames"
    )
    if require_masks or "mask" in h5file:
        _check_masks(where, h5file, set(data))


def _check_attrs(attrs: dict) -> None:
    missing = [key for key in (*FILE_ATTRS, "frame_rate") if key not in attrs]
    if missing:
        raise ValueError(f"attrs: missing {missing}")
    if not float(attrs["frame_rate"]) > 0:
        raise ValueError(f"attrs: frame_rate must be positive, got {attrs['frame_rate']!r}")


def _write_file_attrs(h5: h5py.File, attrs: dict) -> h5py.Group:
    """File attrs and the data/ group (demos in insertion order)."""
    h5.attrs["schema"], h5.attrs["version"] = SCHEMA, SCHEMA_VERSION
    for key, value in attrs.items():
        if key != "frame_rate":
            h5.attrs[key] = value
    data = h5.create_group("data", track_order=True)
    data.attrs["frame_rate"] = float(attrs["frame_rate"])
    return data


def _write_demo(data: h5py.Group, demo: dict) -> int:
    """One demo dict (arrays by key, trajectory, bottle_id, optional attrs) -> data/demo_<k>; its length."""
    known = {*DEMO_ARRAYS, *OPTIONAL_DEMO_ARRAYS, "trajectory", "bottle_id", "attrs"}
    name = demo_name(demo["trajectory"])
    unknown = sorted(set(demo) - known)
    if unknown:
        raise ValueError(f"{name}: unknown keys {unknown}")
    for key in ("rgb", "tactile"):
        if np.asarray(demo[key]).dtype != np.uint8:
            raise ValueError(f"{name}/{key}: must be uint8, got {np.asarray(demo[key]).dtype}")
    if np.any(np.asarray(demo["tactile"]) > 1):
        raise ValueError(f"{name}/tactile: must be binary (0 or 1)")
    length = len(np.asarray(demo["timestamps"]))
    if length < 1:
        raise ValueError(f"{name}: a demo needs at least one frame")
    extra = demo.get("attrs", {})
    not_scalar = sorted(key for key, value in extra.items() if np.ndim(value) != 0)
    if not_scalar:
        raise ValueError(f"{name}: extra attrs must be scalars, not {not_scalar}")
    group = data.create_group(name)
    for key, (_, dtype) in {**DEMO_ARRAYS, **OPTIONAL_DEMO_ARRAYS}.items():
        if key not in demo:
            continue
        array = np.asarray(demo[key], dtype=dtype)
        if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
            raise ValueError(f"{name}/{key}: values must be finite")
        if key == "rgb":
            group.create_dataset(
                key, data=array, chunks=(1, *array.shape[1:]), compression=RGB_COMPRESSION, fletcher32=True
            )
        else:
            group.create_dataset(key, data=array, fletcher32=True)
    group.attrs.update(
        {"trajectory": int(demo["trajectory"]), "bottle_id": int(demo["bottle_id"]), "num_samples": length}
    )
    group.attrs.update(extra)
    return length


def _write_atomic(path: Path, fill) -> Path:
    """fill(h5py.File) writes a temporary file beside path, which is renamed onto path."""
    with replacing(path) as tmp, h5py.File(tmp, "w") as h5:
        fill(h5)
    return Path(path)


def write_shard(path: str | Path, demos: list[dict], attrs: dict) -> Path:
    """Write demos (see ``_write_demo``) to an HDF5 shard atomically; attrs: config, commit, created_by,
    frame_rate (goes to data/) and any extra scalar file attrs."""
    _check_attrs(attrs)
    trajectories = [int(demo["trajectory"]) for demo in demos]
    if len(set(trajectories)) != len(trajectories):
        raise ValueError(f"write_shard: repeated trajectory ids in {sorted(trajectories)}")

    def fill(h5: h5py.File) -> None:
        data = _write_file_attrs(h5, attrs)
        data.attrs["total"] = sum(
            _write_demo(data, demo) for demo in sorted(demos, key=lambda d: d["trajectory"])
        )
        check_schema(h5, require_masks=False)

    return _write_atomic(path, fill)


def split_trajectories(
    trajectories: list[int], validation_fraction: float, seed: int
) -> tuple[list[int], list[int]]:
    """Trajectory-level (train, valid) ids: round(fraction * n) drawn by Generator(seed), at least one of
    each when fraction > 0 and n >= 2, never all of them; both lists sorted."""
    if not 0.0 <= validation_fraction < 1.0:
        raise ValueError(f"validation_fraction must be in [0, 1), got {validation_fraction}")
    ordered = sorted(trajectories)
    n_valid = round(validation_fraction * len(ordered))
    if validation_fraction > 0 and len(ordered) >= 2:
        n_valid = max(n_valid, 1)
    n_valid = min(n_valid, max(len(ordered) - 1, 0))
    chosen = np.random.default_rng(seed).permutation(len(ordered))[:n_valid]
    valid = sorted(ordered[i] for i in chosen)
    return [t for t in ordered if t not in valid], valid


def merge_shards(
    shard_paths: list[str | Path], out_path: str | Path, validation_fraction: float, seed: int, attrs: dict
) -> Path:
    """Copy every shard's demos into one file (by trajectory id) with a train/valid split, atomically.

    attrs as for ``write_shard``; every shard's frame_rate must equal attrs["frame_rate"].
    """
    _check_attrs(attrs)
    with ExitStack() as stack:
        shards = [stack.enter_context(open_h5(path)) for path in shard_paths]
        owner: dict[str, tuple[h5py.File, Path]] = {}
        for path, shard in zip(shard_paths, shards, strict=True):
            check_schema(shard, require_masks=False)
            if float(shard["data"].attrs["frame_rate"]) != float(attrs["frame_rate"]):
                raise ValueError(
                    f"{path}: frame_rate {shard['data'].attrs['frame_rate']} != {attrs['frame_rate']}"
                )
            for name in shard["data"]:
                if name in owner:
                    raise ValueError(f"{name} is in two shards: {owner[name][1]} and {path}")
                owner[name] = (shard, Path(path))
        trajectories = [int(shard[f"data/{name}"].attrs["trajectory"]) for name, (shard, _) in owner.items()]
        train, valid = split_trajectories(trajectories, validation_fraction, seed)

        def fill(h5: h5py.File) -> None:
            data = _write_file_attrs(h5, attrs)
            for trajectory in sorted(trajectories):
                name = demo_name(trajectory)
                shard = owner[name][0]
                shard.copy(shard[f"data/{name}"], data, name=name)
            data.attrs["total"] = sum(int(data[name].attrs["num_samples"]) for name in data)
            for split, ids in (("train", train), ("valid", valid)):
                h5.create_dataset(f"mask/{split}", data=np.array([demo_name(t) for t in ids], dtype="S"))
            check_schema(h5, require_masks=True)

        return _write_atomic(out_path, fill)
