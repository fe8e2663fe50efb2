"""Exit codes that mean one thing: 0, 1 diverged/gate, 2 bad input, 3 bug, 130 SIGINT, 143 SIGTERM.

The signal tests run the real ``wmr-mj`` command in a subprocess and signal it at several
moments, from start-up (imports of numpy and MuJoCo) to the middle of the run.
"""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time

import pytest

from wmr_mj.atomic import atomic_path
from wmr_mj.cli import main
from wmr_mj.cli.guard import EXIT_BUG, run_guarded


def _sigint_as_at_a_terminal() -> None:
    """In a child: SIGINT's default action, as a terminal's foreground job has it.

    A shell's background job (``cmd &``, as CI scripts may start the tests) inherits SIGINT
    ignored, and the command rightly keeps it ignored (see the test of that below).
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.fixture
def sigint_handled():
    """In this process: Python's own SIGINT handler for the test, whatever was inherited."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def _boom(args):
    raise RuntimeError("deliberate failure\nsecond line")


def test_internal_error_is_exit_3_one_line_with_the_traceback_in_a_file(
    monkeypatch, tmp_path, capsys
):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.delenv("WMR_MJ_TRACEBACK", raising=False)
    monkeypatch.setattr("wmr_mj.cli.listing.cmd_list", _boom)
    assert main(["list"]) == EXIT_BUG == 3
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert "internal error (a bug" in err and "RuntimeError: deliberate failure" in err
    (saved,) = tmp_path.glob("wmr-mj-traceback-*.txt")
    assert str(saved) in err and "WMR_MJ_TRACEBACK=1" in err
    text = saved.read_text()
    assert "Traceback" in text and "_boom" in text


def test_internal_error_traceback_on_stderr_on_request(monkeypatch, capsys):
    monkeypatch.setenv("WMR_MJ_TRACEBACK", "1")
    monkeypatch.setattr("wmr_mj.cli.listing.cmd_list", _boom)
    assert main(["list"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "_boom" in err
    assert err.strip().splitlines()[-1].startswith("wmr-mj: internal error (a bug")


def test_a_late_parameter_error_is_bad_input_not_a_bug(capsys):
    from wmr_mj.errors import ParamError

    def late():
        raise ParamError("contact_timeconst", "a number >= 2 physics steps", 0.001)

    assert run_guarded(late) == 2
    assert "contact_timeconst: expected" in capsys.readouterr().err


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_a_write_removes_the_temporary_file(
    sig, code, tmp_path, capsys, sigint_handled
):
    target = tmp_path / "out.json"
    target.write_text("older")

    def body():
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            os.kill(os.getpid(), sig)
            time.sleep(5)  # the handler raises before this ends
        return 0

    assert run_guarded(body) == code
    assert os.listdir(tmp_path) == ["out.json"]
    assert target.read_text() == "older"
    err = capsys.readouterr().err
    assert err.strip() == ("wmr-mj: terminated" if code == 143 else "wmr-mj: interrupted")


def test_handlers_restored_after_main():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    main(["list"])
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_importing_the_command_loads_no_heavy_module():
    # A Ctrl-C during start-up must land inside the command's handler: the package's
    # import, before main() runs, must not load numpy, MuJoCo or Rerun.
    code = (
        "import sys, wmr_mj, wmr_mj.cli; "
        "print([m for m in ('numpy', 'mujoco', 'rerun') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def _handles(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler of its own for ``sig`` (Linux /proc)."""
    with open(f"/proc/{pid}/status") as f:
        caught = next(line for line in f if line.startswith("SigCgt:")).split()[1]
    return bool(int(caught, 16) >> (sig - 1) & 1)


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize(
    "delay",
    [0.0, pytest.param(1.5, marks=pytest.mark.slow), pytest.param(4.0, marks=pytest.mark.slow)],
)
def test_signal_at_any_moment_of_the_real_command(sig, code, delay, tmp_path, wmr_mj_exe):
    # The delay counts from the moment the script's own handler is in place (the few
    # milliseconds before, the interpreter's own start-up, no program can cover): 0 lands
    # in the imports of numpy and MuJoCo, the later ones in the set-up or the run.
    proc = subprocess.Popen(
        [wmr_mj_exe, "run", "dry_circle", "--set", "duration=200", "--out", str(tmp_path / "o")],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "MUJOCO_GL": "egl"},
        preexec_fn=_sigint_as_at_a_terminal,
    )
    deadline = time.monotonic() + 60
    while not _handles(proc.pid, signal.SIGTERM) and time.monotonic() < deadline:
        time.sleep(0.001)
    time.sleep(delay)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, (proc.returncode, err)
    assert "Traceback" not in err, err
    assert err.strip().splitlines()[-1] in ("wmr-mj: interrupted", "wmr-mj: terminated"), err
    left = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert left == [], left


def test_stdout_on_a_full_disk_is_one_line_exit_2(wmr_mj_exe):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([wmr_mj_exe, "list"], stdout=full, stderr=subprocess.PIPE, text=True)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == "wmr-mj: error: cannot write to stdout (No space left on device)"


def test_stdout_closed_early_is_silent(wmr_mj_exe):
    proc = subprocess.Popen([wmr_mj_exe, "list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None
    proc.stdout.close()  # the reader has gone before the first line
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and err == b"", err


def test_stdout_errors_do_not_stop_the_command(tmp_path, monkeypatch, capsys):
    class Broken:
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            raise BrokenPipeError(32, "Broken pipe")

        def isatty(self):
            return False

    monkeypatch.setattr(sys, "stdout", Broken())
    metrics = tmp_path / "m.json"
    short = ["--set", "duration=0.2", "--set", "eval_window=[0.0, 0.2]"]
    argv = ["run", "dry_circle", *short, "--no-rrd", "--metrics", str(metrics)]
    assert main(argv) == 0
    assert metrics.is_file()


def test_compare_without_a_suite_exits_1_when_a_run_diverges(tmp_path):
    argv = [
        "compare",
        "dry_circle",
        "--controllers",
        "open_loop",
        "--workers",
        "1",
        "--set",
        "duration=1.0",
        "--set",
        "eval_window=[0.0, 1.0]",
        "--set",
        "divergence_error=0.01",
        "--set",
        "controller.open_loop.torque_L=1.0",
        "--json",
        str(tmp_path / "c.json"),
    ]
    assert main(argv) == 1
    assert (tmp_path / "c.json").is_file()


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_bar_on_a_terminal(monkeypatch):
    from wmr_mj.cli import progress as bar

    monkeypatch.setattr(bar, "TTY_DELAY", 0.0)
    monkeypatch.setattr(bar, "TTY_REFRESH", 0.0)
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with bar.progress("dry_circle/paper") as report:
        for k in range(11):
            report(k / 10)
    assert "dry_circle/paper: 100%|" in term.getvalue()


def test_a_short_run_logs_nothing_on_stderr_off_a_terminal(tmp_path, capsys):
    argv = ["run", "dry_circle", "--set", "duration=0.2", "--set", "eval_window=[0.0, 0.2]"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    assert captured.out.startswith("dry_circle / paper\n")


@pytest.mark.parametrize(("signal_exc", "code"), [("interrupt", 130), ("term", 143)])
def test_a_signal_inside_a_c_extension_import_is_still_the_signal(signal_exc, code, capsys):
    # pybind11 turns an exception in a module's initialisation into ImportError, from it.
    from wmr_mj.cli.guard import Terminated

    def body():
        try:
            raise KeyboardInterrupt if signal_exc == "interrupt" else Terminated
        except BaseException as exc:
            raise ImportError("initialization failed") from exc

    assert run_guarded(body) == code
    assert "internal error" not in capsys.readouterr().err


@pytest.mark.slow
def test_an_ignored_sigint_stays_ignored(tmp_path, wmr_mj_exe):
    # A script's background job inherits SIGINT ignored; the command must not re-enable it.
    code = (
        "import signal, subprocess, sys\n"
        "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
        f"p = subprocess.Popen([{wmr_mj_exe!r}, 'run', 'dry_circle', '--set', 'duration=1',"
        " '--set', 'eval_window=[0.0, 1.0]', '--no-rrd', '--metrics', 'm.json'])\n"
        "import time; time.sleep(1.0); p.send_signal(signal.SIGINT); sys.exit(p.wait())\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, timeout=120)
    assert proc.returncode == 0
    assert (tmp_path / "m.json").is_file()


def _children(pid: int) -> list[int]:
    """Process ``pid``'s child processes (Linux /proc)."""
    with open(f"/proc/{pid}/task/{pid}/children") as f:
        return [int(c) for c in f.read().split()]


def _long_compare(tmp_path, wmr_mj_exe, members: str, chunk: str, **popen):
    """A 600 s compare on 2 workers, and its worker pids once both run inside their chunks."""
    proc = subprocess.Popen(
        [wmr_mj_exe, "compare", "dry_circle", "--controllers", "paper,uncompensated", "--members",
         members, "--workers", "2", "--chunk", chunk, "--set", "duration=600",
         "--json", str(tmp_path / "c.json")],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "MUJOCO_GL": "egl"},
        **popen,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    workers: list[int] = []
    while len(workers) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
        workers = _children(proc.pid)
    return proc, workers


def _kill_all(proc, workers: list[int]) -> None:
    """SIGKILL whatever is left: a failure must not leave minutes of work running."""
    for pid in [*workers, proc.pid]:
        if os.path.exists(f"/proc/{pid}"):
            os.kill(pid, signal.SIGKILL)
    proc.wait()


@pytest.mark.slow
def test_sigterm_to_the_parent_alone_stops_its_workers(tmp_path, wmr_mj_exe):
    # `kill PID` (or a scheduler's timeout) reaches the command, not its worker processes:
    # they must not run their chunks to the end (here minutes) before the command exits.
    # Two chunks for two workers (a controller's two members each): else they share one.
    proc, workers = _long_compare(tmp_path, wmr_mj_exe, members="2", chunk="2")
    try:
        assert len(workers) >= 2, "the workers never started"
        time.sleep(3.0)  # inside their chunks
        start = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        took = time.monotonic() - start
        survivors = [w for w in workers if os.path.exists(f"/proc/{w}")]
    finally:
        _kill_all(proc, workers)
    assert proc.returncode == 143, (proc.returncode, err)
    assert took < 15.0, "the command waited for its workers' chunks"
    assert err.strip().splitlines()[-1] == "wmr-mj: terminated", err
    assert survivors == [], "a worker outlived the command"
    assert not (tmp_path / "c.json").exists()


@pytest.fixture(scope="module")
def compiled_env(tmp_path_factory, wmr_mj_exe):
    """The environment of an installed command: byte code cached (pip compiles it)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(MUJOCO_GL="egl", PYTHONPYCACHEPREFIX=str(tmp_path_factory.mktemp("pycache")))
    subprocess.run([wmr_mj_exe, "list"], env=env, capture_output=True, check=True, timeout=120)
    return env


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.05, 0.075, 0.1])
def test_sigint_in_the_first_tenth_of_a_second_is_exit_130_without_a_traceback(
    delay, compiled_env, tmp_path, wmr_mj_exe
):
    # The moments count from the end of the interpreter's own start-up (its `site` import,
    # which Python reports under PYTHONPROFILEIMPORTTIME): before it no line of the program
    # has run. The command is behind its own handler a few milliseconds later (the package,
    # cli and cli.main, see the next test), no longer after importing every command (over
    # 0.12 s, which these moments fell into).
    proc = subprocess.Popen(
        [wmr_mj_exe, "run", "dry_circle", "--set", "duration=200", "--no-rrd"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**compiled_env, "PYTHONPROFILEIMPORTTIME": "1"},
        preexec_fn=_sigint_as_at_a_terminal,
    )
    assert proc.stderr is not None
    head = []
    for line in proc.stderr:
        head.append(line)
        if line.rstrip().endswith("| site"):
            break
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    err = "".join(line for line in head + rest.splitlines(True) if "import time:" not in line)
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1] == "wmr-mj: interrupted", err


def test_the_command_imports_none_of_its_commands_before_its_signal_handler():
    # What the console script runs before cli.entry sets its handler: the package, cli and
    # cli.main, which must stay small (each command's module is imported inside main()), and
    # no typing, enum (signal's) or numpy.
    code = (
        "import sys; before = set(sys.modules); import wmr_mj.cli.entry; "
        "print(' '.join(sorted(set(sys.modules) - before)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    ours = [m for m in out.stdout.split() if m.startswith("wmr_mj")]
    assert ours == ["wmr_mj", "wmr_mj.cli", "wmr_mj.cli.entry", "wmr_mj.cli.main", "wmr_mj.errors"]
    assert not {"typing", "enum", "signal", "numpy"} & set(out.stdout.split()), out.stdout


@pytest.mark.slow
def test_sigterm_to_the_whole_group_ends_quietly(tmp_path, wmr_mj_exe):
    # A batch scheduler's timeout signals every process of the job: the workers must die
    # without a traceback each, and the command say its one line.
    proc, workers = _long_compare(
        tmp_path, wmr_mj_exe, members="4", chunk="1", start_new_session=True
    )
    try:
        assert len(workers) >= 2, "the workers never started"
        time.sleep(3.0)  # inside their chunks, more queued
        os.killpg(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        survivors = [w for w in workers if os.path.exists(f"/proc/{w}")]
    finally:
        _kill_all(proc, workers)
    assert proc.returncode == 143, (proc.returncode, err)
    assert err.strip().splitlines() == ["wmr-mj: terminated"], err
    assert survivors == []
