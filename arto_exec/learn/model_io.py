"""A trained validator on disk: ``model.safetensors`` (weights, scaler, OOD statistics) + ``metadata.json``.

Loaded without pickle (safetensors holds plain tensors; the architecture is rebuilt from the metadata) and
refused when the weights file's sha256 differs from the one recorded in the metadata.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.torch import load_file, save_file

from ..recording import sha256_file
from ..signals.scaling import StandardScaler
from .nets import BranchNet, BranchSpec
from .ood import Mahalanobis

WEIGHTS = "model.safetensors"
METADATA = "metadata.json"
FORMAT = "arto-exec-validator/1"


class ModelError(Exception):
    """A model folder that cannot be used (missing files, hash mismatch, wrong format): the text says why."""


@dataclass
class TrainedModel:
    type_name: str
    config: dict[str, Any]  # resolved validator configuration (see arto_exec.learn.config)
    specs: list[BranchSpec]
    net: BranchNet
    scaler: StandardScaler
    temperature: float
    ood_feature: Mahalanobis
    ood_input: Mahalanobis
    thresholds: dict[str, Any]
    extra: dict[str, Any] = field(default_factory=dict)  # training data, seed, metrics, timings
    sha256: str = ""

    @property
    def classes(self) -> dict[int, str]:
        return {int(k): v for k, v in self.config["classes"].items()}

    def tensors(self) -> dict[str, torch.Tensor]:
        t = {f"net.{k}": v.detach().contiguous() for k, v in self.net.state_dict().items()}
        for name, arr in (("scaler.mean", self.scaler.mean), ("scaler.std", self.scaler.std),
                          ("ood.feature.means", self.ood_feature.means),
                          ("ood.feature.precision", self.ood_feature.precision),
                          ("ood.input.means", self.ood_input.means), ("ood.input.precision", self.ood_input.precision)):
            t[name] = torch.as_tensor(np.asarray(arr, dtype=np.float64))
        return t

    def save(self, out_dir: Path) -> Path:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        save_file(self.tensors(), str(out_dir / WEIGHTS))
        self.sha256 = sha256_file(out_dir / WEIGHTS)
        meta = {
            "format": FORMAT,
            "type": self.type_name,
            "classes": {str(k): v for k, v in sorted(self.classes.items())},
            "channels": list(self.config["channels"]),
            "config": _jsonable(self.config),
            "network": {"branches": [s.to_dict() for s in self.specs], "length": self.net.length,
                        "n_classes": self.net.out.out_features, "dense": list(self.config["dense"]),
                        "dropout": self.config["dropout"], "scales": self.net.scales,
                        "time_pool": self.net.time_pool, "parameters": self.net.parameter_count()},
            "temperature": self.temperature,
            "thresholds": self.thresholds,
            "sha256": self.sha256,
            **self.extra,
        }
        (out_dir / METADATA).write_text(json.dumps(_jsonable(meta), indent=2, sort_keys=True) + "\n")
        return out_dir


def read_metadata(model_dir: Path) -> dict[str, Any]:
    path = Path(model_dir) / METADATA
    try:
        meta = json.loads(path.read_text())
    except FileNotFoundError:
        raise ModelError(f"{path}: no model metadata") from None
    except json.JSONDecodeError as exc:
        raise ModelError(f"{path}:{exc.lineno}: metadata is not valid JSON: {exc.msg}") from None
    if meta.get("format") != FORMAT:
        raise ModelError(f"{path}: unknown model format {meta.get('format')!r} (expected {FORMAT})")
    return meta


def load_model(model_dir: Path) -> TrainedModel:
    model_dir = Path(model_dir)
    meta = read_metadata(model_dir)
    wpath = model_dir / WEIGHTS
    if not wpath.is_file():
        raise ModelError(f"{wpath}: no model weights")
    actual = sha256_file(wpath)
    if actual != meta.get("sha256"):
        raise ModelError(f"model file hash mismatch for {wpath}: sha256 {actual[:12]}... but the metadata records "
                         f"{str(meta.get('sha256'))[:12]}...")
    t = load_file(str(wpath))
    n = meta["network"]
    specs = [BranchSpec.from_dict(b) for b in n["branches"]]
    net = BranchNet(specs, n["length"], n["n_classes"], dense=tuple(n["dense"]), dropout=n["dropout"],
                    scales=n["scales"], time_pool=n["time_pool"])
    net.load_state_dict({k[4:]: v for k, v in t.items() if k.startswith("net.")})
    net.eval()
    known = {"format", "type", "classes", "channels", "config", "network", "temperature", "thresholds", "sha256"}
    cfg = meta["config"]
    cfg["classes"] = {int(k): v for k, v in cfg["classes"].items()}
    return TrainedModel(
        type_name=meta["type"], config=cfg, specs=specs, net=net,
        scaler=StandardScaler(t["scaler.mean"].numpy(), t["scaler.std"].numpy()),
        temperature=float(meta["temperature"]),
        ood_feature=Mahalanobis(t["ood.feature.means"].numpy(), t["ood.feature.precision"].numpy()),
        ood_input=Mahalanobis(t["ood.input.means"].numpy(), t["ood.input.precision"].numpy()),
        thresholds=meta["thresholds"], extra={k: v for k, v in meta.items() if k not in known}, sha256=actual)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj
