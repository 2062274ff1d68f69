"""A job's console line, read from its log: the error line of a failed job, the last line of one that
succeeded, whatever bytes the log ends with."""

import subprocess
import sys

from vtao_lib.jobs import console
from vtao_lib.jobs.failure_mark import read_mark

# What papermill leaves in a log when a cell fails (colour codes included), after a progress bar.
PAPERMILL_LOG = (
    "Executing:  40%|\u2588\u2588\u2588\u2588      | 4/10 [00:01<00:02]\r"
    "Executing:  50%|\u2588\u2588\u2588\u2588\u2588     | 5/10 [00:02<00:02]\n"
    "Traceback (most recent call last):\n"
    '  File "papermill/execute.py", line 131, in execute_notebook\n'
    "papermill.exceptions.PapermillExecutionError: \n"
    "---------------------------------------------------------------------------\n"
    'Exception encountered at "In [3]":\n'
    "\x1b[0;31mDatasetSchemaError\x1b[0m                        Traceback (most recent call last)\n"
    "Cell \x1b[0;32mIn[3], line 2\x1b[0m\n"
    "\x1b[0;31mDatasetSchemaError\x1b[0m: vtao.h5: demo_0/rgb: cannot be read: its checksum fails\n"
    "\n"
)


def test_the_error_line_of_a_failed_notebook(tmp_path):
    log = tmp_path / "dataset_report_smoke.log"
    log.write_bytes(PAPERMILL_LOG.encode())
    assert console.error_lines(console.log_lines(log)) == [
        "DatasetSchemaError: vtao.h5: demo_0/rgb: cannot be read: its checksum fails"
    ]
    run = subprocess.run(
        [sys.executable, "-m", "vtao_lib.jobs.console", "failed", str(log), "1"],
        capture_output=True,
        text=True,
    )
    assert run.stderr.splitlines() == [
        f"[dataset_report_smoke] failed (exit 1); {log} ends:",
        "    DatasetSchemaError: vtao.h5: demo_0/rgb: cannot be read: its checksum fails",
        f"[dataset_report_smoke] its previous outputs stay (Snakemake restores them); the next run reruns it "
        f"({tmp_path / 'failed' / log.name})",
    ]
    assert read_mark(log).startswith("failed at ") and "(exit 1," in read_mark(log)


def test_without_an_exception_the_last_lines_are_shown():
    lines = ["epoch 1: train 5.1", "epoch 2: train 4.9", "usage: pretrain [-h]", "pretrain: error: --out"]
    assert console.error_lines(lines) == lines[1:]
    assert console.error_lines(["Traceback", "ValueError: bad", "  the second line"]) == [
        "ValueError: bad",
        "  the second line",
    ]


def test_the_summary_of_a_log_cut_inside_a_character(tmp_path):
    # The end of a log that grep took for binary ("binary file matches"): a cut UTF-8 character, a
    # progress bar's carriage returns.
    log = tmp_path / "pretrain_smoke_VTAO.log"
    log.write_bytes("\u2588".encode()[1:] + b" 3/8\rVTAO epoch 8: train 5.6576, valid 6.4581\r\n\n")
    run = subprocess.run([sys.executable, "-m", "vtao_lib.jobs.console", "ok", str(log)], capture_output=True)
    assert run.stdout == b"[pretrain_smoke_VTAO] VTAO epoch 8: train 5.6576, valid 6.4581\n"
