"""The MANIFEST of an archived run and the archive's hash chain.

``MANIFEST`` (canonical JSON) lists the sha256 and size of every other file of the run folder, the run's place in
the chain (``sequence``, counted from 1) and the sha256 of the previous run's MANIFEST; ``MANIFEST.sig`` holds the
Ed25519 signature of the MANIFEST bytes when the station signs (the MANIFEST then names the key, so removing the
signature is detected too). ``HEAD`` at the archive root names the last run of the chain, so deleting the newest
run is detected as well; publish ``reports verify``'s head hash elsewhere to anchor the chain against someone who
can rewrite every file.
"""

from __future__ import annotations

import base64
import hashlib
import json
from typing import Any

MANIFEST_NAME = "MANIFEST"
SIGNATURE_NAME = "MANIFEST.sig"
HEAD_NAME = "HEAD"
FORMAT = "arto-exec-manifest"
FORMAT_VERSION = 1
CONTROL_FILES = (MANIFEST_NAME, SIGNATURE_NAME)  # not listed in the manifest itself


def canonical(obj: Any) -> bytes:
    return (json.dumps(obj, sort_keys=True, indent=1, ensure_ascii=True) + "\n").encode("ascii")


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def make_manifest(*, run: str, run_id: str, sequence: int, previous: dict[str, Any] | None, created: str,
                  files: dict[str, dict[str, Any]], reports: dict[str, str], writer_errors: dict[str, str],
                  public_key: bytes | None, key_id: str | None) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "run": run,
        "run_id": run_id,
        "sequence": sequence,
        "previous": previous,
        "created": created,
        "files": files,
        "reports": reports,
        "writer_errors": writer_errors,
        "signature": None if public_key is None else {
            "algorithm": "Ed25519", "key_id": key_id, "public_key": base64.b64encode(public_key).decode("ascii")},
    }


def link_to(manifest: dict[str, Any], manifest_bytes: bytes) -> dict[str, Any]:
    """What the next run (and HEAD) store about this one."""
    return {"run": manifest["run"], "sequence": manifest["sequence"], "manifest_sha256": sha256(manifest_bytes)}


def parse_manifest(data: bytes) -> dict[str, Any]:
    """The manifest, or ValueError saying what is wrong with its shape."""
    try:
        m = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"not valid JSON ({exc})") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise ValueError("not an arto-exec manifest")
    if m.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"manifest format version {m.get('format_version')!r}; this arto-exec reads {FORMAT_VERSION}")
    checks = {
        "run": isinstance(m.get("run"), str),
        "run_id": isinstance(m.get("run_id"), str),
        "sequence": isinstance(m.get("sequence"), int) and not isinstance(m.get("sequence"), bool)
        and m["sequence"] >= 1,
        "previous": m.get("previous") is None or _is_link(m["previous"]),
        "files": isinstance(m.get("files"), dict) and all(
            isinstance(v, dict) and isinstance(v.get("sha256"), str) and isinstance(v.get("size"), int)
            for v in m["files"].values()),
        "reports": isinstance(m.get("reports"), dict),
        "signature": m.get("signature") is None or (
            isinstance(m["signature"], dict) and isinstance(m["signature"].get("public_key"), str)),
    }
    bad = [k for k, ok in checks.items() if not ok]
    if bad:
        raise ValueError(f"malformed field(s): {', '.join(bad)}")
    return m


def parse_head(data: bytes) -> dict[str, Any]:
    try:
        head = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"not valid JSON ({exc})") from None
    if not _is_link(head):
        raise ValueError("not a chain head (run, sequence, manifest_sha256)")
    return head


def _is_link(v: Any) -> bool:
    return (isinstance(v, dict) and isinstance(v.get("run"), str) and isinstance(v.get("sequence"), int)
            and isinstance(v.get("manifest_sha256"), str))
