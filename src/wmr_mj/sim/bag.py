"""A run as a ROS 2 bag, in MCAP storage: one ``.mcap`` file or a rosbag2 folder.

``PATH.mcap`` is one MCAP file; a ``PATH`` without a suffix is a rosbag2 folder
(``metadata.yaml`` beside ``PATH/PATH.mcap``). Either opens in Foxglove, ``ros2 bag`` and
any MCAP reader; the messages are those of :mod:`wmr_mj.sim.ros_messages` (docs/ros.md lists
the topics, types, frames and units): one a topic a control period (``/reference/path``
once, at 0), log time and header stamp the simulation time from 0 in nanoseconds.

Written with ``rosbags`` (the ``ros`` extra): its typestore ships the ROS 2 (Jazzy) message
definitions and registers the project's own; building and serializing an Odometry message
takes about 26 us with it against about 80 us with ``mcap-ros2-support``'s dynamic encoder;
and it writes rosbag2 folders with ``metadata.yaml`` as well as the MCAP file, zstd-compressed
by chunk (an Odometry a period of a 20 s run: 0.28 MB against 7.7 MB uncompressed).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..atomic import TEMP_PREFIX, TEMP_SUFFIX, atomic_path, resolved
from ..errors import InputError, OutputError
from .ros_messages import TOPICS, Messages, path_message, period_messages, typestore

if TYPE_CHECKING:
    from .trace import Run


def require_ros(flag: str) -> None:
    """Raise :class:`InputError` naming ``flag`` unless ``rosbags`` is installed."""
    try:
        import rosbags.rosbag2  # noqa: F401
    except ImportError:
        raise InputError(
            f"{flag}: needs rosbags; install the ros extra (pip install 'wmr_mj[ros]')"
        ) from None


def bag_kind(label: str, path: str | os.PathLike[str]) -> str:
    """``"mcap"`` for a ``.mcap`` file, ``"folder"`` for a path without a suffix.

    Raises:
        InputError: another suffix, naming ``label``.
    """
    text = os.fspath(path)
    suffix = Path(text).suffix.lower()
    if suffix == ".mcap":
        return "mcap"
    if not suffix or text.endswith(("/", os.sep)):
        return "folder"
    raise InputError(
        f"{label} {text}: unknown suffix {suffix!r}; expected PATH.mcap, or a folder PATH "
        "(no suffix) for a rosbag2 bag"
    )


def check_bag_folder(label: str, path: str | os.PathLike[str]) -> None:
    """A rosbag2 folder target: new, empty, or a bag (``metadata.yaml``) to be replaced.

    Raises:
        InputError: a file, or a folder with other contents, naming ``label``.
    """
    text = os.fspath(path)
    real = resolved(text)
    if os.path.lexists(real) and not real.is_dir():
        raise InputError(f"{label} {text}: is a file; expected a folder for a rosbag2 bag")
    if real.is_dir() and any(real.iterdir()) and not (real / "metadata.yaml").is_file():
        raise InputError(
            f"{label} {text}: a folder that is not a rosbag2 bag (no metadata.yaml); "
            "expected a new path, an empty folder or a bag to replace"
        )


def _latched() -> Any:
    """QoS of a topic written once: transient local, so ``ros2 bag play`` latches it."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    never = QosTime(0, 0)  # no deadline, lifespan or lease: the rmw's defaults
    return Qos(
        QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
        never, never, QosLiveliness.AUTOMATIC, never, False,
    )  # fmt: skip


def _write_folder(folder: Path, run: Run) -> None:
    """Write ``run`` as a new rosbag2 folder (MCAP storage, zstd chunks) at ``folder``."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    store = typestore()
    m = Messages(store)
    writer = Writer(folder, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    meta: Mapping[str, str] = {
        "scenario": run.scenario.name,
        "controller": run.controller,
        "member": str(run.scenario.member),
    }
    for key, value in meta.items():
        writer.set_custom_data(f"wmr_mj.{key}", value)
    serialize = store.serialize_cdr
    with writer:
        once = {"/reference/path": [_latched()]}
        conns = {
            t: writer.add_connection(t, kind, typestore=store, offered_qos_profiles=once.get(t, ()))
            for t, kind in TOPICS.items()
        }
        writer.write(
            conns["/reference/path"], 0, serialize(path_message(run, m), TOPICS["/reference/path"])
        )
        messages = period_messages(run, m)
        for k, t in enumerate(run.trace["t"].tolist()):
            ns = round(t * 1e9)
            for topic, msg in messages(k).items():
                writer.write(conns[topic], ns, serialize(msg, TOPICS[topic]))


def write_bag(path: str | Path, run: Run) -> None:
    """Write ``run`` to ``path`` atomically: a ``.mcap`` file, or a rosbag2 folder.

    A folder is built beside its target and renamed into place (an older bag there is
    replaced, anything else refused); a file goes through :func:`wmr_mj.atomic.atomic_path`.

    Raises:
        InputError: a suffix other than ``.mcap``, a folder with more than a bag in it;
            ``rosbags`` missing.
        OutputError: the bag cannot be written.
    """
    kind = bag_kind("bag", path)
    require_ros("bag")
    if kind == "folder":
        check_bag_folder("bag", path)
    final = resolved(path)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        stage = tempfile.TemporaryDirectory(
            prefix=TEMP_PREFIX, suffix=TEMP_SUFFIX, dir=final.parent
        )
    except OSError as exc:
        raise OutputError(f"{path}: cannot write there ({exc.strerror or exc})") from None
    with stage as where:
        folder = Path(where) / "new" / (final.stem if kind == "mcap" else final.name)
        try:
            _write_folder(folder, run)
            if kind == "mcap":
                with atomic_path(path) as tmp:
                    os.replace(folder / f"{folder.name}.mcap", tmp)
            else:
                if final.is_dir():  # an older bag (or an empty folder): out of the way first
                    os.replace(final, Path(where) / "old")
                os.replace(folder, final)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write ({exc.strerror or exc})") from None
