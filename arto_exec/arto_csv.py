"""Import of the public ARTO data set's CSV recordings into ``Recording``.

Columns are found by header name: ``Timestamp``, ``Pose_X..Pose_Rz``, ``Force_X..Torque_Z`` are required; joint
columns (``Q_w1..Q_w3`` = wrist joints 1-3 in the public files, ``Q_b``/``Q_s``/``Q_e`` or ``Q_1..Q_6`` if present)
fill ``q``, the rest of ``q`` stays zero; ``Y`` (the label) is read from the first data row, where it may be
written ``1.0``. CRLF or LF line ends. ``t`` is shifted to start at 0. Malformed files raise InputError naming
file:line. (Which joints ``Q_w1..Q_w3`` are is inferred from their names: wrist 1-3, ``q[3:6]``.)
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .errors import InputError, InputProblem
from .recording import Recording

POSE = ("Pose_X", "Pose_Y", "Pose_Z", "Pose_Rx", "Pose_Ry", "Pose_Rz")
WRENCH = ("Force_X", "Force_Y", "Force_Z", "Torque_X", "Torque_Y", "Torque_Z")
JOINTS = {"Q_b": 0, "Q_s": 1, "Q_e": 2, "Q_w1": 3, "Q_w2": 4, "Q_w3": 5, **{f"Q_{i + 1}": i for i in range(6)}}


def read_arto_csv(path: str | Path) -> Recording:
    path = Path(path)
    name = str(path)

    def fail(line: int, field: str, msg: str) -> InputError:
        return InputError(InputProblem(name, line, 0, field, msg))

    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise fail(0, "(file)", "file not found") from None
    except UnicodeDecodeError as exc:
        raise fail(0, "(file)", f"not a text file: {exc.reason}") from None
    rows = list(csv.reader(text.splitlines()))
    if not rows or not any(c.strip() for c in rows[0]):
        raise fail(1, "(header)", "empty file: no header row")
    header = [c.strip() for c in rows[0]]
    missing = [c for c in ("Timestamp",) + POSE + WRENCH if c not in header]
    if missing:
        raise fail(1, "(header)", f"missing columns {', '.join(missing)}")
    dup = sorted({c for c in header if header.count(c) > 1})
    if dup:
        raise fail(1, "(header)", f"duplicate columns {', '.join(dup)}")
    col = {c: i for i, c in enumerate(header)}
    joints = [(col[c], j) for c, j in JOINTS.items() if c in col]
    y_col = col.get("Y")
    numeric = [col["Timestamp"], *(col[c] for c in POSE + WRENCH), *(i for i, _ in joints)]
    data = np.zeros((len(rows) - 1, len(numeric)))
    label = None
    n = 0
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or not any(c.strip() for c in row):
            continue  # trailing blank line
        for k, i in enumerate(numeric):
            cell = row[i].strip() if i < len(row) else ""
            if cell == "":
                raise fail(lineno, header[i], "missing value")
            try:
                data[n, k] = float(cell)
            except ValueError:
                raise fail(lineno, header[i], f"not a number: {cell!r}") from None
            if not np.isfinite(data[n, k]):
                raise fail(lineno, header[i], f"not a finite number: {cell!r}")
        if n == 0 and y_col is not None:
            label = _label(row[y_col].strip() if y_col < len(row) else "", lambda m: fail(lineno, "Y", m))
        n += 1
    if n < 2:
        raise fail(len(rows), "(data)", f"{n} data rows; a recording needs at least 2")
    data = data[:n]
    t = data[:, 0]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        raise fail(int(bad[0]) + 3, "Timestamp", "timestamps must rise strictly")
    q = np.zeros((n, 6))
    for k, (_, j) in enumerate(joints):
        q[:, j] = data[:, 7 + 6 + k]
    meta = {"source": "arto_csv", "file": path.name, "joints_present": [j for _, j in joints]}
    if label is not None:
        meta["label"] = label
    return Recording(t=t - t[0], tcp_pose=data[:, 1:7].copy(), wrench=data[:, 7:13].copy(), q=q, meta=meta)


def _label(cell: str, fail) -> int | None:
    if cell == "":
        return None  # the public format allows unlabelled files
    try:
        v = float(cell)
    except ValueError:
        raise fail(f"label is not a number: {cell!r}") from None
    if not v.is_integer() or v < 0:
        raise fail(f"label must be a non-negative whole number, got {cell!r}")
    return int(v)
