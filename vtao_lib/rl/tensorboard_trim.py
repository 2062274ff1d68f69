"""TensorBoard's record of a resumed run without the steps it repeats.

A run killed after its last checkpoint had already written TensorBoard points for the iterations after it;
the resumed run writes those steps again (``reset_num_timesteps=False`` appends to the same run folder), so
TensorBoard would show every such step twice. Before a resume, :func:`trim_events` rewrites each event file
of the run without the points past the checkpoint's step (under a temporary name, renamed into place).
"""

from __future__ import annotations

from pathlib import Path

from tensorboard.backend.event_processing.event_file_loader import RawEventFileLoader
from tensorboard.compat.proto.event_pb2 import Event
from tensorboard.summary.writer.record_writer import RecordWriter

from vtao_lib.atomic import replacing


def trim_events(folder: Path, last_step: int) -> int:
    """Drop every event with a step past ``last_step`` from the event files under ``folder`` (file headers
    and other step-0 records stay); the number of events dropped."""
    dropped = 0
    for path in sorted(Path(folder).rglob("events.out.tfevents.*")):
        records = list(RawEventFileLoader(str(path)).Load())  # the bytes as written, nothing converted
        kept = [record for record in records if Event.FromString(record).step <= last_step]
        if len(kept) == len(records):
            continue
        dropped += len(records) - len(kept)
        with replacing(path) as tmp, open(tmp, "wb") as f:
            writer = RecordWriter(f)
            for record in kept:
                writer.write(record)
            writer.flush()
    return dropped
