"""Looking at runs: Rerun recordings (files and live streams), camera frames, MuJoCo's viewer.

Modules, one concern each: :mod:`~wmr_mj.viz.layout` (entity paths, prefixes, panels),
:mod:`~wmr_mj.viz.style` (colours), :mod:`~wmr_mj.viz.entities` (what is logged),
:mod:`~wmr_mj.viz.blueprint` (the layout of the viewer), :mod:`~wmr_mj.viz.record` (whole
runs into a file), :mod:`~wmr_mj.viz.live` (streaming while a run goes),
:mod:`~wmr_mj.viz.camera` (rendered frames), :mod:`~wmr_mj.viz.viewer` (the interactive
MuJoCo viewer). Rendering and the viewer import mujoco's GL parts only when used.
"""

from .layout import DERIVED, PANELS, TIMELINE, Panel, RunSlot, ScenarioGroup, plan, series_path
from .live import LiveObserver, LiveOptions, LiveSession
from .record import write_recording

__all__ = [
    "DERIVED",
    "PANELS",
    "TIMELINE",
    "LiveObserver",
    "LiveOptions",
    "LiveSession",
    "Panel",
    "RunSlot",
    "ScenarioGroup",
    "plan",
    "series_path",
    "write_recording",
]
