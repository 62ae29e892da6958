"""Validator benchmark (JSON on stdout): latency, forward time, training time, and a MiniRocket baseline.

    .venv/bin/python benchmarks/validation.py --data-root /tmp/arto_data [--types button,knob] [--train]
    .venv/bin/python benchmarks/validation.py --synthetic          # no simulator data: the tests' toy buttons

``--data-root`` holds ``<type>/train`` and ``<type>/test`` folders of ``.npz`` recordings (see docs/validators.md).
Per type: per-recording latency of preprocess + inference + Grad-CAM on one thread (median, p99; no PNG), the
network forward alone, with ``--train`` the training time on this machine (2 threads), and MiniRocket (aeon) on
the same preprocessed inputs: F1 and latency beside the CNN's. aeon is benchmark-only and runs in its own
interpreter (``--minirocket-python``, default ``$ARTO_MINIROCKET_PYTHON``): installing it into the project venv
would downgrade numpy.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arto_exec.learn.dataset import load_folder, prepare  # noqa: E402
from arto_exec.learn.metrics import confusion_matrix, macro_f1  # noqa: E402
from arto_exec.learn.plugin import validator_for  # noqa: E402
from arto_exec.learn.reproduce import TUNING  # noqa: E402
from arto_exec.learn.train import train  # noqa: E402
from arto_exec.learn.validator import ModelValidator  # noqa: E402
from arto_exec.plugins import get_plugins  # noqa: E402
from arto_exec.signals.pipeline import UnusableRecording, check_recording  # noqa: E402

MINIROCKET_SCRIPT = r"""
import json, sys, time
import numpy as np
from aeon.classification.convolution_based import MiniRocketClassifier
d = np.load(sys.argv[1])
t0 = time.perf_counter()
clf = MiniRocketClassifier(random_state=0, n_jobs=int(sys.argv[2]))
clf.fit(d["Xtr"], d["ytr"])
fit_s = time.perf_counter() - t0
pred = clf.predict(d["Xte"])
lat = []
for i in range(min(50, len(d["Xte"]))):
    t = time.perf_counter(); clf.predict(d["Xte"][i:i + 1]); lat.append(time.perf_counter() - t)
import aeon
print(json.dumps({"pred": pred.astype(int).tolist(), "fit_s": fit_s, "latency_s": lat, "aeon": aeon.__version__}))
"""


def usable(recs: list) -> list:
    out = []
    for r in recs:
        try:
            check_recording(r)
        except UnusableRecording:
            continue
        out.append(r)
    return out


def _stats(samples: list[float]) -> dict[str, float]:
    a = np.array(samples) * 1e3
    return {"median_ms": float(np.median(a)), "p99_ms": float(np.quantile(a, 0.99)), "n": len(a)}


def latency(v: ModelValidator, recs, n: int) -> dict:
    torch.set_num_threads(1)
    lat, fwd = [], []
    for r in recs[:n]:
        t0 = time.perf_counter()
        v.validate(r, expected_class=int(v.success[0]))
        lat.append(time.perf_counter() - t0)
    X, _ = prepare(recs[:n], v.pcfg)
    xt = torch.as_tensor(v.model.scaler.transform(X), dtype=torch.float32)
    with torch.no_grad():
        for i in range(len(xt)):
            t0 = time.perf_counter()
            v.model.net(xt[i:i + 1])
            fwd.append(time.perf_counter() - t0)
    return {"preprocess_inference_gradcam": _stats(lat), "forward_only": _stats(fwd)}


def minirocket(python: str | None, v: ModelValidator, train_recs, test_recs) -> dict:
    if not python:
        return {"available": False, "reason": "no interpreter with aeon given (--minirocket-python or "
                "ARTO_MINIROCKET_PYTHON); aeon 1.6 would downgrade the project's numpy, so it is not in the venv"}
    Xtr, _ = prepare(train_recs, v.pcfg)
    Xte, _ = prepare(test_recs, v.pcfg)
    ytr = np.array([r.label for r in train_recs])
    yte = np.array([r.label for r in test_recs])
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "data.npz"
        np.savez(f, Xtr=v.model.scaler.transform(Xtr), ytr=ytr, Xte=v.model.scaler.transform(Xte))
        p = subprocess.run([python, "-c", MINIROCKET_SCRIPT, str(f), "2"], capture_output=True, text=True)
    if p.returncode != 0:
        return {"available": False, "reason": p.stderr.strip().splitlines()[-1] if p.stderr else "failed"}
    out = json.loads(p.stdout.strip().splitlines()[-1])
    n_classes = max(v.model.classes) + 1
    return {"available": True, "aeon": out["aeon"], "fit_s": out["fit_s"],
            "macro_f1": macro_f1(confusion_matrix(yte, out["pred"], n_classes)),
            "latency": _stats(out["latency_s"])}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data-root", type=Path)
    ap.add_argument("--synthetic", action="store_true")
    ap.add_argument("--types", default="button,switch,knob,flap,ldg,speedbrake")
    ap.add_argument("--models", type=Path, help="models root (default: the shipped models/)")
    ap.add_argument("--train", action="store_true", help="also time a training run per type (2 threads)")
    ap.add_argument("--latency-n", type=int, default=200)
    ap.add_argument("--minirocket-python", default=os.environ.get("ARTO_MINIROCKET_PYTHON"))
    args = ap.parse_args()
    plugins = get_plugins()
    result: dict = {"machine": {"cpus": os.cpu_count(), "torch": torch.__version__}, "types": {}}
    tmp = None
    if args.synthetic:
        sys.path.insert(0, str(REPO / "tests"))
        from test_learn_synth import button, data_set

        tmp = tempfile.TemporaryDirectory()
        root = Path(tmp.name)
        for split, seed, n in (("train", 1, 600), ("test", 2, 300)):
            for i, r in enumerate(data_set(button, [0, 1] * (n // 2), seed)):
                r.save(root / "button" / split / f"{i:04d}.npz")
        args.data_root, args.types = root, "button"
        result["data"] = "synthetic toy buttons from tests/test_learn_synth.py (not the simulator)"
    if args.data_root is None:
        ap.error("--data-root or --synthetic")
    for name in args.types.split(","):
        ct = plugins.component_types[name]
        tr_dir, te_dir = args.data_root / name / "train", args.data_root / name / "test"
        if not te_dir.is_dir():
            result["types"][name] = {"skipped": f"no test data in {te_dir}"}
            continue
        train_recs = usable([r for _, r in load_folder(tr_dir, name)] if tr_dir.is_dir() else [])
        test_all = [r for _, r in load_folder(te_dir, name)]
        test_recs = usable(test_all)  # both models see the same recordings (the validator refuses the others)
        entry: dict = {"test_recordings": len(test_recs), "train_recordings": len(train_recs),
                       "test_unusable_left_out": len(test_all) - len(test_recs)}
        v = None
        if args.train or args.synthetic:
            t0 = time.perf_counter()
            model, summary = train(name, train_recs, plugin_cfg=ct.validator, classes=ct.classes, threads=2,
                                   ctype=ct, overrides=None if args.synthetic else TUNING.get(name))
            entry["training"] = {"wall_s": time.perf_counter() - t0, **summary["timings"],
                                 "epochs": summary["fit"]["epochs_run"], "parameters": summary["parameters"]}
            v = ModelValidator(model)
        if v is None:
            v = validator_for(name, (args.models / name) if args.models else None)
            if not isinstance(v, ModelValidator):
                entry["skipped"] = v.reason
                result["types"][name] = entry
                continue
        entry["latency"] = latency(v, test_recs, args.latency_n)
        torch.set_num_threads(2)
        res = v.analyse(test_recs, [int(v.success[0]) if len(v.success) == 1 else -2] * len(test_recs))
        y = np.array([r.label for r in test_recs])
        cnn_f1 = macro_f1(confusion_matrix(y, [a.raw for a in res], max(v.model.classes) + 1))
        entry["cnn"] = {"macro_f1": cnn_f1, "parameters": v.model.net.parameter_count()}
        if train_recs:
            mr = minirocket(args.minirocket_python, v, train_recs, test_recs)
            entry["minirocket"] = mr
            if mr.get("available"):
                entry["ratios"] = {
                    "f1_cnn_over_minirocket": cnn_f1 / mr["macro_f1"] if mr["macro_f1"] else None,
                    "latency_minirocket_over_cnn": mr["latency"]["median_ms"]
                    / entry["latency"]["preprocess_inference_gradcam"]["median_ms"]}
        result["types"][name] = entry
    print(json.dumps(result, indent=2))
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
