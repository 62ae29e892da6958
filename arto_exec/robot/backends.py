"""Built-in robot backends: ``sim`` (the embedded simulator, default) and ``ur`` (a real UR5e over ur_rtde)."""

from __future__ import annotations

from typing import Any

from ..plugins import hookimpl


def make_sim(url: str, **kwargs: Any) -> Any:
    from .sim import make_sim as factory

    return factory(url, **kwargs)


def make_ur(url: str, **kwargs: Any) -> Any:
    from .ur import make_ur as factory

    return factory(url, **kwargs)


@hookimpl
def arto_robot_backends():
    return {"sim": make_sim, "ur": make_ur}
