"""Safe outputs: every output path, defaults included, checked before anything runs.

Each refused case: exit 2, one line naming the argument, nothing written, older files
untouched, no temporary file left.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from wmr_mj.cli import main

SHORT = ["--set", "duration=0.1", "--set", "eval_window=[0.0, 0.1]"]


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture
def work(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my.toml").write_text('name = "mine"\nduration = 0.1\n')
    (tmp_path / "old.json").write_text("older")
    (tmp_path / "afile").write_text("a file")
    (tmp_path / "adir").mkdir()
    return tmp_path


# (argv, fragment of the one-line message)
REFUSED = [
    (["run", "my.toml", "--no-rrd", "--metrics", "my.toml"], "--metrics my.toml: is the input"),
    (["run", "my.toml", "--no-rrd", "--metrics", "./sub/../my.toml"], "is the input file"),
    (["run", "my.toml", "--rrd", "old.json", "--metrics", "old.json"], "is also the file of --rrd"),
    (["run", "my.toml", "--rrd", "x.rrd", "--metrics", "./x.rrd"], "is also the file of --rrd"),
    (["run", "my.toml", "--rrd", "adir"], "--rrd adir: is a folder; expected a file path"),
    (["run", "my.toml", "--rrd", "new/"], "--rrd new/: ends with a separator"),
    (["run", "my.toml", "--metrics", "adir/"], "--metrics adir/: ends with a separator"),
    (["run", "my.toml", "--rrd", "afile/x.rrd"], "cannot write there (" ),
    (["run", "my.toml", "--out", "afile"], "--out afile: is a file; expected a folder"),
    (["run", "my.toml", "--rrd", "/dev/null"], "--rrd /dev/null: is not a regular file"),
    (["run", "my.toml", "--rrd", ""], "--rrd: empty path"),
    (["run", "my.toml", "--rrd", "x" * 256], "a name of 256 bytes; expected at most 255"),
    (["run", "my.toml", "--rrd", "d" * 256 + "/x.rrd"], "a name of 256 bytes; expected at"),
    (["paper", "--out", "afile"], "--out afile: is a file; expected a folder"),
    (["compare", "my.toml", "--controllers", "paper", "--report", "r", "--json", "r"],
     "--json r: is also the file of --report"),
    (["compare", "my.toml", "--controllers", "paper", "--json", "my.toml"], "is the input file"),
    (["compare", "my.toml", "--controllers", "paper", "--json", "adir"], "is a folder"),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "fragment"), REFUSED, ids=[" ".join(a) for a, _ in REFUSED])
def test_refused_output_exit_2_nothing_written(argv, fragment, work, capsys):
    before = _files(work)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert _files(work) == before
    assert not (work / "out").exists() and not (work / "new").exists()


def test_default_outputs_are_checked_before_the_run(work, capsys):
    # The default metrics file out/mine_paper.metrics.json is a folder: refused up front.
    (work / "out" / "mine_paper.metrics.json").mkdir(parents=True)
    assert main(["run", "my.toml", "--no-rrd"]) == 2
    err = capsys.readouterr().err
    assert "--metrics (default under --out) out/mine_paper.metrics.json: is a folder" in err


def test_a_name_of_255_bytes_is_written(work):
    # The temporary name is short whatever the target's, so every legal name can be written.
    name = "m" * 250 + ".json"
    assert main(["run", "my.toml", "--no-rrd", "--metrics", name]) == 0
    assert (work / name).is_file()
    assert sorted(p.name for p in work.iterdir() if p.name.startswith(".")) == []


def test_a_symlinked_output_is_written_through(work):
    # docs/cli.md: a symbolic link is written through; the file it points to is replaced,
    # the link stays a link.
    (work / "real").mkdir()
    target = work / "real" / "m.json"
    target.write_text("older")
    os.symlink(target, work / "link.json")
    assert main(["run", "my.toml", "--no-rrd", "--metrics", "link.json"]) == 0
    assert (work / "link.json").is_symlink()
    assert '"scenario": "mine"' in target.read_text()
    assert sorted(os.listdir(work / "real")) == ["m.json"]


def test_a_symlink_to_the_input_is_refused(work, capsys):
    os.symlink(work / "my.toml", work / "link.json")
    assert main(["run", "my.toml", "--no-rrd", "--metrics", "link.json"]) == 2
    assert "--metrics link.json: is the input file" in capsys.readouterr().err
    assert (work / "my.toml").read_text().startswith('name = "mine"')


def test_a_hard_link_to_the_input_is_refused(work, capsys):
    os.link(work / "my.toml", work / "hard.toml")
    assert main(["run", "my.toml", "--no-rrd", "--metrics", "hard.toml"]) == 2
    assert "is the input file" in capsys.readouterr().err


def test_a_bundled_scenario_file_is_an_input(work, capsys):
    from wmr_mj.scenario import bundled_dir

    bundled = bundled_dir() / "dry_circle.toml"
    before = bundled.read_bytes()
    assert main(["run", "dry_circle", "--no-rrd", "--metrics", str(bundled)]) == 2
    assert "is the input file" in capsys.readouterr().err
    assert bundled.read_bytes() == before


def test_compare_per_scenario_recordings_are_checked(work, capsys):
    # With several scenarios, --rrd R.rrd writes R_NAME.rrd for each; those paths count.
    (work / "other.toml").write_text('name = "other"\nduration = 0.1\n')
    (work / "r_mine.rrd").mkdir()
    argv = ["compare", "my.toml", "other.toml", "--controllers", "paper", "--rrd", "r.rrd"]
    assert main(argv) == 2
    assert "--rrd r_mine.rrd: is a folder" in capsys.readouterr().err


def test_the_suites_file_is_an_input(work, capsys):
    suites = work / "suites.toml"
    suites.write_text('[s]\nscenarios = ["my.toml"]\ncontrollers = ["paper"]\n')
    before = suites.read_bytes()
    argv = ["compare", "--suite", "s", "--suites-file", "suites.toml", "--json", "suites.toml"]
    assert main(argv) == 2
    assert "--json suites.toml: is the input file" in capsys.readouterr().err
    assert suites.read_bytes() == before


def test_paper_checks_the_files_it_writes(work, capsys):
    (work / "p" / "paper_repro.json").mkdir(parents=True)
    assert main(["paper", "--out", "p"]) == 2
    assert "--out p/paper_repro.json: is a folder" in capsys.readouterr().err


def test_a_full_disk_is_one_line_exit_2_and_leaves_no_temporary(work, monkeypatch, capsys):
    import errno

    def full(src, dst):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "replace", full)
    (work / "m.json").write_text("older")
    assert main(["run", "my.toml", "--no-rrd", "--metrics", "m.json"]) == 2
    err = capsys.readouterr().err
    assert err == "wmr-mj: error: m.json: cannot write (No space left on device)\n"
    assert (work / "m.json").read_text() == "older"
    assert not [p for p in work.iterdir() if p.name.startswith(".wmr-")]
