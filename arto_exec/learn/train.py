"""Training: 60/20/20 stratified split, class-weighted cross-entropy, safe augmentation, early stopping on the
validation loss, then temperature scaling, out-of-distribution statistics and thresholds on the validation split.
Seeded end to end: the same data, configuration and seed give bit-identical weights.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

import numpy as np
import torch
from torch import nn

from .. import __version__
from ..recording import Recording
from ..signals.augment import augment
from ..signals.pipeline import UnusableRecording, check_recording
from ..signals.scaling import StandardScaler
from .calibration import expected_calibration_error, fit_temperature, logits_of, nll, softmax
from .config import branch_specs, merge, preprocess_config, resolve
from .dataset import commanded_class, prepare, scaleogram_stack, stratified_split, tensors
from .metrics import evaluation
from .model_io import TrainedModel
from .nets import BranchNet, init_weights
from .ood import Mahalanobis, input_summary
from .policy import UNKNOWN_COMMAND, choose_thresholds, decide, resolve_commanded


def _augment_batch(xb: np.ndarray, aug: dict[str, Any], noise: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    out = xb.copy()
    p = float(aug.get("probability", 0.0))
    for i in range(len(out)):
        if rng.random() < p:
            out[i] = augment(out[i], rng, dilation=float(aug["dilation"]), shift=int(aug["shift"]),
                             noise_std=noise * float(aug["noise"]))
    return out


SELECTION = ("loss", "calibrated_nll")  # what early stopping keeps the best epoch by
LR_SCHEDULES = ("constant", "cosine")


def _usable(rec: Recording) -> bool:
    try:
        check_recording(rec)
    except UnusableRecording:
        return False
    return True


def fit_network(net: BranchNet, X: np.ndarray, S: np.ndarray | None, y: np.ndarray, Xv: np.ndarray,
                Sv: np.ndarray | None, yv: np.ndarray, train_cfg: dict[str, Any], aug: dict[str, Any] | None,
                noise: np.ndarray, seed: int, log: Callable[[str], None] = lambda s: None,
                sample_weight: np.ndarray | None = None) -> dict[str, Any]:
    """Adam on class-weighted cross-entropy (times ``sample_weight`` per training recording); keeps the weights of
    the epoch with the lowest validation loss."""
    counts = np.bincount(y, minlength=net.out.out_features).astype(float)
    weights = np.where(counts > 0, counts.sum() / np.maximum(counts, 1) / np.count_nonzero(counts), 0.0)
    cw = torch.as_tensor(weights, dtype=torch.float32)
    loss_fn = nn.CrossEntropyLoss(weight=cw)
    per_sample = nn.CrossEntropyLoss(weight=cw, reduction="none")
    sw = torch.as_tensor(np.ones(len(y)) if sample_weight is None else sample_weight, dtype=torch.float32)
    opt = torch.optim.Adam(net.parameters(), lr=float(train_cfg["lr"]), weight_decay=float(train_cfg["weight_decay"]))
    rng = np.random.default_rng([seed, 1])
    xv, sv = tensors(Xv, Sv)
    yv_t = torch.as_tensor(yv)
    best, best_state, best_epoch, stale = float("inf"), None, -1, 0
    batch = int(train_cfg["batch"])
    select = str(train_cfg.get("select", "loss"))
    if select not in SELECTION:
        raise ValueError(f"training.select {select!r} not one of {SELECTION}")
    history = []
    epochs = int(train_cfg["epochs"])
    schedule = str(train_cfg.get("lr_schedule", "constant"))
    if schedule not in LR_SCHEDULES:
        raise ValueError(f"training.lr_schedule {schedule!r} not one of {LR_SCHEDULES}")
    for epoch in range(epochs):
        if schedule == "cosine":  # anneal to zero over the epoch budget: the late epochs settle instead of jumping
            for g in opt.param_groups:
                g["lr"] = float(train_cfg["lr"]) * 0.5 * (1.0 + math.cos(math.pi * epoch / epochs))
        net.train()
        order = rng.permutation(len(X))
        total = 0.0
        for i in range(0, len(order), batch):
            idx = order[i:i + batch]
            xb = X[idx] if S is not None or not aug else _augment_batch(X[idx], aug, noise, rng)
            xt, st = tensors(xb, None if S is None else S[idx])
            opt.zero_grad()
            yb = torch.as_tensor(y[idx])
            w = sw[idx] * cw[yb]  # the weighted mean, as CrossEntropyLoss(weight=...) takes it
            loss = (per_sample(net(xt, st), yb) * sw[idx]).sum() / w.sum()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        net.eval()
        with torch.no_grad():
            lv = net(xv, sv)
            vl = float(loss_fn(lv, yv_t))
        # "calibrated_nll": the validation NLL at its best temperature, which is how the model will be used; the
        # raw loss also punishes confidence that temperature scaling takes away, and stops a sharpening model early
        crit = vl if select == "loss" else nll(lv.numpy(), yv, fit_temperature(lv.numpy(), yv))
        history.append((total / len(X), vl))
        if crit < best - 1e-5:
            best, best_epoch, stale = crit, epoch, 0
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        else:
            stale += 1
        log(f"epoch {epoch + 1}: train loss {total / len(X):.4f}, validation loss {vl:.4f}, criterion {crit:.4f}")
        if stale >= int(train_cfg["patience"]):
            break
    if best_state is not None:
        net.load_state_dict(best_state)
    net.eval()
    return {"epochs_run": len(history), "best_epoch": best_epoch + 1, "selection": select,
            "best_validation_criterion": best}


def at_risk_weights(labels: np.ndarray, commanded: np.ndarray, cfg: dict[str, Any]) -> tuple[np.ndarray, int]:
    """Loss weight per recording: ``training.false_pass_weight`` where a PASS would be wrong (the true class is not
    the commanded success), 1 elsewhere. A wrong PASS costs more than a wrong FAIL, and the training says so."""
    w = float(cfg["training"].get("false_pass_weight", 1.0))
    success = [int(c) for c in cfg["success_classes"]]
    unknown = commanded == UNKNOWN_COMMAND
    risk = np.where(unknown, ~np.isin(labels, success), labels != commanded)
    return np.where(risk, w, 1.0), int(risk.sum())


def train(type_name: str, recs: list[Recording], *, plugin_cfg: dict[str, Any] | None, classes: dict[int, str],
          arch: str | None = None, seed: int = 0, data_description: dict[str, Any] | None = None,
          threads: int = 2, log: Callable[[str], None] = lambda s: None,
          overrides: dict[str, Any] | None = None, ctype: Any = None) -> tuple[TrainedModel, dict[str, Any]]:
    """Train a validator for ``type_name`` on labelled recordings; returns the model and a training summary.
    ``ctype`` (the component-type plugin) tells the commanded success of recordings whose type has several."""
    t_start = time.perf_counter()
    cfg = resolve(type_name, merge(plugin_cfg or {}, overrides or {}), classes, arch)
    pcfg = preprocess_config(cfg)
    n_classes = max(cfg["classes"]) + 1
    n_given = len(recs)
    recs = [r for r in recs if _usable(r)]  # the validator refuses these at inference too (abstains)
    labels = np.array([r.label for r in recs], dtype=int)
    bad = sorted(set(labels.tolist()) - set(cfg["classes"]))
    if bad:
        raise ValueError(f"labels {bad} are not classes of {type_name}: {cfg['classes']}")
    commanded = np.array([commanded_class(r, cfg["success_classes"], ctype) for r in recs])
    X, preps = prepare(recs, pcfg, seed)
    tr, va, te = stratified_split(labels, seed)
    scaler = StandardScaler.fit(X[tr]) if cfg.get("scaling") == "standard" else StandardScaler.identity(X.shape[1])
    Xs = scaler.transform(X).astype(np.float32)
    S = scaleogram_stack(X, cfg)
    noise = np.median(np.stack([p.noise_std for p in preps]), axis=0) / scaler.std
    t_prep = time.perf_counter() - t_start

    specs = branch_specs(cfg)
    prev_threads = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)  # dropout masks draw from the global generator; forked so nothing leaks
            net = BranchNet(specs, cfg["target_length"], n_classes, dense=tuple(cfg["dense"]),
                            dropout=float(cfg["dropout"]), scales=int(cfg["scales"]), time_pool=int(cfg["time_pool"]))
            init_weights(net, torch.Generator().manual_seed(seed))
            sub = (lambda a, i: None if a is None else a[i])
            fit = fit_network(net, Xs[tr], sub(S, tr), labels[tr], Xs[va], sub(S, va), labels[va], cfg["training"],
                              cfg.get("augmentation"), noise.astype(np.float32), seed, log,
                              sample_weight=at_risk_weights(labels[tr], commanded[tr], cfg)[0])
    finally:
        torch.set_num_threads(prev_threads)
    t_fit = time.perf_counter() - t_start - t_prep

    xall, sall = tensors(Xs, S)
    logits, feats = logits_of(net, xall, sall)
    T = fit_temperature(logits[va], labels[va])
    probs = softmax(logits, T)
    ood_f = Mahalanobis.fit(feats[tr], labels[tr])
    ood_i = Mahalanobis.fit(input_summary(Xs[tr]))
    fd, idist = ood_f.distance(feats), ood_i.distance(input_summary(Xs))
    thresholds = choose_thresholds(probs[va], labels[va], commanded[va], fd[va], idist[va], cfg["thresholds"],
                                   cfg["success_classes"])

    raw = probs.argmax(axis=1)
    cmd = resolve_commanded(commanded, labels, raw, cfg["success_classes"])
    pred, _ = decide(probs[te], fd[te], idist[te], cmd[te], thresholds)
    test = evaluation(labels[te], pred, raw[te], cmd[te], n_classes)
    calib = {"temperature": T, "nll_before": nll(logits[va], labels[va]), "nll_after": nll(logits[va], labels[va], T),
             "ece_before": expected_calibration_error(softmax(logits[va]), labels[va]),
             "ece_after": expected_calibration_error(probs[va], labels[va])}
    metrics = {"split": "internal test (20 %)", **test, "calibration": calib}
    timings = {"preprocess_s": t_prep, "fit_s": t_fit, "total_s": time.perf_counter() - t_start}
    extra = {
        "version": __version__,
        "metrics": metrics,
        "training": {"seed": seed, "split": {"train": len(tr), "validation": len(va), "test": len(te)},
                     "class_counts": np.bincount(labels, minlength=n_classes).tolist(),
                     "unusable_skipped": n_given - len(recs), **fit,
                     "timings": timings, "threads": threads},
        "training_data": data_description or {},
        "preprocessing": pcfg.to_dict(),
    }
    model = TrainedModel(type_name, cfg, specs, net, scaler, T, ood_f, ood_i, thresholds, extra)
    return model, {"metrics": metrics, "timings": timings, "fit": fit, "parameters": net.parameter_count()}
