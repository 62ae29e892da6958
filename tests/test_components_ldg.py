"""Landing-gear lever in the simulator: the checks of ``test_sim_components_base`` for this type."""

from __future__ import annotations

from test_sim_components_base import ComponentChecks


class TestLdg(ComponentChecks):
    TYPE = "ldg"
    LENGTH = (1300, 3000)
