"""Validator configuration: per-type defaults here, overridden key by key by the component plugin's ``validator``.

Everything that shapes a model (channels, branches, architecture family, kernels and strides, augmentation,
threshold policy) is data, so a new component type is configured, not coded.
"""

from __future__ import annotations

import copy
from typing import Any

from ..signals.pipeline import PreprocessConfig
from .nets import BranchSpec

ARCHITECTURES = ("ff", "1d", "2d", "hybrid")
HYBRID_LAYOUTS = ("all", "unit", "specific")
FORCES, TORQUES, DELTAS = ("Fx", "Fy", "Fz"), ("Tx", "Ty", "Tz"), ("dX", "dY", "dZ")
ROTATIONS = ("dRx", "dRy", "dRz")

COMMON: dict[str, Any] = {
    "architecture": "1d",
    # per conv layer: [filters, kernel, stride]; kernels 20..100, strides 10..50 % of the kernel (the paper). Three
    # layers, a receptive field of 2320 samples (4.6 s): it sees both throws of a 3-position toggle, or the unlock
    # and the lock of a lever, at once; two layers (190 samples) could not tell one throw from two. The first
    # stride of 20 samples (40 ms) is below the 30 Hz filter's time scale and halves the training time of stride 10.
    "conv": [[16, 40, 20], [32, 20, 5], [64, 20, 4]],
    # 2D branches (scaleograms): three layers with BatchNorm. Measured on 1500 simulated buttons, 12 epochs: the
    # two-layer stack without BatchNorm on scales 1..128 collapsed to one class; on the 1-30 Hz band it reached
    # 0.73 accuracy, three layers 0.78, three layers with BatchNorm 0.95 (scaleograms are positive and peak-
    # normalised: without it the first layers barely train)
    "conv2d": [[16, [7, 7], [2, 2]], [32, [5, 5], [2, 2]], [64, [3, 3], [2, 2]]],
    "batch_norm_2d": True,
    "cwt_band_hz": [1.0, 30.0],  # the scaleograms' frequency band (the 30 Hz filter's pass band, down to 1 Hz)
    "dense": [64, 16],
    "global_pool": "maxmean",  # "max" (the paper's GlobalMaxPooling) | "maxmean" (max and mean side by side)
    "batch_norm": False,  # 1D branches
    "ff_dense": [128, 64, 16],
    "ff_pool": 10,
    "dropout": 0.3,
    "hybrid": "specific",
    "scales": 128,
    "time_pool": 8,
    "gains": {"dX": 1000.0, "dY": 1000.0, "dZ": 1000.0},  # delta pose in mm: comparable to N for unscaled models
    "augmentation": {"probability": 0.5, "dilation": 0.08, "shift": 40, "noise": 1.0},
    # cosine annealing: with a constant lr 2e-3 and patience 12, training stopped in noisy phases (button F1 0.977
    # against 0.988, same data and seed). "calibrated_nll" (the NLL at the best temperature) is no criterion for
    # separable data: every epoch scores ~0 and the first one is kept (a FLAP model of epoch 1)
    "training": {"epochs": 80, "patience": 25, "batch": 32, "lr": 2e-3, "weight_decay": 1e-4,
                 "false_pass_weight": 1.0,  # loss weight of recordings where a PASS would be wrong
                 "select": "loss",  # early stopping on: "loss" (validation loss) | "calibrated_nll"
                 "lr_schedule": "cosine"},  # | "constant"
    "thresholds": {
        "false_pass_target": 0.005,  # on the validation split; the threshold is set to meet it with margin
        "pass_floor": 0.90,  # a PASS needs at least this calibrated probability of the commanded class
        "confidence_floor": 0.60,  # any verdict needs at least this
        "ood_quantile": 0.995,  # distance above this quantile of the validation data => out of distribution
        "ood_margin": 1.25,  # ... times this (1.05 abstained on 2 % of fresh in-distribution buttons)
        "max_inconclusive": 0.03,
    },
    "gradcam": "max",
}

# What each built-in type adds to COMMON (the plugin's dict wins over both).
TYPE_DEFAULTS: dict[str, dict[str, Any]] = {
    "button": {"success_classes": [1], "target_length": 800, "transient_isolation": True, "scaling": None,
               "channels": ["Fz", "Tx", "Ty", "dZ"], "branches": [["Fz"], ["Tx", "Ty"], ["dZ"]],
               "conv": [[16, 40, 4], [32, 20, 4], [64, 20, 2]],
               # short inputs train fast: a longer run, and failures weighted up (the weak snap of low-force
               # buttons is where the false passes come from)
               "training": {"epochs": 100, "patience": 30, "false_pass_weight": 3.0}},
    "switch": {"success_classes": [1, 2], "target_length": 2000, "scaling": "standard"},
    "knob": {"success_classes": [1, 2, 3], "target_length": 2000, "scaling": "standard",
             # six classes told apart by the count of detent ripples: patience 25 stopped at epoch 46 (F1 0.967,
             # 5.5 % INCONCLUSIVE); 120 epochs, patience 40: F1 0.972, 2.3 %. With fine detents (log-uniform
             # spacing) a stiff detent twists the pads by a whole detent: unweighted 3 false passes of 298,
             # failures weighted 1.5x none (F1 0.972, 4.3 % INCONCLUSIVE), 2x none (0.977, 4.7 %), 3x none (9.8 %);
             # on 3000 recordings (reproduce.COUNTS) 2x passed 2, 3x none (F1 0.983, 1.5 %)
             "training": {"epochs": 120, "patience": 40, "false_pass_weight": 3.0}},
    "flap": {"success_classes": [2], "target_length": 1800, "scaling": "standard"},
    "ldg": {"success_classes": [3], "target_length": 3000, "scaling": "standard"},
    "speedbrake": {"success_classes": [3], "target_length": 1800, "scaling": "standard"},
}


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def resolve(type_name: str, plugin_cfg: dict[str, Any] | None, classes: dict[int, str] | None = None,
            arch: str | None = None) -> dict[str, Any]:
    """The full configuration of ``type_name``: COMMON < TYPE_DEFAULTS < plugin dict < ``arch`` override."""
    cfg = merge(merge(COMMON, TYPE_DEFAULTS.get(type_name, {})), plugin_cfg or {})
    if arch:
        cfg["architecture"] = arch
    if classes is not None:
        cfg["classes"] = {int(k): str(v) for k, v in classes.items()}
    missing = [k for k in ("channels", "branches", "target_length", "classes", "success_classes") if k not in cfg]
    if missing:
        raise ValueError(f"validator configuration of {type_name!r} lacks {missing}")
    if cfg["architecture"] not in ARCHITECTURES:
        raise ValueError(f"architecture {cfg['architecture']!r} not one of {ARCHITECTURES}")
    stray = [c for b in cfg["branches"] for c in b if c not in cfg["channels"]]
    if stray:
        raise ValueError(f"branches of {type_name!r} name channels {stray} that are not in channels")
    return cfg


def preprocess_config(cfg: dict[str, Any]) -> PreprocessConfig:
    pc = {k: cfg[k] for k in ("channels", "target_length", "transient_isolation", "transient_channel",
                              "transient_length", "cutoff_hz", "negate_fz", "delta_frame") if k in cfg}
    unscaled = not cfg.get("scaling")
    pc["gains"] = {c: g for c, g in cfg.get("gains", {}).items() if c in cfg["channels"]} if unscaled else {}
    return PreprocessConfig.from_dict(pc)


def scaleogram_channels(cfg: dict[str, Any]) -> list[str]:
    """Channels that get a scaleogram (force and torque only: the paper does not transform delta pose)."""
    return [c for c in cfg["channels"] if c in FORCES + TORQUES]


def branch_specs(cfg: dict[str, Any]) -> list[BranchSpec]:
    """The branches of the configured architecture, channel names resolved to indices."""
    ch = list(cfg["channels"])
    sch = scaleogram_channels(cfg)
    conv = tuple(tuple(l) for l in cfg["conv"])
    conv2d = tuple((l[0], tuple(l[1]), tuple(l[2])) for l in cfg["conv2d"])
    pooling = {"global_pool": str(cfg.get("global_pool", "max")), "batch_norm": bool(cfg.get("batch_norm", False))}

    def b1(names):
        return BranchSpec("1d", tuple(ch.index(n) for n in names), conv, **pooling)

    def b2(names):
        return BranchSpec("2d", tuple(sch.index(n) for n in names), conv2d, global_pool=pooling["global_pool"],
                          batch_norm=bool(cfg.get("batch_norm_2d", False)))

    arch = cfg["architecture"]
    if arch == "ff":
        return [BranchSpec("dense", tuple(range(len(ch))), tuple((u,) for u in cfg["ff_dense"]),
                           int(cfg["ff_pool"]))]
    if arch == "1d":
        return [b1(b) for b in cfg["branches"]]
    groups2d = [[c for c in b if c in sch] for b in cfg["branches"]]
    groups2d = [g for g in groups2d if g]
    if not sch:
        raise ValueError("2d and hybrid models need force or torque channels")
    if arch == "2d":
        return [b2(g) for g in groups2d]
    layout = cfg.get("hybrid", "specific")
    if layout == "all":
        return [b1(ch), b2(sch)]
    if layout == "unit":
        units = [[c for c in ch if c in u] for u in (FORCES, TORQUES, DELTAS, ROTATIONS)]
        return [b1(u) for u in units if u] + [b2(u) for u in units[:2] if u and u[0] in sch]
    if layout == "specific":
        return [b1(b) for b in cfg["branches"]] + [b2(g) for g in groups2d]
    raise ValueError(f"hybrid layout {layout!r} not one of {HYBRID_LAYOUTS}")
