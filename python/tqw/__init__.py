"""Python bindings of the tqw controller: `tqw.Controller` runs the very `Controller::step` the
firmware runs, on the wire forms of its frames (bit for bit)."""

from ._tqw import Controller, golden_ticks

__all__ = ["Controller", "golden_ticks"]
