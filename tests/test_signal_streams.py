"""A signal while a Rerun recording is made or unmade ends the command in one line.

A recording is written as ``write_recording`` writes one, under the command's guard in a
subprocess, and the signal is sent from inside Rerun's stream at its most fragile moments:
while the stream is made (its native handle not yet there) and while it is unmade (its
``__del__`` flushing).
"""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

SCRIPT = """
import os, signal, sys, time, uuid
import rerun as rr
import rerun_bindings
from wmr_mj.atomic import atomic_path
from wmr_mj.cli.guard import run_guarded

sig, where, path = int(sys.argv[1]), sys.argv[2], sys.argv[3]

def kill():
    os.kill(os.getpid(), sig)

if where == "made":  # the first call of Rerun's __init__
    uuid4 = uuid.uuid4
    uuid.uuid4 = lambda: (kill(), uuid4())[1]
else:  # __del__'s flush, the one that does not wait
    flush = rerun_bindings.flush
    def flushing(*args, timeout_sec=None, **kwargs):
        if timeout_sec == 0.0:
            kill()
        return flush(*args, timeout_sec=timeout_sec, **kwargs)
    rerun_bindings.flush = flushing

def body():  # as write_recording writes a file
    with atomic_path(path) as tmp, rr.RecordingStream("wmr_mj") as rec:
        rec.save(tmp, default_blueprint=rr.blueprint.Blueprint(rr.blueprint.Spatial2DView()))
        rec.log("points", rr.Points2D([[0.0, 0.0], [1.0, 1.0]]))
    time.sleep(5)  # the signal, if not lost, ends it
    sys.stderr.write("the command went on\\n")
    return 0

sys.exit(run_guarded(body))
"""


@pytest.mark.parametrize("where", ["made", "unmade"])
@pytest.mark.parametrize(
    ("sig", "code"),
    [(signal.SIGTERM, 143), pytest.param(signal.SIGINT, 130, marks=pytest.mark.slow)],
)
def test_a_signal_in_a_recording_stream_is_one_line(sig, code, where, tmp_path):
    rrd = tmp_path / "run.rrd"
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(int(sig)), where, str(rrd)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    word = "terminated" if code == 143 else "interrupted"
    assert (proc.returncode, proc.stderr) == (code, f"wmr-mj: {word}\n")
    left = sorted(p.name for p in tmp_path.iterdir())
    # No temporary file: the recording is whole (renamed before the signal) or not there.
    assert left in ([], ["run.rrd"]), left
