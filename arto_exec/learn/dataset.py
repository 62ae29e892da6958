"""Data folders of ``.npz`` recordings -> model inputs, and the seeded stratified 60/20/20 split."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..errors import InputError, InputProblem
from ..procedure.model import Component
from ..recording import Recording
from ..signals.cwt import scaleogram
from ..signals.pipeline import PreprocessConfig, Preprocessed, preprocess
from .config import scaleogram_channels
from .policy import UNKNOWN_COMMAND

COMMAND_KEYS = ("expected_class", "commanded_class", "success_class")


def load_folder(data_dir: Path, type_name: str, *, labelled: bool = True) -> list[tuple[Path, Recording]]:
    """Every ``*.npz`` under ``data_dir`` (sorted by name); InputError for another type or a missing label."""
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise InputError(InputProblem(str(data_dir), 0, 0, "(data)", "data folder not found"))
    files = sorted(data_dir.rglob("*.npz"))
    if not files:
        raise InputError(InputProblem(str(data_dir), 0, 0, "(data)", "no .npz recordings in the folder"))
    out, problems = [], []
    for f in files:
        try:
            rec = Recording.load(f)
        except Exception as exc:  # a damaged file is the user's data, not our bug
            problems.append(InputProblem(str(f), 0, 0, "(recording)", f"cannot read: {exc}"))
            continue
        t = rec.meta.get("component_type")
        if t is not None and t != type_name:
            problems.append(InputProblem(str(f), 0, 0, "meta.component_type", f"is {t!r}, not {type_name!r}"))
        elif labelled and rec.label is None:
            problems.append(InputProblem(str(f), 0, 0, "meta.label", "recording has no label"))
        else:
            out.append((f, rec))
    if problems:
        raise InputError(problems[:20])
    return out


def commanded_class(rec: Recording, success_classes: list[int], ctype: Any = None) -> int:
    """The success class the action was commanded to reach: an explicit key of the metadata; the only success
    class of the type when it has one; else what ``ctype.success_class`` says for the recorded action, args,
    state before and component params (simulated recordings carry them: a knob turned by -2 was commanded to
    reach class 2); else UNKNOWN_COMMAND."""
    for k in COMMAND_KEYS:
        if rec.meta.get(k) is not None:
            return int(rec.meta[k])
    if len(success_classes) == 1:
        return int(success_classes[0])
    c = _success_of_action(rec, ctype) if ctype is not None else None
    return c if c is not None and c in success_classes else UNKNOWN_COMMAND


def _success_of_action(rec: Recording, ctype: Any) -> int | None:
    m = rec.meta
    if m.get("action") is None or "state_before" not in m:
        return None
    params = (m.get("params") or {}).get("component") or {}
    comp = Component(id=str(m.get("component", "recorded")), type=ctype.name, position=np.zeros(3),
                     rotation=np.eye(3), max_force_n=0.0, max_torque_nm=0.0, params=dict(params),
                     state=m["state_before"])
    try:
        return int(ctype.success_class(comp, m["action"], dict(m.get("args") or {}), m["state_before"]))
    except (KeyError, ValueError, TypeError, IndexError):  # the metadata lacks what this type needs to say
        return None


def prepare(recs: list[Recording], pcfg: PreprocessConfig, seed: int | None = None
            ) -> tuple[np.ndarray, list[Preprocessed]]:
    """Unscaled inputs (n, C, L). Padding noise: with ``seed`` (training) one generator per recording seeded by
    ``[seed, index]``; without (inference) seed 0 for every recording, so a recording gets the same input whether
    it is validated alone or in a batch."""
    preps = [preprocess(r, pcfg, np.random.default_rng(0 if seed is None else [seed, i])) for i, r in enumerate(recs)]
    return np.stack([p.x for p in preps]), preps


def scaleogram_stack(X: np.ndarray, cfg: dict[str, Any]) -> np.ndarray | None:
    """(n, C2, scales, L // time_pool) for the force/torque channels, or None when no branch is 2D."""
    if cfg["architecture"] not in ("2d", "hybrid"):
        return None
    idx = [list(cfg["channels"]).index(c) for c in scaleogram_channels(cfg)]
    band = cfg.get("cwt_band_hz")  # absent in configurations older than the band: scales 1..n
    return np.stack([[scaleogram(x[i], cfg["scales"], time_pool=cfg["time_pool"], band_hz=band) for i in idx]
                     for x in X]).astype(np.float32)


def tensors(X: np.ndarray, S: np.ndarray | None) -> tuple[torch.Tensor, torch.Tensor | None]:
    return torch.as_tensor(X, dtype=torch.float32), None if S is None else torch.as_tensor(S, dtype=torch.float32)


def stratified_split(labels: np.ndarray, seed: int, fractions: tuple[float, float, float] = (0.6, 0.2, 0.2)
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of train / validation / test, each class split in the same proportions."""
    rng = np.random.default_rng(seed)
    parts: list[list[int]] = [[], [], []]
    for k in np.unique(labels):
        idx = rng.permutation(np.flatnonzero(labels == k))
        n_tr = int(round(fractions[0] * len(idx)))
        n_va = int(round(fractions[1] * len(idx)))
        parts[0] += idx[:n_tr].tolist()
        parts[1] += idx[n_tr:n_tr + n_va].tolist()
        parts[2] += idx[n_tr + n_va:].tolist()
    return tuple(np.sort(np.array(p, dtype=int)) for p in parts)  # type: ignore[return-value]
