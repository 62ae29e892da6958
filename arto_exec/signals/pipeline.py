"""The per-type preprocessing chain: recording -> (channels, target_length) model input.

Order (the paper): base->TCP rotation (Fz negated), 30 Hz Butterworth on F/T, delta-pose channels, transient
isolation (buttons) or the whole recording, padding / trimming to the target length. Scaling is fitted on training
data and applied by the model (``arto_exec.signals.scaling``); it is not part of this function.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..recording import SAMPLE_RATE_HZ, Recording
from .filters import butter_lowpass
from .frames import wrench_to_tcp
from .length import fit_length, residual_std
from .pose import delta_position, delta_rotation
from .transient import Transient, isolate_transient

CHANNELS = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz", "dX", "dY", "dZ", "dRx", "dRy", "dRz")
WRENCH_CHANNELS = CHANNELS[:6]
MIN_SAMPLES = 50  # shorter than this is not an actuation (0.1 s)
RATE_TOLERANCE = 0.05


@dataclass(frozen=True)
class PreprocessConfig:
    channels: tuple[str, ...]
    target_length: int
    transient_isolation: bool = False
    transient_channel: str = "Fz"
    transient_length: int = 800
    cutoff_hz: float = 30.0
    negate_fz: bool = True
    delta_frame: str = "tcp"
    gains: dict[str, float] = field(default_factory=dict)  # fixed unit gains for unscaled models (dZ in mm)

    def __post_init__(self) -> None:
        unknown = [c for c in self.channels if c not in CHANNELS]
        if unknown:
            raise ValueError(f"unknown channels {unknown}; known: {list(CHANNELS)}")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "PreprocessConfig":
        keys = cls.__dataclass_fields__.keys()
        kw = {k: d[k] for k in keys if k in d and d[k] is not None}
        kw["channels"] = tuple(kw["channels"])
        if "gains" in kw:
            kw["gains"] = dict(kw["gains"])
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass
class Preprocessed:
    x: np.ndarray  # (C, target_length), unscaled
    window: tuple[int, int]  # samples of the recording the input shows (start, stop)
    transient: Transient | None  # set when transient isolation ran
    noise_std: np.ndarray  # (C,) residual noise of the F/T channels (0 for delta-pose)
    samples: int  # length of the recording


class UnusableRecording(ValueError):
    """A recording the validator must not classify (too short, NaN, wrong sample rate): the reason is the text."""


def check_recording(rec: Recording) -> None:
    n = len(rec)
    if n < MIN_SAMPLES:
        raise UnusableRecording(f"recording has {n} samples, fewer than {MIN_SAMPLES}")
    for name in ("t", "tcp_pose", "wrench"):
        if not np.all(np.isfinite(getattr(rec, name))):
            raise UnusableRecording(f"recording has non-finite values in {name}")
    dt = float(np.median(np.diff(rec.t)))
    rate = 1.0 / dt if dt > 0 else float("inf")
    if abs(rate - SAMPLE_RATE_HZ) > RATE_TOLERANCE * SAMPLE_RATE_HZ:
        raise UnusableRecording(f"sample rate {rate:.1f} Hz, the model expects {SAMPLE_RATE_HZ:g} Hz "
                                "(recordings are never resampled)")


def all_channels(rec: Recording, cfg: PreprocessConfig) -> tuple[np.ndarray, np.ndarray]:
    """All twelve channels (N, 12) after rotation, filtering and delta pose, and their noise std (12,)."""
    w = wrench_to_tcp(rec.wrench, rec.tcp_pose, negate_fz=cfg.negate_fz)
    wf = butter_lowpass(w, cfg.cutoff_hz)
    d = delta_position(rec.tcp_pose, cfg.delta_frame)
    # about 3 ms for a 4400-sample recording: only when a model reads them (zeros otherwise)
    r = delta_rotation(rec.tcp_pose) if set(cfg.channels) & set(CHANNELS[9:]) else np.zeros((len(d), 3))
    noise = np.concatenate([residual_std(w, wf), np.zeros(6)])
    return np.concatenate([wf, d, r], axis=1), noise


def preprocess(rec: Recording, cfg: PreprocessConfig, rng: np.random.Generator | None = None) -> Preprocessed:
    """The model input of one recording. ``rng`` draws the padding noise (default: seed 0, so the same
    recording always gives the same input and the same verdict)."""
    check_recording(rec)
    rng = np.random.default_rng(0) if rng is None else rng
    sig, noise = all_channels(rec, cfg)
    n = len(sig)
    transient = None
    start, stop = 0, n
    if cfg.transient_isolation:
        transient = isolate_transient(sig[:, CHANNELS.index(cfg.transient_channel)], cfg.transient_length)
        start, stop = transient.start, transient.stop
    idx = [CHANNELS.index(c) for c in cfg.channels]
    gains = np.array([cfg.gains.get(c, 1.0) for c in cfg.channels])
    x = fit_length(sig[start:stop, idx] * gains, cfg.target_length, noise[idx] * gains, rng)
    return Preprocessed(x.T.copy(), (start, min(stop, start + cfg.target_length)), transient, noise[idx] * gains, n)
