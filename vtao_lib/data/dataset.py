"""Frame-level torch access to the VTAO dataset for pre-training (V, T, A, future actions, O).

Item i indexes the frames of the split's demos in trajectory order. Future actions are the joint positions
A of the next ``horizon`` frames (A_{t+1} .. A_{t+p}). Rule at a trajectory's end: a future step beyond the
last frame repeats the last frame's joint positions (the hands hold still) and is marked False in
``future_valid``, so a loss can ignore it or train the hold.

The low-dimensional arrays (a few MB for the paper's 61,684 frames) are always loaded; ``in_memory``
decides whether the images (and hand keypoints) are too, or are read per item from a file handle that
each DataLoader worker process opens for itself.
"""

import os
from pathlib import Path

import h5py
import numpy as np
import torch
from torch.utils.data import Dataset

from vtao_lib.data.store import DatasetSchemaError, check_schema, open_h5, read_array

MODALITIES = ("rgb", "tactile", "joint_pos", "object_state", "hand_keypoints")
LOW_DIM = ("tactile", "joint_pos", "object_state")  # always loaded, always in an item
PER_FRAME = ("rgb", "hand_keypoints")  # in an item only when required
STD_FLOOR = 1e-6


class VTAODataset(Dataset):
    """Frames of one split (``train``, ``valid`` or ``all``) of a merged VTAO HDF5 file."""

    def __init__(
        self,
        path: str | Path,
        horizon: int = 5,
        split: str = "train",
        require: tuple[str, ...] = ("rgb", "tactile", "joint_pos", "object_state"),
        image_size: int | None = None,
        in_memory: bool = True,
    ):
        if split not in ("train", "valid", "all"):
            raise ValueError(f"split: expected 'train', 'valid' or 'all', got {split!r}")
        if int(horizon) != horizon or horizon < 0:
            raise ValueError(f"horizon: expected a non-negative integer, got {horizon!r}")
        unknown = sorted(set(require) - set(MODALITIES))
        if unknown:
            raise ValueError(f"require: unknown modalities {unknown}; known: {list(MODALITIES)}")
        self.path, self.horizon, self.in_memory = Path(path), int(horizon), in_memory
        self.per_frame = tuple(key for key in PER_FRAME if key in require)
        with open_h5(self.path) as h5:
            check_schema(h5, require_masks=split != "all")
            names = self._split_names(h5, split)
            for name in names:
                for key in require:
                    if key not in h5["data"][name]:
                        raise DatasetSchemaError(f"{self.path.name}: {name}/{key}: missing, and required")
            self.image_size = int(h5["data"][names[0]]["rgb"].shape[1])
            if image_size is not None and image_size != self.image_size:
                raise DatasetSchemaError(
                    f"{self.path.name}: rgb: the images are {self.image_size} px, "
                    f"but image_size {image_size} was asked for"
                )
            self.demo_names = names
            self.trajectories = [int(h5["data"][name].attrs["trajectory"]) for name in names]
            self._lengths = np.array([h5["data"][name].attrs["num_samples"] for name in names])  # (D,)
            self._starts = np.concatenate([[0], np.cumsum(self._lengths)])  # (D + 1,)
            self._low_dim = {key: self._concatenate(h5, key) for key in LOW_DIM}  # key -> (total, ...)
            self._images = {key: self._concatenate(h5, key) for key in self.per_frame} if in_memory else {}
        self._h5: h5py.File | None = None
        self._h5_pid: int | None = None

    def _split_names(self, h5: h5py.File, split: str) -> list[str]:
        """Demo names of the split, in trajectory order."""
        names = list(h5["data"]) if split == "all" else [n.decode() for n in h5[f"mask/{split}"][()]]
        if not names:
            raise ValueError(f"{self.path.name}: split {split!r} has no demos")
        return sorted(names, key=lambda name: int(h5["data"][name].attrs["trajectory"]))

    def _concatenate(self, h5: h5py.File, key: str) -> np.ndarray:
        """``key`` of every demo of the split, one after the other; non-finite values are refused."""
        parts = []
        for name in self.demo_names:
            where = f"{self.path.name}: {name}/{key}"
            array = read_array(h5["data"][name][key], where)
            if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
                finite_rows = np.isfinite(array.reshape(len(array), -1)).all(axis=1)  # (N,)
                raise DatasetSchemaError(f"{where}: non-finite values at frame {int(np.argmin(finite_rows))}")
            parts.append(array)
        return np.concatenate(parts)

    def __len__(self) -> int:
        return int(self._starts[-1])

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_h5": None, "_h5_pid": None}  # h5py handles do not cross processes

    def _file(self) -> h5py.File:
        if self._h5 is None or self._h5_pid != os.getpid():
            self._h5, self._h5_pid = h5py.File(self.path, "r"), os.getpid()
        return self._h5

    def _per_frame(self, key: str, demo: int, frame: int) -> np.ndarray:
        if self.in_memory:
            return self._images[key][self._starts[demo] + frame]
        name = self.demo_names[demo]
        return read_array(self._file()["data"][name][key], f"{self.path.name}: {name}/{key}", frame)

    def __getitem__(self, index: int) -> dict:
        if not -len(self) <= index < len(self):
            raise IndexError(f"index {index} out of range for {len(self)} frames")
        index %= len(self)
        demo = int(np.searchsorted(self._starts, index, side="right") - 1)
        frame, length = index - int(self._starts[demo]), int(self._lengths[demo])
        future = frame + np.arange(1, self.horizon + 1)  # (p,)
        future_rows = self._starts[demo] + np.minimum(future, length - 1)  # (p,)
        item = {key: torch.from_numpy(self._low_dim[key][index].astype(np.float32)) for key in LOW_DIM}
        item["future_actions"] = torch.from_numpy(self._low_dim["joint_pos"][future_rows])  # (p, 48)
        item["future_valid"] = torch.from_numpy(future < length)
        if "rgb" in self.per_frame:
            image = self._per_frame("rgb", demo, frame)  # (S, S, 3) uint8
            item["rgb"] = torch.from_numpy(np.ascontiguousarray(image.transpose(2, 0, 1))).float().div_(255.0)
        if "hand_keypoints" in self.per_frame:
            item["hand_keypoints"] = torch.from_numpy(self._per_frame("hand_keypoints", demo, frame))
        item["demo"], item["frame"] = self.trajectories[demo], frame
        return item

    def statistics(self) -> dict[str, dict[str, np.ndarray]]:
        """Mean and std (float32, std >= 1e-6) of joint_pos and object_state over the split's frames."""
        stats = {}
        for key in ("joint_pos", "object_state"):
            values = self._low_dim[key].astype(np.float64)  # (total, D)
            stats[key] = {
                "mean": values.mean(axis=0).astype(np.float32),
                "std": np.maximum(values.std(axis=0), STD_FLOOR).astype(np.float32),
            }
        return stats
