"""Toggle switch in the simulator: the checks of ``test_sim_components_base`` for this type."""

from __future__ import annotations

from test_sim_components_base import ComponentChecks


class TestSwitch(ComponentChecks):
    TYPE = "switch"
    LENGTH = (800, 2600)
