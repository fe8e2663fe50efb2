"""Gymnasium stays optional: the package and the policy controller work without it."""

from __future__ import annotations

import subprocess
import sys

import pytest

BLOCK = """
import sys

import pytest
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("gymnasium", "onnxruntime"):
            raise ImportError(f"No module named {name!r} (blocked)")
sys.meta_path.insert(0, Block())
"""


def _python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", BLOCK + code], capture_output=True, text=True)


@pytest.mark.slow
def test_wmr_mj_without_gymnasium() -> None:
    done = _python(
        "import wmr_mj, wmr_mj.control\n"
        "s = wmr_mj.load_scenario('paper_ideal', {'duration': 0.02, 'eval_window': [0, 0.02]})\n"
        "assert 'policy' in wmr_mj.controllers()\n"
        "wmr_mj.simulate(s, controller='policy')\n"
        "assert 'gymnasium' not in sys.modules\n"
        "try:\n"
        "    import wmr_mj.envs\n"
        "except ImportError as e:\n"
        "    print(e)\n"
    )
    assert done.returncode == 0, done.stderr
    assert "pip install 'wmr_mj[rl]'" in done.stdout
