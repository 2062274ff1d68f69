"""The raw capture format: one directory per trajectory, the contract for real and synthetic captures.

``<root>/traj_<k:04d>/`` (k = trajectory id) holds five files:

``meta.json``
    ``{"format": "vtao-raw", "version": 1, "trajectory": k, "bottle_id": int, "bottle_size": [w, h, d]`` (m),
    ``"person_seed": int, "streams": {"rgb": {"hz": 30.0, "latency": s}, "tactile": {"hz": 200.0,
    "latency": s}, "mocap": {"hz": 1000.0, "latency": s}}, "camera": {"width": W, "height": H, "K": 3x3},
    "hands": ["right", "left"], "tactile_sensors": [20 names], "keypoints": [21 names],
    "demonstration": {...}}``. The sensor and keypoint names are those of ``vtao_lib.assets.hand_model``
    (``TACTILE_SENSORS``, ``KEYPOINT_NAMES``) in that order; ``demonstration`` is free-form (e.g. the
    number of turns, the true cap angle). A stream's latency is the delay from capture to the PC's receive
    stamp: capture time = t - latency.
``rgb.npz`` (deflate-compressed)
    ``t`` (N_v,) float64 PC receive time in s; ``frames`` (N_v, H, W, 3) uint8 RGB.
``tactile.npz``
    ``t`` (N_c,) float64; ``volts`` (N_c, 40) float32: right hand's 20 sensors, then the left hand's.
``mocap.npz`` (world frame, m; poses are [x, y, z, qx, qy, qz, qw])
    ``t`` (N_m,) float64; ``keypoints`` (N_m, 2, 21, 3) float32 (hand 0 right, 1 left);
    ``forearm_pose`` (N_m, 2, 7) float64, each hand's forearm rigid body; ``bottle_pose`` (N_m, 7)
    float64; ``cap_angle`` (N_m,) float64 rad, the cap about its axis relative to the bottle;
    ``head_pose`` (N_m, 7) float64, the headset's rigid body.
``calibration.npz`` (V views of an M-marker board, see ``calibration.estimate_camera_from_rigid_body``)
    ``board_world`` (V, M, 3) float64 mocap markers; ``head_pose`` (V, 7) float64; ``board_camera``
    (V, M, 3) float64, the markers located in the camera frame.

Timestamps are strictly increasing; all float arrays are finite (fill mocap gaps before writing). Writing
is atomic: the directory is built as ``traj_<k:04d>.tmp`` and renamed when complete, so a directory with
the final name is always whole; ``list_raw_trajectories`` skips ``*.tmp`` leftovers.
"""

import json
import re
import shutil
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vtao_lib.assets.hand_model import KEYPOINT_NAMES, TACTILE_SENSORS
from vtao_lib.atomic import write_atomic

# Module import, not ``from ... import``: sync imports this module too.
from vtao_lib.data import sync

RAW_FORMAT = "vtao-raw"
RAW_VERSION = 1
HANDS = ("right", "left")
TACTILE_SENSOR_NAMES = tuple(name for name, _ in TACTILE_SENSORS)
STREAMS = ("rgb", "tactile", "mocap")
# record -> key -> (shape, dtype); a named axis must agree across the record ("N": its timestamps).
RECORDS = {
    "rgb": {"t": (("N",), np.float64), "frames": (("N", "H", "W", 3), np.uint8)},
    "tactile": {"t": (("N",), np.float64), "volts": (("N", 2 * len(TACTILE_SENSORS)), np.float32)},
    "mocap": {
        "t": (("N",), np.float64),
        "keypoints": (("N", 2, len(KEYPOINT_NAMES), 3), np.float32),
        "forearm_pose": (("N", 2, 7), np.float64),
        "bottle_pose": (("N", 7), np.float64),
        "cap_angle": (("N",), np.float64),
        "head_pose": (("N", 7), np.float64),
    },
    "calibration": {
        "board_world": (("V", "M", 3), np.float64),
        "head_pose": (("V", 7), np.float64),
        "board_camera": (("V", "M", 3), np.float64),
    },
}
COMPRESSED_RECORDS = ("rgb",)  # rendered frames deflate ~13x for ~10% of the render time; floats barely do
_NPZ_ERRORS = (zipfile.BadZipFile, EOFError, ValueError, OSError, zlib.error)
_DIRECTORY = re.compile(r"traj_(\d+)")


class RawDataError(ValueError):
    """A raw trajectory that does not follow the format; the message names the trajectory and stream."""


@dataclass
class RawTrajectory:
    """One trajectory of the raw format; array fields are ``<record>_<key>`` (shapes in the docstring)."""

    trajectory: int
    bottle_id: int
    bottle_size: np.ndarray  # (3,) width, height, depth in m
    person_seed: int
    streams: dict[str, dict[str, float]]  # {"rgb": {"hz": 30.0, "latency": s}, "tactile": ..., "mocap": ...}
    camera_K: np.ndarray  # (3, 3)
    rgb_t: np.ndarray  # (N_v,)
    rgb_frames: np.ndarray  # (N_v, H, W, 3) uint8
    tactile_t: np.ndarray  # (N_c,)
    tactile_volts: np.ndarray  # (N_c, 40)
    mocap_t: np.ndarray  # (N_m,)
    mocap_keypoints: np.ndarray  # (N_m, 2, 21, 3)
    mocap_forearm_pose: np.ndarray  # (N_m, 2, 7)
    mocap_bottle_pose: np.ndarray  # (N_m, 7)
    mocap_cap_angle: np.ndarray  # (N_m,)
    mocap_head_pose: np.ndarray  # (N_m, 7)
    calibration_board_world: np.ndarray  # (V, M, 3)
    calibration_head_pose: np.ndarray  # (V, 7)
    calibration_board_camera: np.ndarray  # (V, M, 3)
    demonstration: dict = field(default_factory=dict)


def _fail(condition: bool, where: str, stream: str, problem: str) -> None:
    if not condition:
        raise RawDataError(f"{where}: {stream}: {problem}")


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(value)


def _check_meta(where: str, meta: dict) -> None:
    _fail(isinstance(meta, dict), where, "meta", "meta.json must hold an object")
    _fail(
        meta.get("format") == RAW_FORMAT and meta.get("version") == RAW_VERSION,
        where,
        "meta",
        f"expected format {RAW_FORMAT!r} version {RAW_VERSION}, "
        f"got format {meta.get('format')!r} version {meta.get('version')!r}",
    )
    for key in ("trajectory", "bottle_id", "person_seed"):
        _fail(_is_int(meta.get(key)), where, "meta", f"{key} must be an integer, got {meta.get(key)!r}")
    size = meta.get("bottle_size")
    _fail(
        isinstance(size, list) and len(size) == 3 and all(_is_number(s) and s > 0 for s in size),
        where,
        "meta",
        f"bottle_size must be 3 positive lengths [w, h, d], got {size!r}",
    )
    streams = meta.get("streams")
    _fail(
        isinstance(streams, dict) and set(streams) == set(STREAMS),
        where,
        "meta",
        f"streams must describe exactly {list(STREAMS)}",
    )
    for name in STREAMS:
        info = streams[name]
        _fail(
            isinstance(info, dict) and _is_number(info.get("hz")) and info["hz"] > 0,
            where,
            name,
            f"meta.json needs a positive 'hz', got {info!r}",
        )
        _fail(
            _is_number(info.get("latency")), where, name, f"meta.json needs a finite 'latency', got {info!r}"
        )
    camera = meta.get("camera")
    _fail(
        isinstance(camera, dict)
        and all(_is_int(camera.get(k)) and camera[k] > 0 for k in ("width", "height"))
        and np.shape(camera.get("K")) == (3, 3)
        and np.all(np.isfinite(np.asarray(camera["K"], dtype=float))),
        where,
        "rgb",
        f"meta.json camera needs positive width, height and a finite 3x3 K, got {camera!r}",
    )
    for key, names in (
        ("hands", HANDS),
        ("tactile_sensors", TACTILE_SENSOR_NAMES),
        ("keypoints", KEYPOINT_NAMES),
    ):
        _fail(
            meta.get(key) == list(names), where, "meta", f"{key} must be {list(names)}, got {meta.get(key)!r}"
        )
    _fail(isinstance(meta.get("demonstration"), dict), where, "meta", "demonstration must be an object")
    match = _DIRECTORY.fullmatch(where)
    _fail(
        match is None or int(match.group(1)) == meta["trajectory"],
        where,
        "meta",
        f"trajectory {meta['trajectory']} does not match the directory name",
    )


def _check_record(where: str, record: str, arrays: dict[str, np.ndarray], dims: dict[str, int]) -> None:
    """Keys, shapes, dtypes, finiteness and timestamps of one record; binds its named axes into dims."""
    dims = dict(dims)
    for key, (shape, dtype) in RECORDS[record].items():
        _fail(key in arrays, where, record, f"missing array {key!r}")
        array = arrays[key]
        _fail(array.dtype == dtype, where, record, f"{key} must be {np.dtype(dtype)}, got {array.dtype}")
        _fail(array.ndim == len(shape), where, record, f"{key} must have shape {shape}, got {array.shape}")
        for axis, (size, expected) in enumerate(zip(array.shape, shape, strict=True)):
            if isinstance(expected, str) and expected not in dims:
                dims[expected] = size
            bound = dims[expected] if isinstance(expected, str) else expected
            if expected == "N" and size != bound:
                raise RawDataError(
                    f"{where}: {record}: {key} has {size} samples but its timestamps t have {bound}"
                )
            named = f" ({expected})" if isinstance(expected, str) else ""
            _fail(size == bound, where, record, f"{key} axis {axis} must be {bound}{named}, got {size}")
        if array.dtype.kind == "f":
            _fail(bool(np.all(np.isfinite(array))), where, record, f"{key} has non-finite values")
        if key == "t":
            sync.check_timestamps(array, record, where)
    if record == "calibration":
        _fail(dims["V"] >= 1 and dims["M"] >= 1, where, record, "needs at least one view and one marker")


def _check_records(where: str, meta: dict, records: dict[str, dict[str, np.ndarray]]) -> None:
    """All records against the format; meta (already checked) gives the frame size."""
    dims = {"H": meta["camera"]["height"], "W": meta["camera"]["width"]}
    for record, arrays in records.items():
        _check_record(where, record, arrays, dims)


def _frame_size(traj: RawTrajectory) -> tuple[int, int]:
    """(H, W) of the frames, which give the meta.json camera size."""
    shape = np.shape(traj.rgb_frames)
    _fail(len(shape) == 4, f"traj_{traj.trajectory:04d}", "rgb", f"frames must be (N, H, W, 3), got {shape}")
    return int(shape[1]), int(shape[2])


def _meta_of(traj: RawTrajectory) -> dict:
    height, width = _frame_size(traj)
    return {
        "format": RAW_FORMAT,
        "version": RAW_VERSION,
        "trajectory": int(traj.trajectory),
        "bottle_id": int(traj.bottle_id),
        "bottle_size": [float(s) for s in np.asarray(traj.bottle_size).reshape(-1)],
        "person_seed": int(traj.person_seed),
        "streams": {name: {k: float(v) for k, v in info.items()} for name, info in traj.streams.items()},
        "camera": {
            "width": width,
            "height": height,
            "K": np.asarray(traj.camera_K, dtype=np.float64).tolist(),
        },
        "hands": list(HANDS),
        "tactile_sensors": list(TACTILE_SENSOR_NAMES),
        "keypoints": list(KEYPOINT_NAMES),
        "demonstration": traj.demonstration,
    }


def _records_of(traj: RawTrajectory) -> dict[str, dict[str, np.ndarray]]:
    """The arrays by record; floating-point inputs are cast to the format's float dtype."""
    records = {}
    for record, spec in RECORDS.items():
        records[record] = {}
        for key, (_, dtype) in spec.items():
            array = np.asarray(getattr(traj, f"{record}_{key}"))
            if array.dtype.kind == "f" and np.dtype(dtype).kind == "f":
                array = array.astype(dtype, copy=False)
            records[record][key] = array
    return records


def _json_default(value):
    if isinstance(value, np.generic | np.ndarray):
        return value.tolist()
    raise TypeError(f"demonstration: {type(value).__name__} is not JSON serialisable")


def _write_file_atomic(path: Path, data_writer) -> None:
    """data_writer(binary file) writes path's contents into a temporary sibling that is then renamed."""
    write_atomic(path, data_writer)


def write_raw_trajectory(root: str | Path, traj: RawTrajectory, overwrite: bool = False) -> Path:
    """Validate traj, write ``<root>/traj_<k:04d>/`` atomically and return its path.

    An existing trajectory directory is a FileExistsError unless ``overwrite``.
    """
    final = Path(root) / f"traj_{int(traj.trajectory):04d}"
    meta, records = _meta_of(traj), _records_of(traj)
    _check_meta(final.name, meta)
    _check_records(final.name, meta, records)
    meta_text = json.dumps(meta, indent=1, default=_json_default).encode()
    if final.exists() and not overwrite:
        raise FileExistsError(f"{final} exists (pass overwrite=True to replace it)")
    building = final.with_name(final.name + ".tmp")
    shutil.rmtree(building, ignore_errors=True)
    building.mkdir(parents=True)
    try:
        _write_file_atomic(building / "meta.json", lambda f: f.write(meta_text))
        for record, arrays in records.items():
            save = np.savez_compressed if record in COMPRESSED_RECORDS else np.savez
            _write_file_atomic(
                building / f"{record}.npz", lambda f, save=save, arrays=arrays: save(f, **arrays)
            )
        if final.exists():
            shutil.rmtree(final)
        building.rename(final)
    except BaseException:
        shutil.rmtree(building, ignore_errors=True)
        raise
    return final


def _load_record(path: Path, where: str, record: str) -> dict[str, np.ndarray]:
    file = path / f"{record}.npz"
    _fail(file.is_file(), where, record, f"missing file {file.name}")
    try:
        npz = np.load(file, allow_pickle=False)
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise ValueError("not an npz archive")
        with npz:
            return {key: npz[key] for key in RECORDS[record] if key in npz.files}
    except _NPZ_ERRORS as error:
        raise RawDataError(f"{where}: {record}: {file.name} is truncated or corrupt ({error!r})") from error


def read_raw_trajectory(path: str | Path) -> RawTrajectory:
    """Read and validate one trajectory directory; RawDataError names the directory and the stream."""
    path = Path(path)
    where = path.name
    meta_file = path / "meta.json"
    _fail(meta_file.is_file(), where, "meta", "missing file meta.json")
    try:
        meta = json.loads(meta_file.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise RawDataError(f"{where}: meta: meta.json is not valid JSON ({error})") from error
    _check_meta(where, meta)
    records = {record: _load_record(path, where, record) for record in RECORDS}
    _check_records(where, meta, records)
    return RawTrajectory(
        trajectory=meta["trajectory"],
        bottle_id=meta["bottle_id"],
        bottle_size=np.asarray(meta["bottle_size"], dtype=np.float64),
        person_seed=meta["person_seed"],
        streams=meta["streams"],
        camera_K=np.asarray(meta["camera"]["K"], dtype=np.float64),
        demonstration=meta["demonstration"],
        **{f"{record}_{key}": array for record, arrays in records.items() for key, array in arrays.items()},
    )


def list_raw_trajectories(root: str | Path) -> list[Path]:
    """The complete trajectory directories under root, by trajectory id (``*.tmp`` builds are skipped)."""
    found = [p for p in Path(root).iterdir() if p.is_dir() and _DIRECTORY.fullmatch(p.name)]
    return sorted(found, key=lambda p: int(_DIRECTORY.fullmatch(p.name).group(1)))
