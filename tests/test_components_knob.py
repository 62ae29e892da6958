"""Rotary knob in the simulator: the checks of ``test_sim_components_base`` for this type."""

from __future__ import annotations

from test_sim_components_base import ComponentChecks


class TestKnob(ComponentChecks):
    TYPE = "knob"
    LENGTH = (500, 2000)
