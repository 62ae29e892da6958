"""``arto-exec train`` / ``evaluate`` / ``validate``."""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, InputProblem
from ..recording import Recording
from ..runinfo import EXIT_FAIL, EXIT_OK, Outcome
from .config import ARCHITECTURES


def register(sub: Any) -> None:
    p = sub.add_parser("train", help="train a component type's validator on simulated recordings")
    p.add_argument("--component", required=True, metavar="TYPE")
    p.add_argument("--data", required=True, help="folder of labelled .npz recordings (arto-exec simulate)")
    p.add_argument("--out", help="model folder to write (e.g. models/button)")
    p.add_argument("--arch", choices=ARCHITECTURES, help="network family (default: the type's configuration)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--set", action="append", default=[], metavar="KEY=JSON",
                   help="override a validator configuration key for this training (recorded in the model), "
                        "e.g. --set 'conv=[[16,40,10],[32,20,5]]' --set training.epochs=60")
    p.add_argument("--analyze", action="store_true",
                   help="propose channels and branch groups from the data (PCA, energy, correlation) and report them")
    p.add_argument("--json", action="store_true")
    p.add_argument("-v", "--verbose", action="store_true", help="print the loss of every epoch")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("evaluate", help="measure a validator on labelled recordings (F1, false passes, abstentions)")
    p.add_argument("--component", required=True, metavar="TYPE")
    p.add_argument("--data", required=True)
    p.add_argument("--model", help="model folder (default: the shipped one)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("validate", help="classify recordings (.npz, or ARTO CSV) with a component type's validator")
    p.add_argument("--component", required=True, metavar="TYPE")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--model", help="model folder (default: the shipped one)")
    p.add_argument("--expected", type=int, help="the commanded success class (default: from the recording or type)")
    p.add_argument("--evidence", help="write the Grad-CAM evidence figures into this folder")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_validate)


def _component_type(name: str) -> Any:
    from ..plugins import get_plugins

    types = get_plugins().component_types
    if name not in types:
        raise InputError(InputProblem("(command line)", 0, 0, "--component",
                                      f"unknown component type {name!r}; installed: {', '.join(sorted(types))}"))
    return types[name]


def _validator(ct: Any, model: str | None) -> Any:
    from .plugin import validator_for
    from .validator import AbstainingValidator

    if model is not None and not Path(model).is_dir():
        raise InputError(InputProblem(model, 0, 0, "--model", "model folder not found"))
    v = validator_for(ct.name, model)
    if isinstance(v, AbstainingValidator) and model is not None:
        raise InputError(InputProblem(model, 0, 0, "--model", v.reason))
    return v


def cmd_train(args: argparse.Namespace) -> int:
    from .config import preprocess_config, resolve
    from .dataset import load_folder, prepare
    from .provenance import read_provenance
    from .train import train

    ct = _component_type(args.component)
    items = load_folder(Path(args.data), ct.name)
    recs = [r for _, r in items]
    out: dict[str, Any] = {"component": ct.name, "recordings": len(recs)}
    if args.analyze:
        from ..signals.analysis import analyze
        from ..signals.pipeline import CHANNELS

        cfg = resolve(ct.name, {**ct.validator, "channels": list(CHANNELS), "branches": [list(CHANNELS)]}, ct.classes)
        X, _ = prepare(recs, preprocess_config(cfg), args.seed)
        out["analysis"] = analyze(X, list(CHANNELS))
        out["analysis"]["declared_channels"] = list(ct.validator.get("channels", []))
        out["analysis"]["declared_branches"] = [list(b) for b in ct.validator.get("branches", [])]
        if not args.out:
            _print(out, args.json, _analysis_text)
            return EXIT_OK
    if not args.out:
        raise InputError(InputProblem("(command line)", 0, 0, "--out", "needed to train (or use --analyze alone)"))
    seeds = sorted({r.meta.get("seed") for r in recs if r.meta.get("seed") is not None})
    desc = {"folder": str(Path(args.data)), "recordings": len(recs), "source": sorted(
        {str(r.meta.get("backend", r.meta.get("source", "unknown"))) for r in recs}),
        "simulation_seeds": seeds[:3] + (["..."] if len(seeds) > 3 else []),
        "label_counts": {str(k): int(n) for k, n in sorted(Counter(r.label for r in recs).items())}}
    prov = read_provenance(Path(args.data))
    if prov is not None:  # written by arto_exec.learn.reproduce: the simulate command and the simulator's sha256
        desc["provenance"] = prov
    log = (lambda s: print(s, file=sys.stderr)) if args.verbose else (lambda s: None)
    model, summary = train(ct.name, recs, plugin_cfg=ct.validator, classes=ct.classes, arch=args.arch,
                           seed=args.seed, data_description=desc, threads=args.threads, log=log, ctype=ct,
                           overrides=parse_overrides(args.set))
    model.save(Path(args.out))
    out.update({"model": str(args.out), "sha256": model.sha256, "parameters": summary["parameters"],
                "timings": summary["timings"], "epochs": summary["fit"], "thresholds": model.thresholds,
                "metrics": {k: v for k, v in summary["metrics"].items() if not k.endswith("_accepted")}})
    _print(out, args.json, _train_text)
    return EXIT_OK


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``KEY=JSON`` pairs (dots reach into nested keys: ``training.epochs=60``) -> a nested override dict."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        try:
            if not sep or not key:
                raise ValueError("expected KEY=JSON")
            value = json.loads(raw)
        except (ValueError, json.JSONDecodeError) as exc:
            raise InputError(InputProblem("(command line)", 0, 0, "--set", f"{item!r}: {exc}")) from None
        node = out
        *parents, leaf = key.split(".")
        for k in parents:
            node = node.setdefault(k, {})
        node[leaf] = value
    return out


def evaluate_folder(validator: Any, items: list[tuple[Path, Recording]], ctype: Any = None) -> dict[str, Any]:
    from .dataset import commanded_class
    from .metrics import evaluation
    from .policy import resolve_commanded

    recs = [r for _, r in items]
    success = validator.success
    cmd = np.array([commanded_class(r, success, ctype) for r in recs])
    res = validator.analyse(recs, cmd.tolist())
    y = np.array([r.label for r in recs])
    pred = np.array([a.predicted for a in res])
    raw = np.array([a.raw for a in res])
    n_classes = max(validator.model.classes) + 1
    commanded = resolve_commanded(cmd, y, raw, success)
    out = evaluation(y, pred, raw, commanded, n_classes)
    reasons: dict[str, int] = {}
    for a in res:
        if a.reason:
            key = a.reason.split(":")[0] if a.reason.startswith("out of") else a.reason.split(" ")[0]
            reasons[key] = reasons.get(key, 0) + 1
    out["abstentions_by_reason"] = reasons
    out["with_program_evidence"] = with_program_evidence(recs, y, pred, commanded)
    out["model"] = validator.provenance()
    return out


def with_program_evidence(recs: list[Recording], y: np.ndarray, pred: np.ndarray, commanded: np.ndarray
                          ) -> dict[str, Any]:
    """The verdicts as ``arto-exec run`` gives them: a recording whose actuation program reported a failure by its
    own sensors (``notes.failure`` / ``notes.untested``) is never passed (the sequencer's rule; every recording here
    was commanded to succeed). ``flagged_successes``: recordings the
    program flagged although the action succeeded (they become INCONCLUSIVE at run time)."""
    from ..runinfo import program_failure
    from .metrics import ABSTAIN, false_passes

    flagged = np.array([program_failure(r) is not None for r in recs], dtype=bool)
    final = np.where(flagged & ((pred == commanded) | (pred == ABSTAIN)), ABSTAIN, pred)
    fp, at_risk = false_passes(y, final, commanded)
    n = len(y)
    return {"flagged": int(flagged.sum()), "flagged_successes": int(np.sum(flagged & (y == commanded))),
            "false_pass_rate": fp / at_risk if at_risk else 0.0, "false_pass_count": fp,
            "inconclusive_rate": float(np.mean(final == ABSTAIN)) if n else 0.0}


def cmd_evaluate(args: argparse.Namespace) -> int:
    from .dataset import load_folder

    ct = _component_type(args.component)
    v = _validator(ct, args.model)
    if not hasattr(v, "analyse"):
        raise InputError(InputProblem("(command line)", 0, 0, "--model", v.reason))
    out = evaluate_folder(v, load_folder(Path(args.data), ct.name), ct)
    _print(out, args.json, _eval_text)
    return EXIT_OK


def read_recording(path: Path) -> Recording:
    if path.suffix.lower() == ".csv":
        from ..arto_csv import read_arto_csv

        return read_arto_csv(path)
    if path.suffix.lower() != ".npz":
        raise InputError(InputProblem(str(path), 0, 0, "(file)", "expected a .npz recording or an ARTO .csv"))
    try:
        return Recording.load(path)
    except Exception as exc:
        raise InputError(InputProblem(str(path), 0, 0, "(recording)", f"cannot read: {exc}")) from None


def cmd_validate(args: argparse.Namespace) -> int:
    from ..runinfo import program_failure
    from .dataset import commanded_class
    from .policy import UNKNOWN_COMMAND

    ct = _component_type(args.component)
    v = _validator(ct, args.model)
    paths = [Path(f) for f in args.files]
    missing = [InputProblem(str(p), 0, 0, "(file)", "file not found") for p in paths if not p.is_file()]
    if missing:
        raise InputError(missing)
    rows = []
    success = getattr(v, "success", None) or []
    for p in paths:
        rec = read_recording(p)
        expected = args.expected if args.expected is not None else (
            commanded_class(rec, success, ct) if success else UNKNOWN_COMMAND)
        verdict = v.validate(rec, expected_class=None if expected == UNKNOWN_COMMAND else expected,
                             evidence_dir=Path(args.evidence) if args.evidence else None)
        if verdict.abstain_reason is not None or verdict.class_index is None:
            outcome = Outcome.INCONCLUSIVE
        elif expected == UNKNOWN_COMMAND:
            outcome = Outcome.PASS if verdict.class_index in success else Outcome.FAIL
        else:
            outcome = Outcome.PASS if verdict.class_index == expected else Outcome.FAIL
        # a failure class given with --expected is a negative test: a program-reported failure supports it
        failure = program_failure(rec, negative_test=expected != UNKNOWN_COMMAND and expected not in success)
        reason = verdict.abstain_reason
        if failure and outcome is not Outcome.FAIL:  # as in a run: the program's own evidence is never passed
            outcome, reason = Outcome.INCONCLUSIVE, f"actuation program: {failure}"
        rows.append({"file": str(p), "class_index": verdict.class_index, "class_label": verdict.class_label,
                     "outcome": outcome.value, "confidence": verdict.confidence,
                     "expected_class": None if expected == UNKNOWN_COMMAND else expected,
                     "label": rec.label, "abstain_reason": reason, "program_failure": failure,
                     "network_class": verdict.evidence.get("network_class"),
                     "figure": verdict.evidence.get("figure"),
                     "plausibility": verdict.evidence.get("plausibility")})
    _print(rows, args.json, _validate_text)
    return EXIT_OK if all(r["outcome"] == "PASS" for r in rows) else EXIT_FAIL


# ---- text output ---------------------------------------------------------------------------------------------
def _print(obj: Any, as_json: bool, text) -> None:
    print(json.dumps(obj, indent=2, default=float) if as_json else text(obj))


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _eval_text(o: dict[str, Any]) -> str:
    accepted = f" (accepted only: {_pct(o['macro_f1_accepted'])})" if "macro_f1_accepted" in o else ""
    lines = [f"recordings: {o['n']}", f"macro F1: {_pct(o['macro_f1'])}{accepted}",
             f"false-pass rate: {_pct(o['false_pass_rate'])} ({o['false_pass_count']} of {o['pass_would_be_wrong']}; "
             f"without abstention {_pct(o['false_pass_rate_without_abstention'])})",
             f"inconclusive: {_pct(o['inconclusive_rate'])} {o.get('abstentions_by_reason', '')}",
             "per-class F1: " + ", ".join(f"{k}: {_pct(f)}" for k, f in enumerate(o["per_class_f1"])),
             "confusion matrix (rows true, columns predicted):"]
    lines += ["  " + " ".join(f"{c:5d}" for c in row) for row in o["confusion_matrix"]]
    return "\n".join(lines)


def _train_text(o: dict[str, Any]) -> str:
    lines = [f"{o['component']}: {o['recordings']} recordings"]
    if "analysis" in o:
        lines.append(_analysis_text(o))
    if "model" in o:
        lines += [f"model: {o['model']} ({o['parameters']} parameters, sha256 {o['sha256'][:12]}...)",
                  f"time: {o['timings']['total_s']:.1f} s ({o['epochs']['epochs_run']} epochs)",
                  "internal test split:", _eval_text(o["metrics"])]
    return "\n".join(lines)


def _analysis_text(o: dict[str, Any]) -> str:
    a = o["analysis"]
    return "\n".join([
        "energy ranking: " + ", ".join(f"{n} {_pct(s)}" for n, s in a["energy_ranking"]),
        "PCA channel share: " + ", ".join(f"{n} {_pct(s)}" for n, s in a["pca"]["channel_share"]),
        f"proposed channels: {a['proposed_channels']}", f"proposed branches: {a['proposed_branches']}",
        f"declared by the plugin: {a['declared_channels']} / {a['declared_branches']}"])


def _validate_text(rows: list[dict[str, Any]]) -> str:
    out = []
    for r in rows:
        what = r["abstain_reason"] if r["outcome"] == "INCONCLUSIVE" else f"class {r['class_index']} {r['class_label']}"
        out.append(f"{r['outcome']:12s} {r['file']}: {what} (confidence {r['confidence']:.3f})")
    return "\n".join(out)
