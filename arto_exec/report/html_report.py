"""The HTML report: one self-contained file a person can mail (inline CSS, images as data URIs, no script).

A Content-Security-Policy forbids every fetch and every script, so opening the file can neither phone home nor
run anything; every text from the record is escaped. Images are embedded only when they are files of the run
folder (named in the record's ``evidence_files``) whose content is really PNG, JPEG or SVG.
"""

from __future__ import annotations

import base64
import json
import zipfile
from html import escape
from pathlib import Path
from typing import Any, Iterable

from ..recording import Recording
from .record_schema import STEP_OUTCOMES
from .safepath import UnsafePath, resolve_inside, safe_name

CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
_IMAGE_TYPES = ((b"\x89PNG\r\n\x1a\n", "image/png"), (b"\xff\xd8\xff", "image/jpeg"))
_SIM_BACKENDS = {"sim"}

CSS = """
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;color:#1d2430;margin:0;background:#f4f6f9}
main{max-width:1100px;margin:0 auto;padding:0 20px 40px}
header.banner{padding:18px 24px;color:#fff}
header.banner h1{margin:4px 0 2px;font-size:22px}
header.banner p{margin:0;opacity:.9}
.verdict{font-size:30px;font-weight:800;letter-spacing:.04em}
.o-PASS{background:#1f7a3a}.o-FAIL{background:#b42318}.o-INCONCLUSIVE{background:#b7791f}
.o-ERROR{background:#6b21a8}.o-SKIPPED{background:#667085}.o-INCOMPLETE{background:#7a2e0e}
.o-NOT-COVERED{background:#98a2b3}
.badge{display:inline-block;white-space:nowrap;padding:1px 8px;border-radius:10px;color:#fff;font-weight:700;
font-size:12px}
.alert{margin:16px 0;padding:12px 16px;border-left:6px solid #b42318;background:#fff1f0}
.alert.sim{border-color:#1849a9;background:#eff4ff}
.alert.warn{border-color:#b7791f;background:#fffaeb}
section{background:#fff;margin:18px 0;padding:14px 20px;border-radius:6px;box-shadow:0 1px 2px rgba(0,0,0,.08)}
h2{font-size:18px;margin:4px 0 10px}
h3{font-size:16px;margin:0 0 8px}
table{border-collapse:collapse;width:100%;font-size:13px}
th,td{text-align:left;padding:5px 8px;border-bottom:1px solid #e4e7ec;vertical-align:top;overflow-wrap:break-word}
th{background:#f9fafb;font-weight:600}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.counts td{font-size:16px;font-weight:700}
article.step{border-top:1px solid #e4e7ec;padding:14px 0}
dl{display:grid;grid-template-columns:200px 1fr;gap:3px 12px;margin:0 0 10px}
dt{color:#475467}dd{margin:0;overflow-wrap:anywhere}
figure{margin:8px 0}figure img{max-width:100%;border:1px solid #e4e7ec}
figcaption{color:#475467;font-size:12px}
code,.mono{font-family:ui-monospace,SFMono-Regular,Menlo,monospace;font-size:12px;overflow-wrap:anywhere}
pre{background:#f9fafb;padding:8px;overflow:auto;font-size:12px;max-height:320px}
footer{color:#475467;font-size:12px;margin-top:20px}
a{color:#1849a9}
"""


def render_html(record: dict[str, Any], run_dir: Path) -> bytes:
    run_dir = Path(run_dir)
    proc = record.get("procedure", {})
    outcome = record.get("outcome", "INCOMPLETE")
    title = f"{proc.get('id', '')} — {outcome} — arto-exec test report"
    parts = [
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">",
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{escape(title)}</title><style>{CSS}</style></head><body>",
        _banner(record),
        "<main>",
        _alerts(record),
        _summary(record),
        _coverage(record),
        _steps(record, run_dir),
        _provenance(record),
        _footer(record),
        "</main></body></html>\n",
    ]
    return "\n".join(p for p in parts if p).encode("utf-8")


# ---- sections ---------------------------------------------------------------------------------------------------
def _banner(record: dict[str, Any]) -> str:
    proc = record.get("procedure", {})
    outcome = record.get("outcome", "INCOMPLETE")
    when = f"{_t(record.get('started'))} → {_t(record.get('finished'))}"
    return (f'<header class="banner {_cls(outcome)}" id="verdict"><div class="verdict">{escape(outcome)}</div>'
            f"<h1>{escape(proc.get('title') or proc.get('id') or 'procedure')}</h1>"
            f"<p>procedure <b>{escape(proc.get('id', ''))}</b> · run <span class=\"mono\">"
            f"{escape(record.get('run_id', ''))}</span> · {escape(when)} · operator "
            f"{escape(record.get('operator') or '—')}</p></header>")


def _alerts(record: dict[str, Any]) -> str:
    out = []
    if not record.get("complete", False):
        out.append(f'<div class="alert" id="incomplete"><b>INCOMPLETE RUN.</b> '
                   f"{escape(record.get('incomplete_reason') or '')} Steps without a result are reported as "
                   "ERROR (interrupted) or SKIPPED (never started).</div>")
    if record.get("aborted"):
        out.append(f'<div class="alert"><b>Run aborted:</b> {escape(record.get("abort_reason") or "")}</div>')
    station = record.get("station", {})
    if station.get("backend") in _SIM_BACKENDS:
        faults = record.get("faults") or {}
        injected = ", ".join(f"{escape(k)} → {escape(v)}" for k, v in sorted(faults.items())) or "none"
        out.append(f'<div class="alert sim"><b>SIMULATED RUN</b> (seed {escape(str(record.get("seed")))}): the '
                   f"robot and cockpit were simulated; this is not evidence about a physical cockpit. Faults "
                   f"injected: {injected}.</div>")
    problems = record.get("problems") or []
    if problems:
        items = "".join(f"<li>{escape(p)}</li>" for p in problems)
        out.append(f'<div class="alert warn"><b>Found while compiling this record:</b><ul>{items}</ul></div>')
    return "\n".join(out)


def _summary(record: dict[str, Any]) -> str:
    summary = record.get("summary", {})
    total = sum(summary.values())
    head = "".join(f"<th>{o}</th>" for o in STEP_OUTCOMES) + "<th>total</th>"
    cells = "".join(f'<td class="num">{int(summary.get(o, 0))}</td>' for o in STEP_OUTCOMES)
    dur = record.get("duration_s")
    return (f'<section id="summary"><h2>Summary</h2><table class="counts"><tr>{head}</tr>'
            f'<tr>{cells}<td class="num">{total}</td></tr></table>'
            f"<p>Run outcome {_badge(record.get('outcome', ''))}"
            f"{'' if dur is None else f' · duration {dur:.1f} s'}"
            f" · exit code {escape(str(record.get('exit_code')))}</p></section>")


def _coverage(record: dict[str, Any]) -> str:
    rows = []
    for r in record.get("requirements", []):
        steps = ", ".join(f'<a href="#step-{_anchor(s)}">{escape(s)}</a> {_badge(o)}'
                          for s, o in zip(r["steps"], r["outcomes"])) or "—"
        text = escape(r.get("text", "")) + ("" if r.get("declared", True) else " <i>(not declared in the "
                                                                                  "procedure)</i>")
        rows.append(f"<tr><td><b>{escape(r['id'])}</b></td><td>{text}</td><td>{steps}</td>"
                    f"<td>{_badge(r['status'])}</td></tr>")
    untraced = [s["id"] for s in record.get("steps", []) if not s.get("requirement")]
    note = (f"<p>Steps verifying no requirement: {', '.join(escape(s) for s in untraced)}</p>" if untraced else "")
    body = "".join(rows) or '<tr><td colspan="4">The procedure declares no requirements.</td></tr>'
    return (f'<section id="coverage"><h2>Requirement coverage</h2><table><tr><th>requirement</th><th>text</th>'
            f"<th>steps → outcomes</th><th>status</th></tr>{body}</table>{note}</section>")


def _steps(record: dict[str, Any], run_dir: Path) -> str:
    steps = record.get("steps", [])
    rows = []
    for s in steps:
        rows.append(
            f'<tr><td class="num">{s["index"] + 1}</td><td><a href="#step-{_anchor(s["id"])}">{escape(s["id"])}</a>'
            f"</td><td>{escape(s.get('component', ''))}</td><td>{escape(s.get('action', ''))}</td>"
            f"<td>{escape(s.get('requirement') or '—')}</td><td>{_badge(s['outcome'])}</td>"
            f"<td>{escape(_class_text(s))}</td><td class=\"num\">{_pct(s.get('confidence'))}</td>"
            f"<td>{escape(s.get('cause') or '')}</td></tr>")
    table = ("<table><tr><th>#</th><th>step</th><th>component</th><th>action</th><th>requirement</th>"
             "<th>verdict</th><th>class (meaning)</th><th>confidence</th><th>cause</th></tr>"
             + "".join(rows) + "</table>")
    details = "\n".join(_step_detail(s, record, run_dir) for s in steps)
    return f'<section id="steps"><h2>Steps</h2>{table}\n{details}</section>'


def _step_detail(s: dict[str, Any], record: dict[str, Any], run_dir: Path) -> str:
    rec = s.get("recording")
    model = s.get("model") or {}
    facts = [
        ("verdict", _badge(s["outcome"])),
        ("cause", escape(s.get("cause") or "—")),
        ("component", escape(f"{s.get('component', '')} ({s.get('component_type') or 'type unknown'})")),
        ("action", escape(f"{s.get('action', '')} {json.dumps(s.get('args') or {}, sort_keys=True)}")),
        ("requirement", escape(s.get("requirement") or "—")),
        ("expected class", escape("—" if s.get("expected_class") is None else str(s["expected_class"]))),
        ("validator class", escape(_class_text(s) or "—")),
        ("calibrated confidence", _pct(s.get("confidence"))),
        ("abstention", escape(s.get("abstain_reason") or "—")),
        ("attempt", escape(f"{s.get('attempt')} ({len(s.get('attempts') or [])} earlier inconclusive)")),
        ("recording", "—" if not rec else f'<span class="mono">{escape(rec["file"])}</span><br>sha256 '
                                          f'<span class="mono">{escape(rec["sha256"])}</span>'),
        ("model", escape(f"{model.get('type', '')} v{model.get('version')} sha256 {model.get('sha256')}")
         if model else "—"),
        ("times", escape(f"{_t(s.get('started'))} → {_t(s.get('finished'))}")),
    ]
    dl = "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in facts)
    extra = {k: s.get(k) for k in ("timings", "planning", "evidence") if s.get(k)}
    more = (f"<details><summary>timings, planning figures and validator evidence</summary><pre>"
            f"{escape(json.dumps(extra, indent=1, sort_keys=True, default=str))}</pre></details>" if extra else "")
    return (f'<article class="step" id="step-{_anchor(s["id"])}"><h3>{s["index"] + 1}. {escape(s["id"])} '
            f'{_badge(s["outcome"])}</h3><dl>{dl}</dl>{_figures(s, run_dir)}{more}</article>')


def _figures(s: dict[str, Any], run_dir: Path) -> str:
    out = []
    for ref in s.get("evidence_files") or []:
        uri = _image_uri(run_dir, ref["file"])
        if uri:
            out.append(f'<figure class="evidence"><img src="{uri}" alt="Grad-CAM evidence of step '
                       f'{escape(s["id"])}"><figcaption>Validator evidence: model input channels with the '
                       f'Grad-CAM heat map ({escape(ref["file"])})</figcaption></figure>')
    if out:
        return "".join(out)
    rec = s.get("recording")
    if not rec:
        return "<p><i>No recording: the step was not actuated.</i></p>"
    try:
        from .figures import wrench_png

        png = wrench_png(Recording.load(resolve_inside(run_dir, rec["file"])),
                         f"{s['id']}: raw TCP wrench (base frame)")
    except (UnsafePath, OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        return f"<p><i>Raw signals could not be plotted: {escape(str(exc))}</i></p>"
    return (f'<figure class="signals"><img src="data:image/png;base64,{base64.b64encode(png).decode()}" '
            f'alt="raw signals of step {escape(s["id"])}"><figcaption>Raw force/torque signals as recorded '
            f"(the validator gave no figure)</figcaption></figure>")


def _provenance(record: dict[str, Any]) -> str:
    station = _flatten(record.get("station", {}))
    st_rows = "".join(f"<tr><th>{escape(k)}</th><td>{escape(str(v))}</td></tr>" for k, v in station)
    files = []
    for what in ("procedure", "cockpit"):
        info = record.get(what, {})
        copy = (record.get("inputs") or {}).get(what)
        files.append(f"<tr><th>{what}</th><td>{escape(str(info.get('id')))}</td><td>{escape(str(info.get('file')))}"
                     f"</td><td class=\"mono\">{escape(str(info.get('sha256')))}</td>"
                     f"<td>{escape(copy or 'not archived')}</td></tr>")
    models = []
    for m in record.get("models", []):
        metrics = m.get("metrics") or {}
        models.append(f"<tr><td>{escape(m['component_type'])}</td><td>{escape(str(m.get('type')))}</td>"
                      f"<td>{escape(str(m.get('version')))}</td><td class=\"mono\">{escape(str(m.get('sha256')))}</td>"
                      f"<td class=\"mono\">{escape(json.dumps(metrics, sort_keys=True, default=str)[:400])}</td>"
                      f"<td>{escape(str(m.get('abstains') or ''))}</td></tr>")
    model_table = ("<table><tr><th>component type</th><th>model</th><th>version</th><th>sha256</th><th>metrics</th>"
                   "<th>abstains</th></tr>" + "".join(models) + "</table>") if models else \
        "<p>No validator model was used in this run.</p>"
    return (f'<section id="provenance"><h2>Station and model provenance</h2><h3>Station</h3><table>{st_rows}</table>'
            f"<h3>Inputs</h3><table><tr><th></th><th>id</th><th>file</th><th>sha256</th><th>archived copy</th></tr>"
            f"{''.join(files)}</table><h3>Validator models</h3>{model_table}"
            f"<p>seed: {escape(str(record.get('seed')))}</p></section>")


def _footer(record: dict[str, Any]) -> str:
    gen = record.get("generator", {})
    return (f"<footer>Generated by {escape(str(gen.get('software')))} {escape(str(gen.get('version')))} on "
            f"{_t(record.get('compiled'))} from the run log (record schema v{escape(str(record.get('schema_version')))}"
            "). The MANIFEST beside this file holds the sha256 of every file of the run and the hash of the previous "
            "run's MANIFEST; check them with <code>arto-exec reports verify "
            f"{escape(record.get('run_id', ''))}</code>.</footer>")


# ---- helpers ----------------------------------------------------------------------------------------------------
def _image_uri(run_dir: Path, name: str) -> str | None:
    try:
        data = resolve_inside(run_dir, name).read_bytes()
    except (UnsafePath, OSError):
        return None
    mime = next((m for magic, m in _IMAGE_TYPES if data.startswith(magic)), None)
    if mime is None and name.lower().endswith(".svg") and b"<svg" in data[:2048]:
        mime = "image/svg+xml"  # an <img> never runs an SVG's scripts
    return None if mime is None else f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def _class_text(s: dict[str, Any]) -> str:
    if s.get("class_index") is None:
        return ""
    return f"{s['class_index']}: {s.get('class_label') or ''}".strip()


def _badge(outcome: str) -> str:
    return f'<span class="badge {_cls(outcome)}">{escape(outcome)}</span>'


def _cls(outcome: str) -> str:
    return "o-" + safe_name(str(outcome).replace(" ", "-"), default="x")


def _anchor(step_id: str) -> str:
    return safe_name(step_id, max_len=80)


def _pct(v: Any) -> str:
    return "—" if not isinstance(v, (int, float)) else f"{100 * v:.1f} %"


def _t(v: Any) -> str:
    return "—" if not v else str(v).replace("T", " ")


def _flatten(d: dict[str, Any], prefix: str = "") -> Iterable[tuple[str, Any]]:
    for k, v in sorted(d.items()):
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, key + ".")
        else:
            yield key, v
