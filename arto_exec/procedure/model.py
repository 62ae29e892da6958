"""Typed views of the cockpit and procedure files."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .yamlsource import YamlDoc

DEFAULT_TCP_OFFSET_M = 0.20  # Hand-E (~150 mm flange to fingertip) + 3D-printed finger tool
DEFAULT_HOME_Q_DEG = (-90.0, -90.0, 90.0, -90.0, -90.0, 0.0)  # TCP 0.49 m ahead, tool down


def frame_from(normal: Any, x_axis: Any | None) -> np.ndarray:
    """Rotation matrix (columns x, y, z in the base frame) with +z along ``normal``.

    ``x_axis`` is projected onto the plane normal to z; when it is missing a horizontal x is chosen.
    Raises ValueError for a zero normal or an x axis parallel to it.
    """
    z = np.asarray(normal, dtype=float)
    nz = np.linalg.norm(z)
    if not np.isfinite(nz) or nz < 1e-9:
        raise ValueError("normal must be a non-zero vector")
    z = z / nz
    if x_axis is None:
        hint = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        x = np.cross(hint, z)
    else:
        x = np.asarray(x_axis, dtype=float)
        x = x - z * (x @ z)
    nx = np.linalg.norm(x)
    if not np.isfinite(nx) or nx < 1e-6:
        raise ValueError("x_axis must not be parallel to the normal")
    x = x / nx
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


@dataclass
class Panel:
    id: str
    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray
    description: str = ""


@dataclass
class Component:
    id: str
    type: str
    position: np.ndarray  # contact point [m] of the control in its initial state, base frame
    rotation: np.ndarray  # component frame (columns x, y, z) in the base frame; z = actuation normal
    max_force_n: float
    max_torque_nm: float
    params: dict[str, Any]
    state: Any
    name: str = ""
    panel: str | None = None
    body_size: np.ndarray | None = None  # collision box of the control, component frame
    body_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    index: int = 0  # position in the cockpit file (for error locations)

    @property
    def normal(self) -> np.ndarray:
        return self.rotation[:, 2]

    @property
    def x_axis(self) -> np.ndarray:
        return self.rotation[:, 0]

    def contact_point(self, state: Any | None = None) -> np.ndarray:
        """Where the tool meets the control when it is in ``state`` (levers move along their x axis)."""
        state = self.state if state is None else state
        offsets = self.params.get("offsets_m")
        positions = self.params.get("positions")
        if offsets is not None and positions is not None and str(state) in [str(p) for p in positions]:
            k = [str(p) for p in positions].index(str(state))
            return self.position + self.x_axis * float(offsets[k])
        return self.position.copy()


@dataclass
class Cockpit:
    id: str
    title: str
    file: Path
    sha256: str
    components: dict[str, Component]
    panels: list[Panel]
    workspace_min: np.ndarray
    workspace_max: np.ndarray
    tcp_offset_m: float = DEFAULT_TCP_OFFSET_M
    home_q: np.ndarray = field(default_factory=lambda: np.deg2rad(DEFAULT_HOME_Q_DEG))
    doc: YamlDoc | None = None

    def initial_states(self) -> dict[str, Any]:
        return {cid: c.state for cid, c in self.components.items()}


@dataclass
class Requirement:
    id: str
    text: str


@dataclass
class Step:
    id: str
    action: str
    component: str
    args: dict[str, Any]
    expect: str | int = "success"
    requirement: str | None = None
    retries: int = 0
    independent: bool = False
    note: str = ""
    index: int = 0


@dataclass
class Procedure:
    id: str
    title: str
    file: Path
    sha256: str
    cockpit: Cockpit
    steps: list[Step]
    requirements: list[Requirement] = field(default_factory=list)
    max_force_n: float | None = None
    max_torque_nm: float | None = None
    speed_factor: float = 0.25
    description: str = ""
    doc: YamlDoc | None = None

    def step(self, step_id: str) -> Step:
        for s in self.steps:
            if s.id == step_id:
                return s
        raise KeyError(step_id)


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
