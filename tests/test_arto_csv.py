"""Import of the public ARTO CSV format: the real samples (ARTO_REAL_DATA) and small files written here."""

from __future__ import annotations

import numpy as np
import pytest

from arto_exec.arto_csv import read_arto_csv
from arto_exec.errors import InputError

HEADER = "Timestamp,Pose_X,Pose_Y,Pose_Z,Pose_Rx,Pose_Ry,Pose_Rz,Force_X,Force_Y,Force_Z,Torque_X,Torque_Y,Torque_Z"


def _row(i: int, extra: str = "") -> str:
    t = 0.007 + 0.002 * i
    return f"{t},{0.1 + i * 1e-4},0.6,-0.08,3.1,-0.07,-0.25,{0.1 * i},0.2,-{i},0.001,0.002,0.003{extra}"


def _write(path, lines, eol="\r\n"):
    path.write_bytes((eol.join(lines) + eol).encode())
    return path


def test_small_crlf_file_with_float_label(tmp_path):
    p = _write(tmp_path / "Butt_2N_800_#1.csv", [HEADER + ",Y", _row(0, ",1.0"), _row(1, ","), _row(2, ",")])
    rec = read_arto_csv(p)
    assert len(rec) == 3 and rec.label == 1
    assert rec.meta == {"source": "arto_csv", "file": "Butt_2N_800_#1.csv", "joints_present": [], "label": 1}
    np.testing.assert_allclose(rec.t, [0, 0.002, 0.004])
    assert rec.wrench[2].tolist() == [0.2, 0.2, -2.0, 0.001, 0.002, 0.003]
    assert rec.tcp_pose[1, 0] == pytest.approx(0.1001)
    assert not rec.q.any()


def test_columns_by_name_joint_columns_and_no_label(tmp_path):
    cols = HEADER.split(",")
    order = [cols[9], cols[0]] + cols[1:9] + cols[10:] + ["Q_w1", "Q_w2", "Q_w3"]
    lines = [",".join(order)]
    for i in range(3):
        vals = dict(zip(cols, _row(i).split(",")))
        vals.update({"Q_w1": "3.9", "Q_w2": "-1.9", "Q_w3": str(0.2 + i)})
        lines.append(",".join(vals[c] for c in order))
    rec = read_arto_csv(_write(tmp_path / "f.csv", lines, eol="\n"))
    assert rec.label is None and "label" not in rec.meta
    assert rec.wrench[:, 2].tolist() == [0.0, -1.0, -2.0]
    assert rec.q[:, 3:].tolist() == [[3.9, -1.9, 0.2], [3.9, -1.9, 1.2], [3.9, -1.9, 2.2]]
    assert rec.meta["joints_present"] == [3, 4, 5]


@pytest.mark.parametrize("lines, where", [
    ([HEADER.replace(",Torque_Z", "")], ":1:0: (header): missing columns Torque_Z"),
    ([HEADER + ",Y", _row(0, ",1"), _row(1).replace("0.6", "0.6x") + ","], ":3:0: Pose_Y: not a number: '0.6x'"),
    ([HEADER + ",Y", _row(0, ",1"), ",".join(_row(1).split(",")[:5])], ":3:0: Pose_Ry: missing value"),
    ([HEADER + ",Y", _row(0, ",yes"), _row(1, ",")], ":2:0: Y: label is not a number: 'yes'"),
    ([HEADER + ",Y", _row(0, ",1.5"), _row(1, ",")], ":2:0: Y: label must be a non-negative whole number"),
    ([HEADER + ",Y", _row(1, ",1"), _row(0, ",")], ":3:0: Timestamp: timestamps must rise strictly"),
    ([HEADER + ",Y", _row(0, ",1")], "(data): 1 data rows"),
    ([""], ":1:0: (header): empty file"),
])
def test_malformed_files_name_file_and_line(tmp_path, lines, where):
    p = _write(tmp_path / "bad.csv", lines)
    with pytest.raises(InputError) as exc:
        read_arto_csv(p)
    assert str(exc.value).startswith(str(p)) and where in str(exc.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_arto_csv(tmp_path / "nope.csv")


EXPECTED = {  # file -> (label, rows), from the data folder's INDEX.md
    "BUTTON/ATC_5__Butt_1N_800_n0.csv": (0, 800),
    "BUTTON/ATC_5__Butt_2N_800_n10.csv": (1, 800),
    "BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv": (1, 1000),
    "FLAP/0_1__FLAP_1400_n0.csv": (2, 1400),
    "KNOB/ECAM__KNOB_CLAMPthenZERO_REAL_OPEN163_-2N_800_n127.csv": (0, 800),
    "LDG/LDG_DOWN__LDG_DownNEW_2500_n144.csv": (0, 2500),
    "LEVER/ANN_LT__Lever_-2N_800_n0.csv": (0, 800),
    "SPEED/12_F__FLAP_1500_n0.csv": (1, 1500),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_real_arto_samples(real_data, name):
    rec = read_arto_csv(real_data / name)
    label, rows = EXPECTED[name]
    assert rec.label == label and len(rec) == rows
    assert np.all(np.diff(rec.t) > 0) and 0.0019 < np.median(np.diff(rec.t)) < 0.0021
    assert np.all(np.isfinite(rec.wrench)) and np.abs(rec.wrench[:, :3]).max() < 60  # within the sensor range


def test_real_button_goes_through_the_button_preprocessing(real_data):
    from arto_exec.learn.config import preprocess_config, resolve
    from arto_exec.signals.pipeline import preprocess

    rec = read_arto_csv(real_data / "BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv")
    p = preprocess(rec, preprocess_config(resolve("button", None, {0: "fail", 1: "pressed"})))
    assert p.x.shape == (4, 800) and p.transient is not None
    assert p.x[0].max() > 2.0  # the press shows as positive Fz in the TCP frame (the paper's sign)


def test_validate_reads_the_real_csvs(real_data, tmp_path, monkeypatch, capsys):
    import json

    from arto_exec.cli import main

    monkeypatch.setenv("ARTO_MODELS", str(tmp_path))  # no model there: the verdict must be an abstention
    files = sorted(str(p) for p in (real_data / "BUTTON").glob("*.csv"))
    assert main(["validate", "--component", "button", *files, "--json"]) == 1
    rows = json.loads(capsys.readouterr().out)
    assert [r["label"] for r in rows] == [0, 1, 1]
    assert all(r["outcome"] == "INCONCLUSIVE" and r["class_index"] is None for r in rows)
    assert rows[0]["abstain_reason"].startswith("no trained model for button")
