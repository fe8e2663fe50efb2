"""Kept for older imports: recordings now live in :mod:`wmr_mj.viz` (``write_recording``)."""

from .viz.record import write_recording

__all__ = ["write_recording"]
