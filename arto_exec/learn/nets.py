"""The paper's four network families, built from configuration (no per-type classes).

A network is a list of branches, each reading some channels: ``1d`` (conv stack over time, global max pooling),
``2d`` (conv stack over Morlet scaleograms, global max pooling) or ``dense`` (the FF_ANN baseline: the channels,
average-pooled in time and flattened). The branch outputs are concatenated and go through dense layers down to 16
units (the penultimate features the out-of-distribution check uses) and the output layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch
from torch import nn


GLOBAL_POOLS = ("max", "maxmean")


@dataclass(frozen=True)
class BranchSpec:
    kind: str  # "1d" | "2d" | "dense"
    inputs: tuple[int, ...]  # channel indices into the 1D input (2d: into the scaleogram stack)
    layers: tuple[tuple, ...]  # 1d: (filters, kernel, stride); 2d: (filters, (kh, kw), (sh, sw)); dense: (units,)
    pool: int = 1  # dense branches: average-pool factor over time
    # conv branches: "max" = GlobalMaxPooling (the paper); "maxmean" = max and mean side by side (the mean says
    # how long or how often a pattern is present, which a maximum cannot: two detents or one)
    global_pool: str = "max"
    batch_norm: bool = False  # conv branches: BatchNorm after each convolution (steadier, faster training)

    def __post_init__(self) -> None:
        if self.global_pool not in GLOBAL_POOLS:
            raise ValueError(f"global pooling {self.global_pool!r} not one of {GLOBAL_POOLS}")

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "inputs": list(self.inputs), "layers": [list(_listify(l)) for l in self.layers],
                "pool": self.pool, "global_pool": self.global_pool, "batch_norm": self.batch_norm}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "BranchSpec":
        return cls(d["kind"], tuple(d["inputs"]), tuple(tuple(_tupleify(x) for x in l) for l in d["layers"]),
                   int(d.get("pool", 1)), str(d.get("global_pool", "max")), bool(d.get("batch_norm", False)))


def _listify(layer):
    return [list(x) if isinstance(x, tuple) else x for x in layer]


def _tupleify(x):
    return tuple(x) if isinstance(x, list) else x


class _Branch(nn.Module):
    def __init__(self, spec: BranchSpec, length: int, height: int, dropout: float) -> None:
        super().__init__()
        self.spec = spec
        c = len(spec.inputs)
        layers: list[nn.Module] = []
        if spec.kind == "dense":
            self.pool = nn.AvgPool1d(spec.pool) if spec.pool > 1 else nn.Identity()
            n = c * (length // spec.pool)
            for (units,) in spec.layers:
                layers += [nn.Linear(n, units), nn.ReLU(), nn.Dropout(dropout)]
                n = units
            self.body = nn.Sequential(*layers)
            self.out_features = n
            return
        conv = nn.Conv1d if spec.kind == "1d" else nn.Conv2d
        size = [length] if spec.kind == "1d" else [height, length]
        for filters, kernel, stride in spec.layers:
            k = kernel if isinstance(kernel, tuple) else (kernel,) * len(size)
            s = stride if isinstance(stride, tuple) else (stride,) * len(size)
            k = tuple(min(ki, n) for ki, n in zip(k, size))  # a short input still gets a valid layer
            layers.append(conv(c, filters, k if len(k) > 1 else k[0], s if len(s) > 1 else s[0]))
            if spec.batch_norm:
                layers.append((nn.BatchNorm1d if spec.kind == "1d" else nn.BatchNorm2d)(filters))
            layers.append(nn.ReLU())
            size = [(n - ki) // si + 1 for n, ki, si in zip(size, k, s)]
            c = filters
        self.body = nn.Sequential(*layers)
        self.out_features = c * (2 if spec.global_pool == "maxmean" else 1)
        self.out_size = tuple(size)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(pooled features, last conv activations for Grad-CAM or None)."""
        if self.spec.kind == "dense":
            return self.body(torch.flatten(self.pool(x), 1)), None
        a = self.body(x)
        dims = tuple(range(2, a.dim()))
        if self.spec.global_pool == "maxmean":
            return torch.cat([torch.amax(a, dim=dims), torch.mean(a, dim=dims)], dim=1), a
        return torch.amax(a, dim=dims), a


class BranchNet(nn.Module):
    def __init__(self, branches: list[BranchSpec], length: int, n_classes: int, *, dense: tuple[int, ...] = (64, 16),
                 dropout: float = 0.3, scales: int = 128, time_pool: int = 8) -> None:
        super().__init__()
        self.specs = list(branches)
        self.length = length
        self.scales = scales
        self.time_pool = time_pool
        self.branches = nn.ModuleList(
            _Branch(b, length // time_pool if b.kind == "2d" else length, scales, dropout) for b in branches)
        n = sum(b.out_features for b in self.branches)
        head: list[nn.Module] = [nn.Dropout(dropout)]
        for units in dense:
            head += [nn.Linear(n, units), nn.ReLU()]
            n = units
        self.head = nn.Sequential(*head)
        self.out = nn.Linear(n, n_classes)
        self.keep_activations = False
        self.activations: list[torch.Tensor | None] = []

    @property
    def needs_scaleograms(self) -> bool:
        return any(b.kind == "2d" for b in self.specs)

    def features(self, x: torch.Tensor, s: torch.Tensor | None = None) -> torch.Tensor:
        """Penultimate features (B, 16). ``x`` (B, C, L) scaled signals, ``s`` (B, C2, scales, L // time_pool)."""
        pooled, acts = [], []
        for spec, branch in zip(self.specs, self.branches):
            inp = (s if spec.kind == "2d" else x)[:, list(spec.inputs)]
            p, a = branch(inp)
            if a is not None and self.keep_activations:
                a.retain_grad()
            pooled.append(p)
            acts.append(a)
        self.activations = acts if self.keep_activations else []
        return self.head(torch.cat(pooled, dim=1))

    def forward(self, x: torch.Tensor, s: torch.Tensor | None = None) -> torch.Tensor:
        return self.out(self.features(x, s))

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())


def init_weights(model: nn.Module, generator: torch.Generator) -> None:
    """He-uniform weights, zero biases, from an explicit generator (bit-identical for the same seed)."""
    for m in model.modules():
        if isinstance(m, (nn.Conv1d, nn.Conv2d, nn.Linear)):
            nn.init.kaiming_uniform_(m.weight, a=math.sqrt(5), generator=generator)
            nn.init.zeros_(m.bias)
