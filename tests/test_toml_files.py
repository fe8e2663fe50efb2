"""Every TOML file a flag or a Python entry point reads is refused in one line if it is not text.

A binary file, text that is not UTF-8 and text that is not TOML each end in exit 2 (or an
``InputError``) naming the file, whichever flag or function was given it; one module reads
them all.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import wmr_mj
from wmr_mj.cli import main
from wmr_mj.cli.overrides import params_overlay
from wmr_mj.errors import InputError
from wmr_mj.experiments.grid import validate
from wmr_mj.experiments.suites import load_suite

BAD = {
    "binary": (bytes(range(256)), "cannot read: expected UTF-8 text"),
    "png": (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "cannot read: expected UTF-8 text"),
    "latin-1": ("[terrain]\nmu = 0.3 # café\n".encode("latin-1"), "expected UTF-8 text"),
    "not-toml": (b"this is not = = toml\n", "not valid TOML"),
}

# (argv with {f} for the bad file, how the error names it)
COMMANDS = {
    "run scenario": (["run", "{f}", "--no-rrd"], "{f}"),
    "run --params": (["run", "dry_circle", "--no-rrd", "--params", "{f}"], "--params {f}"),
    "compare --params": (["compare", "dry_circle", "--params", "{f}"], "--params {f}"),
    "compare --suites-file": (["compare", "--suite", "ci", "--suites-file", "{f}"], "{f}"),
    "sweep scenario": (["sweep", "{f}", "--grid", "terrain.mu=0.1,0.2"], "{f}"),
    "sweep --params": (
        ["sweep", "dry_circle", "--grid", "terrain.patches[0].mu=0.1", "--params", "{f}"],
        "--params {f}",
    ),
    "tune --params": (
        ["tune", "dry_circle", "--controller", "kanayama_pi", "--params", "{f}"],
        "--params {f}",
    ),
    "view --params": (["view", "dry_circle", "--params", "{f}"], "--params {f}"),
}


@pytest.fixture(
    params=[
        "binary",
        *(pytest.param(k, marks=pytest.mark.slow) for k in sorted(BAD) if k != "binary"),
    ]
)
def bad_file(request, tmp_path):
    data, why = BAD[request.param]
    f = tmp_path / "bad.toml"
    f.write_bytes(data)
    return f, why


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_flag_refuses_a_file_that_is_not_toml_text(command, bad_file, capsys, monkeypatch):
    monkeypatch.chdir(bad_file[0].parent)
    f, why = bad_file
    argv, name = COMMANDS[command]
    assert main([a.format(f=f) for a in argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"wmr-mj: error: {name.format(f=f)}: "), err
    assert why in err and "Traceback" not in err and "internal error" not in err, err


def test_every_entry_point_refuses_a_file_that_is_not_toml_text(bad_file):
    f, why = bad_file
    calls = {
        "load_scenario": lambda: wmr_mj.load_scenario(f),
        "load_scenario str": lambda: wmr_mj.load_scenario(str(f)),
        "load_suite": lambda: load_suite("ci", f),
        "params_overlay": lambda: params_overlay(str(f)),
        "grid validate": lambda: validate(str(f), {}, [{"terrain.patches[0].mu": 0.1}]),
    }
    for name, call in calls.items():
        with pytest.raises(InputError) as info:
            call()
        message = str(info.value)
        assert "\n" not in message and str(f) in message and why in message, (name, message)


def test_one_module_reads_toml_files():
    """Outside ``config/tomlfile.py``, a module that parses TOML (values) opens no file."""
    root = Path(wmr_mj.__file__).parent
    readers = {"open", "read_text", "read_bytes", "load"}
    offenders = []
    for path in sorted(root.rglob("*.py")):
        if path.relative_to(root) == Path("config/tomlfile.py"):
            continue
        source = path.read_text(encoding="utf-8")
        if "tomllib" not in source:
            continue
        tree = ast.parse(source)
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                fn = node.func
                name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
                if name in readers:
                    offenders.append(f"{path.relative_to(root)}:{node.lineno} {name}()")
    assert not offenders, offenders
