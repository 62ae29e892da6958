"""The report writers: the HTML a person reads (rendered in headless Chromium), JUnit for CI, ATML element by element.

The Chromium tests need Debian's ``chromium`` (``apt-get install -y chromium``) and skip without it. Set
``ARTO_SCREENSHOT_DIR`` to keep the rendered page's screenshot for a look.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
import uuid
from pathlib import Path

import pytest
from lxml import etree, html
from test_report_support import PROCEDURE_ID, make_run, plugins_with_validator

from arto_exec.plugins import Plugins
from arto_exec.report import build_record, compile_run
from arto_exec.report.atml_report import ARTO, C, TR, XSI, render_atml
from arto_exec.report.html_report import CSP, render_html
from arto_exec.report.junit_report import render_junit

STEP_IDS = ["ab_lo", "ab_med", "spd_up_1", "alt_up_3", "ab_max"]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not installed "
                                                              "(Debian: apt-get install -y chromium)")


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    archive = tmp_path_factory.mktemp("writers") / "reports"
    work = make_run(archive / ".incomplete" / "r0000001")
    return compile_run(work, archive, plugins=plugins_with_validator())


@pytest.fixture(scope="module")
def record(run) -> dict:
    return json.loads((run / "record.json").read_text())


def test_builtin_writers_are_plugins():
    assert [(w.name, w.suffix) for w in Plugins().report_writers()] == [
        ("json", ".json"), ("html", ".html"), ("junit", ".xml"), ("atml", ".xml")]


# ---- HTML -----------------------------------------------------------------------------------------------------------
def test_html_is_self_contained_and_says_what_happened(run, record):
    page = (run / "report.html").read_bytes()
    doc = html.fromstring(page)
    assert doc.xpath("//meta[@http-equiv='Content-Security-Policy']/@content") == [CSP]
    assert not doc.xpath("//script | //link | //iframe | //object")
    for ref in doc.xpath("//@src"):
        assert ref.startswith("data:image/png;base64,")
    for ref in doc.xpath("//a/@href"):
        assert ref.startswith("#step-")
    text = " ".join(doc.text_content().split())
    assert doc.xpath("string(//header[@id='verdict']//div[@class='verdict'])") == "ERROR"
    assert "SIMULATED RUN (seed 7)" in text and "ab_med → stiff_spring" in text
    assert "Run aborted: step alt_up_3 ended in ERROR" in text
    counts = [c.text for c in doc.xpath("//section[@id='summary']//table//td")]
    assert counts == ["1", "1", "1", "1", "1", "5"]
    coverage = {r.xpath("string(td[1])"): r.xpath("string(td[4])")
                for r in doc.xpath("//section[@id='coverage']//tr[td]")}
    assert coverage == {"AB-01": "FAIL", "FCU-01": "ERROR", "LDG-01": "NOT COVERED"}
    articles = doc.xpath("//article[@class='step']")
    assert [a.get("id") for a in articles] == [f"step-{s}" for s in STEP_IDS]
    med = " ".join(articles[1].text_content().split())
    assert "FAIL" in med and "not pressed (pressed the frame)" in med and "99.3 %" in med
    assert record["steps"][1]["recording"]["sha256"] in med
    # the validator's figure for ab_lo; raw signals plotted for the steps whose validator gave none
    assert articles[0].xpath(".//figure/@class") == ["evidence"]
    assert [a.xpath(".//figure/@class") for a in articles[1:4]] == [["signals"]] * 3
    assert "No recording" in articles[4].text_content()
    prov = doc.xpath("//section[@id='provenance']")[0]
    station = {r.xpath("string(th)"): r.xpath("string(td)") for r in prov.xpath("table[1]//tr")}
    assert station["robot.serial"] == "sim-0001" and station["git_commit"] == "abc123"
    assert station["software_version"] == "0.1.0" and station["host"] == "bench"
    models = [[td.text_content() for td in r.xpath("td")] for r in prov.xpath("table[3]//tr[td]")]
    assert [m[:4] for m in models] == [["button", "button", "1", "5" * 64], ["knob", "knob", "1", "5" * 64]]


def test_html_escapes_every_text_from_the_record(tmp_path):
    work = make_run(tmp_path / "r1")
    rec = build_record(work).record
    rec["steps"][1]["cause"] = '<script>alert("x")</script><img src="http://evil/">'
    rec["procedure"]["title"] = "</title><script>bad()</script>"
    doc = html.fromstring(render_html(rec, work))
    assert not doc.xpath("//script") and not doc.xpath("//img[starts-with(@src, 'http')]")
    assert '<script>alert("x")</script>' in doc.xpath("string(//article[@id='step-ab_med'])")


def test_html_embeds_only_real_images_from_the_run_folder(tmp_path):
    work = make_run(tmp_path / "r1", figure_steps=())
    rec = build_record(work).record
    (work / "evidence").mkdir(exist_ok=True)
    (work / "evidence" / "fake.png").write_bytes(b"<html>not an image</html>")
    rec["steps"][0]["evidence_files"] = [{"file": "evidence/fake.png", "sha256": "0" * 64},
                                         {"file": "../../etc/passwd", "sha256": "0" * 64}]
    doc = html.fromstring(render_html(rec, work))
    figures = doc.xpath("//article[@id='step-ab_lo']//figure")
    assert [f.get("class") for f in figures] == ["signals"]  # neither the fake nor the escape: raw signals instead


def test_html_report_of_a_killed_run_says_incomplete(tmp_path):
    work = make_run(tmp_path / "r1", finished=False, stop_after=1)
    doc = html.fromstring(render_html(build_record(work).record, work))
    assert doc.xpath("string(//div[@class='verdict'])") == "INCOMPLETE"
    assert "INCOMPLETE RUN." in doc.xpath("string(//div[@id='incomplete'])")


def _chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)


@needs_chromium
def test_html_renders_in_headless_chromium_with_its_evidence_images(run, tmp_path):
    page = run / "report.html"
    dom = html.fromstring(_chromium(["--dump-dom", page.as_uri()], tmp_path / "p1").stdout)
    assert dom.xpath("string(//title)").startswith(f"{PROCEDURE_ID} — ERROR")
    assert [a.get("id") for a in dom.xpath("//article[@class='step']")] == [f"step-{s}" for s in STEP_IDS]
    # The report forbids scripts; a copy without that rule reports how Chromium decoded each image.
    probe = tmp_path / "probe.html"
    src = page.read_text(encoding="utf-8")
    src = re.sub(r'<meta http-equiv="Content-Security-Policy"[^>]*>', "", src)
    src = src.replace("</body>", "<script>window.addEventListener('load', () => document.body.setAttribute("
                                 "'data-images', [...document.images].map(i => i.complete + ':' + i.naturalWidth"
                                 " + 'x' + i.naturalHeight).join(' ')));</script></body>")
    probe.write_text(src, encoding="utf-8")
    probed = html.fromstring(_chromium(["--dump-dom", probe.as_uri()], tmp_path / "p2").stdout)
    images = probed.xpath("//body/@data-images")[0].split()
    assert images == ["true:96x48"] + ["true:720x324"] * 3  # evidence PNG, then three raw-signal plots
    shot = tmp_path / "report.png"
    _chromium([f"--screenshot={shot}", "--window-size=1200,2600", "--hide-scrollbars", page.as_uri()],
              tmp_path / "p3")
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", data[16:24]) == (1200, 2600)
    keep = os.environ.get("ARTO_SCREENSHOT_DIR")
    if keep:
        shutil.copy(shot, Path(keep) / "report.png")


# ---- JUnit ----------------------------------------------------------------------------------------------------------
def test_junit_parses_with_junitparser_one_case_per_step(run):
    from junitparser import Error, Failure, JUnitXml, Skipped

    xml = JUnitXml.fromfile(str(run / "junit.xml"))
    suites = list(xml)
    assert len(suites) == 1
    suite = suites[0]
    assert suite.name == PROCEDURE_ID and (suite.tests, suite.failures, suite.errors, suite.skipped) == (5, 2, 1, 1)
    props = {p.name: p.value for p in suite.properties()}
    assert props["run_id"] == "r0000001" and props["outcome"] == "ERROR" and props["backend"] == "sim"
    cases = {c.name: c for c in suite}
    assert list(cases) == STEP_IDS
    assert cases["ab_lo"].is_passed and cases["ab_lo"].classname == f"{PROCEDURE_ID}.AUTOBRAKE_LO"
    (fail,) = cases["ab_med"].result
    assert isinstance(fail, Failure) and fail.type == "FAIL" and fail.message == "not pressed (pressed the frame)"
    (inc,) = cases["spd_up_1"].result
    assert isinstance(inc, Failure) and inc.type == "INCONCLUSIVE" and "low confidence" in inc.message
    (err,) = cases["alt_up_3"].result
    assert isinstance(err, Error) and "protective stop" in err.message
    (skip,) = cases["ab_max"].result
    assert isinstance(skip, Skipped) and skip.message == "run aborted"
    assert cases["ab_lo"].time == 2.5 and "recording: recordings/ab_lo_a1.npz" in cases["ab_lo"].system_out


def test_junit_of_an_incomplete_run_is_never_green(tmp_path):
    from junitparser import Error, JUnitXml

    work = make_run(tmp_path / "r1", finished=False, stop_after=1)
    xml = JUnitXml.fromstring(render_junit(build_record(work).record))
    suite = next(iter(xml))
    cases = {c.name: c for c in suite}
    (err,) = cases["run-completion"].result
    assert isinstance(err, Error) and err.type == "INCOMPLETE"
    assert cases["ab_lo"].is_passed and suite.errors >= 2


# ---- ATML -----------------------------------------------------------------------------------------------------------
def q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def children(el) -> list[str]:
    return [etree.QName(c).localname for c in el]


def test_atml_structure_element_by_element(run, record):
    root = etree.fromstring((run / "atml.xml").read_bytes())
    assert root.tag == q(TR, "TestResults")
    assert root.nsmap["tr"] == "urn:IEEE-1636.1:2011:01:TestResults" and root.nsmap["c"] == "urn:IEEE-1671:2010:Common"
    assert uuid.UUID(root.get("uuid")).version == 5  # stable per run id
    assert children(root) == ["Personnel", "ResultSet", "TestStation", "UUT", "Extension"]
    personnel, rs, station, uut, ext = root
    (op,) = personnel
    assert op.tag == q(TR, "SystemOperator") and op.get("name") == "J. Tester"

    assert rs.get("ID") == "run-r0000001" and rs.get("name") == "Autobrake and FCU demo"
    assert rs.get("startDateTime") == record["started"] and rs.get("endDateTime") == record["finished"]
    assert children(rs) == ["Outcome"] + ["Test"] * 5
    assert rs[0].tag == q(TR, "Outcome") and rs[0].attrib == {"value": "Aborted"}
    expected = {"ab_lo": ({"value": "Passed"}, ["class_index", "class_label", "expected_class", "confidence",
                                                "requirement", "recording_sha256"]),
                "ab_med": ({"value": "Failed"}, ["class_index", "class_label", "expected_class", "confidence", "cause",
                                                 "requirement", "recording_sha256"]),
                "spd_up_1": ({"value": "UserDefined", "qualifier": "Inconclusive"},
                             ["expected_class", "confidence", "abstain_reason", "cause", "requirement",
                              "recording_sha256"]),
                "alt_up_3": ({"value": "Errored"}, ["expected_class", "cause", "requirement", "recording_sha256"]),
                "ab_max": ({"value": "Skipped"}, ["cause", "requirement"])}
    for test, step in zip(rs[1:], record["steps"]):
        outcome, data_names = expected[step["id"]]
        assert test.tag == q(TR, "Test") and test.get("ID") == f"step-{step['id']}" and test.get("name") == step["id"]
        assert test[0].tag == q(TR, "Outcome") and dict(test[0].attrib) == outcome
        results = test[1:]
        assert [r.get("name") for r in results] == data_names
        for r in results:
            assert r.tag == q(TR, "TestResult") and r.get("ID") == f"step-{step['id']}.{r.get('name')}"
            (data,) = r
            assert data.tag == q(TR, "TestData")
            (datum,) = data
            assert datum.tag == q(C, "Datum")
            kind = datum.get(q(XSI, "type"))
            value = datum.findtext(q(C, "Value")) if kind == "c:string" else datum.get("value")
            want = step["recording"]["sha256"] if r.get("name") == "recording_sha256" else step[r.get("name")]
            assert kind == {str: "c:string", int: "c:integer", float: "c:double"}[type(want)]
            assert value == str(want)

    assert children(station) == ["Definition", "SerialNumber"]
    assert station[0].tag == q(C, "Definition") and station[0].get("version") == "0.1.0"
    assert station[0].findtext(f"{q(C, 'Identification')}/{q(C, 'ModelName')}") == "UR5e (sim backend)"
    assert station.findtext(q(C, "SerialNumber")) == "sim-0001"
    assert uut.get("UutType") == "System" and children(uut) == ["Definition", "SerialNumber"]
    assert uut.findtext(q(C, "SerialNumber")) == "a320_single_seat"
    (arto,) = ext
    assert arto.tag == q(ARTO, "Run") and arto.get("procedureSha256") == record["procedure"]["sha256"]
    assert arto.get("cockpitSha256") == record["cockpit"]["sha256"] and arto.get("complete") == "true"
    assert [m.get("componentType") for m in arto] == ["button", "knob"]


def test_atml_of_an_incomplete_run_is_terminated(tmp_path):
    work = make_run(tmp_path / "r1", finished=False, stop_after=1)
    root = etree.fromstring(render_atml(build_record(work).record))
    assert root.find(f"{q(TR, 'ResultSet')}/{q(TR, 'Outcome')}").get("value") == "Terminated"
