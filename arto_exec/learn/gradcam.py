"""Grad-CAM per branch (the paper's multi-branch 1D variant, and 2D for scaleogram branches).

For the class score y_c and a branch's last conv activations A_k (filter k over time, or scale x time): the weight
of filter k is the gradient dy_c/dA_k pooled over its positions, **max** (the paper's text, default) or **mean**
(the paper's earlier public code); the map is ReLU(sum_k w_k A_k), upsampled to the input size and divided by its
maximum (an all-zero map stays zero: that branch did not speak for the class).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from .nets import BranchNet

POOLINGS = ("max", "mean")


@dataclass
class BranchCam:
    kind: str  # "1d" | "2d"
    inputs: tuple[int, ...]  # channel indices (2d: into the scaleogram stack)
    cam: np.ndarray  # 1d: (L,); 2d: (scales, L // time_pool)
    time_map: np.ndarray  # (L,): the map over time (2d: max over scales, upsampled)


def _normalise(cam: torch.Tensor) -> np.ndarray:
    peak = float(cam.max())
    return (cam / peak).numpy() if peak > 0 else cam.numpy()


def grad_cam(model: BranchNet, x: torch.Tensor, s: torch.Tensor | None, class_index: int, pooling: str = "max"
             ) -> tuple[list[BranchCam], torch.Tensor]:
    """Maps for one input (x: (1, C, L), s: (1, C2, H, W) or None); returns them and the logits."""
    if pooling not in POOLINGS:
        raise ValueError(f"Grad-CAM pooling {pooling!r} not one of {POOLINGS}")
    was_training = model.training
    model.eval()
    model.keep_activations = True
    try:
        with torch.enable_grad():
            logits = model(x, s)
            model.zero_grad(set_to_none=True)
            logits[0, class_index].backward()
        out: list[BranchCam] = []
        for spec, a in zip(model.specs, model.activations):
            if a is None:  # dense (FF) branch: no conv map
                continue
            g = a.grad[0]
            act = a.detach()[0]
            dims = tuple(range(1, g.dim()))
            w = torch.amax(g, dim=dims) if pooling == "max" else g.mean(dim=dims)
            cam = torch.relu(torch.einsum("k...,k->...", act, w))
            L = model.length
            if spec.kind == "1d":
                up = F.interpolate(cam[None, None], size=L, mode="linear", align_corners=False)[0, 0]
                m = _normalise(up)
                out.append(BranchCam("1d", spec.inputs, m, m))
            else:
                size = (model.scales, L // model.time_pool)
                up = F.interpolate(cam[None, None], size=size, mode="bilinear", align_corners=False)[0, 0]
                tm = F.interpolate(up.amax(dim=0)[None, None], size=L, mode="linear", align_corners=False)[0, 0]
                out.append(BranchCam("2d", spec.inputs, _normalise(up), _normalise(tm)))
        return out, logits.detach()
    finally:
        model.keep_activations = False
        model.activations = []
        model.zero_grad(set_to_none=True)
        model.train(was_training)


def combined_time_map(cams: list[BranchCam]) -> np.ndarray:
    """The branches' time maps averaged (the plausibility check looks at where the model looked, overall)."""
    if not cams:
        return np.zeros(0)
    return np.mean([c.time_map for c in cams], axis=0)
