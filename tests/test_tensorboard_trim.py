"""A resumed run's TensorBoard record keeps each step once (vtao_lib/rl/tensorboard_trim.py)."""

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from torch.utils.tensorboard import SummaryWriter

from vtao_lib.rl.tensorboard_trim import trim_events


def _steps(folder) -> list[int]:
    accumulator = EventAccumulator(str(folder))
    accumulator.Reload()
    return [event.step for event in accumulator.Scalars("train/loss")]


def test_points_past_the_checkpoint_go_and_the_resumed_ones_take_their_place(tmp_path):
    run = tmp_path / "stage1_1"
    writer = SummaryWriter(str(run))  # the killed run: iterations at 256 ... 2,560 steps
    for step in range(256, 2561, 256):
        writer.add_scalar("train/loss", 1.0 / step, step)
    writer.close()
    assert trim_events(tmp_path, 1536) == 4  # its checkpoint at 1,536 steps: 1,792 ... 2,560 dropped
    assert _steps(run) == list(range(256, 1537, 256))
    writer = SummaryWriter(str(run))  # the resumed run appends from the checkpoint on
    for step in range(1792, 2561, 256):
        writer.add_scalar("train/loss", 1.0 / step, step)
    writer.close()
    assert _steps(run) == list(range(256, 2561, 256))  # each step once, in order
    assert trim_events(tmp_path, 2560) == 0  # nothing past the last step: the files are left as they are
