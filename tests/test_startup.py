"""Start-up: building the command's parser, ``list`` and ``--help`` import no heavy module.

Every command builds the whole parser, and the tests that start the command pay for it;
what a command needs beyond that (SciPy's statistics, Optuna, pandas, plots, Gymnasium) it
imports when it runs.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("scipy", "pandas", "matplotlib", "optuna", "gymnasium", "mujoco", "rerun")

CHECK = """
import contextlib, io, json, sys
from wmr_mj.cli.main import main
with contextlib.redirect_stdout(io.StringIO()) as out:
    code = main({argv!r})
print(json.dumps([code, len(out.getvalue()), sorted({{m.split(".")[0] for m in sys.modules}})]))
"""


@pytest.mark.parametrize(
    ("argv", "heavy"),
    [
        (["list"], HEAVY),  # numpy: the controllers' modules register them
        (["--help"], (*HEAVY, "numpy")),
        (["tune", "--help"], (*HEAVY, "numpy")),
    ],
)
def test_list_and_help_import_no_heavy_module(argv, heavy):
    proc = subprocess.run(
        [sys.executable, "-c", CHECK.format(argv=argv)], capture_output=True, text=True, check=True
    )
    code, printed, loaded = json.loads(proc.stdout.splitlines()[-1])
    assert code == 0 and printed > 100, (code, proc.stdout, proc.stderr)
    assert [m for m in heavy if m in loaded] == [], loaded
