"""ROS 2 bags: ``wmr-mj run --bag`` read back by rosbags and by mcap's reader, topic by topic."""

from __future__ import annotations

import errno
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from wmr_mj.cli import main
from wmr_mj.sim import CHANNELS, simulate

rosbags = pytest.importorskip("rosbags")
from rosbags.highlevel import AnyReader  # noqa: E402

from wmr_mj.sim.ros_messages import (  # noqa: E402
    TOPICS,
    WHEELS,
    measured_pose,
    wheel_odometry,
)

FRAME, CHILD, TRUE_CHILD = "odom", "base_link", "ground_truth/base_link"  # as docs/ros.md says

QUICK = ["--set", "duration=0.1", "--set", "eval_window=[0.0, 0.1]"]
PERIODS = 50  # 0.1 s at 2 ms


@pytest.fixture(scope="module")
def run(short):
    # noisy_circle under paper: noisy pose readings (so /odom is not the truth), slip
    # estimates, observer and adaptive internals all non-NaN.
    return simulate(short("noisy_circle", 0.1), "paper")


@pytest.fixture(scope="module")
def bag(run, tmp_path_factory):
    path = tmp_path_factory.mktemp("bag") / "noisy.mcap"
    argv = ["run", "noisy_circle", "--controller", "paper", *QUICK, "--no-rrd"]
    assert main([*argv, "--out", str(path.parent), "--bag", str(path)]) == 0
    return path


def _rosbags_messages(path: Path) -> dict[str, list[tuple[int, object]]]:
    """Topic -> ``(log time ns, message)``, decoded with the types the bag itself ships."""
    out: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([path]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == TOPICS
        for conn, ns, raw in reader.messages():
            out.setdefault(conn.topic, []).append((ns, reader.deserialize(raw, conn.msgtype)))
    return out


def _mcap_messages(path: Path) -> dict[str, list[tuple[int, object]]]:
    """The same with mcap's reader and mcap-ros2-support's decoder: another library."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[tuple[int, object]]] = {}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            assert schema.name == TOPICS[channel.topic] and schema.encoding == "ros2msg"
            out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


def _yaw(q: object) -> float:
    assert q.x == 0.0 and q.y == 0.0  # type: ignore[attr-defined]
    return 2.0 * math.atan2(q.z, q.w)  # type: ignore[attr-defined]


def _channels(topics: dict[str, list[tuple[int, object]]]) -> dict[str, np.ndarray]:
    """Every trace channel as the bag's messages give it back (headings wrapped)."""
    col: dict[str, list[float]] = {c: [] for c in CHANNELS}

    def put(**values: float) -> None:
        for name, value in values.items():
            col[name].append(float(value))

    for _, m in topics["/ground_truth/odom"]:
        p, tw = m.pose.pose, m.twist.twist
        stamp = m.header.stamp
        put(t=stamp.sec + stamp.nanosec * 1e-9, x=p.position.x, y=p.position.y)
        put(theta=_yaw(p.orientation), v=tw.linear.x, skid_u=tw.linear.y, omega=tw.angular.z)
    for _, m in topics["/reference/pose"]:
        put(x_r=m.pose.position.x, y_r=m.pose.position.y, theta_r=_yaw(m.pose.orientation))
    for _, m in topics["/reference/twist"]:
        put(v_r=m.twist.linear.x, omega_r=m.twist.angular.z)
    for _, m in topics["/ground_truth/tracking_error"]:
        put(e_x=m.x, e_y=m.y, e_theta=m.theta)
    for _, m in topics["/joint_states"]:
        assert list(m.name) == list(WHEELS)
        put(tau_L=m.effort[0], tau_R=m.effort[1], psi_L=m.velocity[0], psi_R=m.velocity[1])
    fields = {
        "slip": "slip", "mu": "friction", "normal": "normal_force", "contact": "contact",
        "Fx": "longitudinal_force", "Fy": "lateral_force", "slip_angle": "slip_angle",
    }  # fmt: skip
    for _, m in topics["/ground_truth/wheels"]:
        assert list(m.name) == list(WHEELS)
        for channel, attr in fields.items():
            put(**{f"{channel}_L": getattr(m, attr)[0], f"{channel}_R": getattr(m, attr)[1]})
    internals = {
        "v_c": "v_c", "omega_c": "omega_c", "slip_L_hat": "slip_left_estimate",
        "slip_R_hat": "slip_right_estimate", "d_hat_v": "disturbance_v",
        "d_hat_omega": "disturbance_omega", "m_hat": "mass_estimate", "I_hat": "inertia_estimate",
    }  # fmt: skip
    for _, m in topics["/controller/state"]:
        put(**{c: getattr(m, attr) for c, attr in internals.items()})
    return {c: np.array(v) for c, v in col.items()}


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * a))


def _assert_trace(got: dict[str, np.ndarray], trace: dict[str, np.ndarray]) -> None:
    for name in CHANNELS:
        assert got[name].shape == (PERIODS,), name
        if name in ("theta", "theta_r"):  # through a quaternion: rounding, and no winding
            assert np.abs(_wrap(got[name] - trace[name])).max() < 1e-14, name
        elif name == "t":
            assert np.abs(got[name] - trace[name]).max() < 1e-12
        else:  # float64 on the wire: the same numbers, bit for bit
            assert np.array_equal(got[name], trace[name], equal_nan=True), name


@pytest.mark.parametrize("reader", [_rosbags_messages, _mcap_messages], ids=["rosbags", "mcap"])
def test_the_bag_gives_back_every_channel_of_the_trace(bag, run, reader):
    topics = reader(bag)
    assert sorted(topics) == sorted(TOPICS)
    assert not np.isnan(run.trace["d_hat_v"]).any()  # the internals are real numbers here
    _assert_trace(_channels(topics), run.trace)


def test_topics_frames_and_times_are_as_documented(bag, run):
    topics = _rosbags_messages(bag)
    stamps = [round(t * 1e9) for t in run.trace["t"].tolist()]
    assert stamps[0] == 0
    for topic, msgs in topics.items():
        if topic == "/reference/path":
            continue
        assert [ns for ns, _ in msgs] == stamps, topic  # log time: simulation time from 0
        for ns, m in msgs:
            if hasattr(m, "header"):
                assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == ns, topic
    for topic in ("/odom", "/wheel_odom", "/ground_truth/odom"):
        assert {(m.header.frame_id, m.child_frame_id) for _, m in topics[topic]} == {(FRAME, CHILD)}
    for _, m in topics["/tf"]:
        frames = [(tf.header.frame_id, tf.child_frame_id) for tf in m.transforms]
        assert frames == [(FRAME, CHILD), (FRAME, TRUE_CHILD)]
    with AnyReader([bag]) as reader:  # written once, latched for ros2 bag play
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert [q.durability.name for q in qos["/reference/path"]] == ["TRANSIENT_LOCAL"]
    assert qos["/odom"] == []
    ((ns, path),) = topics["/reference/path"]
    assert ns == 0 and path.header.frame_id == FRAME and len(path.poses) == PERIODS
    assert [p.pose.position.x for p in path.poses] == run.trace["x_r"].tolist()
    # /odom and the measured transform: what the controller read; /wheel_odom the encoders'
    seen, odo = measured_pose(run), wheel_odometry(run)
    assert np.abs(seen["y"] - run.trace["y"]).max() > 1e-3  # noisy: not the truth
    assert [m.pose.pose.position.x for _, m in topics["/odom"]] == seen["x"].tolist()
    assert [m.twist.twist.linear.y for _, m in topics["/odom"]] == seen["skid"].tolist()
    assert [m.twist.twist.angular.z for _, m in topics["/odom"]] == seen["yaw_rate"].tolist()
    assert [m.transforms[0].transform.translation.y for _, m in topics["/tf"]] == seen["y"].tolist()
    true_y = [m.transforms[1].transform.translation.y for _, m in topics["/tf"]]
    assert true_y == run.trace["y"].tolist()
    assert [m.pose.pose.position.x for _, m in topics["/wheel_odom"]] == odo["x"].tolist()
    assert [m.twist.twist.angular.z for _, m in topics["/wheel_odom"]] == odo["omega"].tolist()
    assert [m.position[1] for _, m in topics["/joint_states"]] == odo["phi_R"].tolist()


SEEN = [("noisy_circle", 0), ("noisy_circle", 2), ("wet_patch", 1)]


@pytest.mark.parametrize(("name", "member"), SEEN)
def test_odom_is_what_the_controller_read(short, name, member):
    from wmr_mj.experiments.ensemble import member as draw
    from wmr_mj.sim.closed_loop import ClosedLoop

    scenario = draw(short(name, 0.3), member)
    loop, read = ClosedLoop([scenario], ["paper"]), []
    while loop.k < loop.periods:  # ClosedLoop.period, keeping each period's measurement
        meas, ref = loop.read()
        read.append(meas)
        tau_L, tau_R, internals = loop.control(meas, ref)
        if not loop.step(tau_L, tau_R, meas, ref, internals):
            break
    (trace,), _ = loop.results()
    run = simulate(scenario, "paper")
    assert all(np.array_equal(run.trace[c], trace[c], equal_nan=True) for c in CHANNELS)
    seen = measured_pose(run)
    for key in ("x", "y", "theta", "yaw_rate"):  # the readings themselves, bit for bit
        assert seen[key].tolist() == [getattr(m, key) for m in read], key
    th = seen["theta"]
    xdot = np.array([m.xdot for m in read])
    ydot = np.array([m.ydot for m in read])
    v, skid = xdot * np.cos(th) + ydot * np.sin(th), -xdot * np.sin(th) + ydot * np.cos(th)
    assert np.abs(seen["v"] - v).max() < 1e-12 and np.abs(seen["skid"] - skid).max() < 1e-12
    noisy = not scenario.sensors.ideal
    assert noisy == (name == "noisy_circle")
    assert (np.abs(seen["x"] - run.trace["x"]).max() > 1e-4) == noisy  # the noise is there


def test_wheel_odometry_integrates_the_encoder_rates(short):
    dry = simulate(short("dry_circle", 2.0), "uncompensated")
    spin = simulate(short("split_mu", 2.0), "uncompensated")  # the iced wheel spins
    dt = dry.scenario.plant.control_dt
    odo = wheel_odometry(dry)
    assert odo["phi_L"][0] == 0.0
    assert np.allclose(np.diff(odo["phi_L"]) / dt, dry.trace["psi_L"][:-1], rtol=1e-12)
    for name in ("x", "y", "theta"):
        assert odo[name][0] == dry.trace[name][0]

    def drift(run: object) -> float:
        o, tr = wheel_odometry(run), run.trace  # type: ignore[attr-defined]
        return float(np.hypot(o["x"] - tr["x"], o["y"] - tr["y"]).max())

    # 2 m of dry circle: odometry within a centimetre; a spinning wheel: tens of centimetres
    assert drift(dry) < 0.01
    assert drift(spin) > 0.3


def test_a_rosbag2_folder_has_metadata_and_replaces_an_older_bag(tmp_path, run, capsys):
    folder = tmp_path / "the_bag"
    argv = ["run", "noisy_circle", "--controller", "paper", *QUICK, "--no-rrd"]
    argv += ["--out", str(tmp_path)]
    for _ in range(2):  # the second run replaces the first bag
        assert main([*argv, "--bag", str(folder)]) == 0
    assert f"bag: {folder}" in capsys.readouterr().out
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "the_bag.mcap"]
    assert "message_count: 501" in (folder / "metadata.yaml").read_text()  # 10 * 50 + the path
    _assert_trace(_channels(_rosbags_messages(folder)), run.trace)
    _assert_trace(_channels(_mcap_messages(folder / "the_bag.mcap")), run.trace)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "noisy_circle_paper.metrics.json",
        "the_bag",
    ]  # no temporary left


@pytest.mark.parametrize(
    ("bag", "message"),
    [
        ("b.bag", "--bag {p}: unknown suffix '.bag'; expected PATH.mcap, or a folder PATH"),
        ("b.db3", "--bag {p}: unknown suffix '.db3'"),
        ("afile", "--bag {p}: is a file; expected a folder"),
        ("adir", "--bag {p}: a folder that is not a rosbag2 bag (no metadata.yaml)"),
        ("afile/b.mcap", "--bag {p}: cannot write there ("),
        ("m.json.mcap/", "--bag {p}: ends with a separator"),
        ("m.mcap", "--bag {p}: is also the file of --metrics"),
    ],
)
def test_a_bad_bag_path_is_one_line_exit_2_before_the_run(tmp_path, capsys, bag, message):
    (tmp_path / "afile").write_text("a file")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir" / "notes.txt").write_text("mine")
    path = f"{tmp_path}/{bag}"
    argv = ["run", "dry_circle", *QUICK, "--no-rrd", "--metrics", str(tmp_path / "m.mcap")]
    assert main([*argv, "--bag", path]) == 2
    err = capsys.readouterr().err
    assert message.format(p=path) in err and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir", "afile"]  # nothing ran
    assert [p.name for p in (tmp_path / "adir").iterdir()] == ["notes.txt"]


def test_a_bag_folder_may_not_hold_the_other_outputs(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "dry_circle", *QUICK, "--bag", "out"]) == 2  # --out's default: out
    err = capsys.readouterr().err
    assert "--bag out: would hold the file of --rrd (default under --out)" in err
    assert err.count("\n") == 1 and not list(tmp_path.iterdir())


def test_without_the_ros_extra_the_error_is_one_line_naming_it(tmp_path, capsys, monkeypatch):
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags -> ImportError
    argv = ["run", "dry_circle", *QUICK, "--no-rrd", "--out", str(tmp_path)]
    assert main([*argv, "--bag", str(tmp_path / "b.mcap")]) == 2
    err = capsys.readouterr().err
    assert err == (
        "wmr-mj: error: --bag: needs rosbags; install the ros extra (pip install 'wmr_mj[ros]')\n"
    )
    assert not list(tmp_path.iterdir())
    assert main(["compare", "dry_circle", *QUICK, "--bag", str(tmp_path / "bags")]) == 2
    assert "--bag: needs rosbags; install the ros extra" in capsys.readouterr().err


def test_write_bag_never_replaces_a_folder_that_is_not_a_bag(tmp_path, run):
    from wmr_mj.errors import InputError
    from wmr_mj.sim.bag import write_bag

    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="mine: a folder that is not a rosbag2 bag"):
        write_bag(tmp_path / "mine", run)
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["notes.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["mine"]


def test_a_failed_write_leaves_the_old_bag_and_no_temporary(tmp_path, monkeypatch, run):
    from rosbags.rosbag2 import Writer

    from wmr_mj.errors import OutputError
    from wmr_mj.sim.bag import write_bag

    path = tmp_path / "b.mcap"
    path.write_bytes(b"older")
    write = Writer.write

    def full_disk(self, connection, timestamp, data):
        if timestamp > 10**8 // 2:  # halfway through the run
            raise OSError(errno.ENOSPC, "No space left on device")
        write(self, connection, timestamp, data)

    monkeypatch.setattr(Writer, "write", full_disk)
    with pytest.raises(OutputError, match=r"b\.mcap: cannot write \(No space left on device\)"):
        write_bag(path, run)
    assert path.read_bytes() == b"older"
    assert [p.name for p in tmp_path.iterdir()] == ["b.mcap"]


@pytest.mark.slow  # four ensembles in worker processes
def test_compare_writes_a_bag_a_scenario_and_controller(tmp_path, capsys, short):
    argv = ["compare", "dry_circle", "split_mu", "--controllers", "paper,uncompensated"]
    argv += ["--members", "2", *QUICK, "--workers", "1", "--bag", str(tmp_path / "bags")]
    assert main(argv) == 0
    assert f"bags: 4 in {tmp_path / 'bags'} (SCENARIO_CONTROLLER.mcap)" in capsys.readouterr().err
    names = sorted(p.name for p in (tmp_path / "bags").iterdir())
    assert names == [
        "dry_circle_paper.mcap",
        "dry_circle_uncompensated.mcap",
        "split_mu_paper.mcap",
        "split_mu_uncompensated.mcap",
    ]
    nominal = simulate(short("split_mu", 0.1), "uncompensated")
    got = _channels(_rosbags_messages(tmp_path / "bags" / "split_mu_uncompensated.mcap"))
    _assert_trace(got, nominal.trace)


def test_the_docs_page_lists_every_topic_and_message_definition():
    from wmr_mj.sim.ros_messages import MSG_DEFS

    page = (Path(__file__).resolve().parents[1] / "docs" / "ros.md").read_text(encoding="utf-8")
    rows = dict(re.findall(r"^\| `(/[\w/]+)` \| `([\w/]+)` \|", page, flags=re.M))
    assert rows == TOPICS
    for name, text in MSG_DEFS.items():
        assert f"`{name}` on `" in page and f"```\n{text}```" in page, name
    assert "docs/ros.md" in (Path(__file__).resolve().parents[1] / "README.md").read_text()
