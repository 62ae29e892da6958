"""Every mistake a test engineer can make in a procedure or cockpit file gets its exact one-line message, exit 2."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arto_exec.cli import main
from arto_exec.errors import InputError
from arto_exec.procedure.load import load_procedure

from repo_paths import PROCEDURES, REPO

CORPUS = REPO / "tests" / "badinput"
EXPECTED = json.loads((CORPUS / "expected.json").read_text())


def test_corpus_is_large_enough():
    assert len(EXPECTED) >= 30
    assert set(EXPECTED) == {p.name for p in CORPUS.glob("*.yaml")}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_input_gets_its_exact_message(name, capsys, monkeypatch):
    monkeypatch.chdir(REPO)
    rc = main(["check", "--no-plan", f"tests/badinput/{name}"])
    err = capsys.readouterr().err.splitlines()
    assert rc == 2
    assert err == [line.replace("{dir}", "tests/badinput") for line in EXPECTED[name]]


def test_missing_procedure_file(capsys, tmp_path):
    rc = main(["check", str(tmp_path / "nope.yaml")])
    assert rc == 2
    assert capsys.readouterr().err.strip() == f"{tmp_path / 'nope.yaml'}:0:0: (file): file not found"


def test_all_errors_are_reported_not_just_the_first(capsys, monkeypatch):
    monkeypatch.chdir(REPO)
    assert main(["check", "--no-plan", "tests/badinput/p33_many_errors.yaml"]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 3


@pytest.mark.parametrize("proc", PROCEDURES, ids=lambda p: p.name)
def test_shipped_procedures_are_valid(proc, plugins):
    p = load_procedure(proc, plugins.component_types)
    assert p.steps and all(s.requirement for s in p.steps)


def test_expected_failure_step_may_repeat_a_state(tmp_path, plugins):
    """A negative test (the engineer expects the action to fail) is not an impossible sequence."""
    f = tmp_path / "neg.yaml"
    f.write_text(f"schema_version: 1\nid: neg\ntitle: t\ncockpit: {REPO / 'procedures/cockpits/a320_single_seat.yaml'}\n"
                 "steps:\n  - {id: a, action: set, component: LDG_LEVER, args: {position: DOWN}, expect: failure}\n")
    proc = load_procedure(f, plugins.component_types)
    assert proc.steps[0].expect == "failure"


def _mutate(text: str, rnd: random.Random) -> str:
    lines = text.splitlines(keepends=True)
    for _ in range(rnd.randint(1, 4)):
        op = rnd.randrange(6)
        if not lines:
            break
        i = rnd.randrange(len(lines))
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[rnd.randrange(len(lines))])
        elif op == 2 and lines[i]:
            j = rnd.randrange(len(lines[i]))
            lines[i] = lines[i][:j] + rnd.choice(" :-{}[],'\"#&*!|>%@`\t0x9.e") + lines[i][j + 1:]
        elif op == 3:
            lines[i] = lines[i].replace(": ", ": [", 1)
        elif op == 4:
            lines[i] = "  " + lines[i]
        else:
            words = ["AUTOBRAKE_LO", "FLAP", "-3", "99999", "1e400", "null", "true", "~", "[]", "{}", "FULL"]
            lines[i] = lines[i].rstrip("\n") + " " + rnd.choice(words) + "\n"
    return "".join(lines)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1), which=st.integers(0, len(PROCEDURES) - 1))
def test_mutated_yaml_never_gives_a_traceback(seed, which, tmp_path_factory, plugins):
    src = PROCEDURES[which]
    text = src.read_text().replace("cockpit: cockpits/", f"cockpit: {src.parent}/cockpits/")
    mutated = _mutate(text, random.Random(seed))
    f = tmp_path_factory.mktemp("mut") / "p.yaml"
    f.write_text(mutated)
    try:
        load_procedure(f, plugins.component_types)
    except InputError as exc:
        for p in exc.problems:
            line = str(p)
            assert "\n" not in line and line.startswith(str(f))


@settings(max_examples=60, deadline=None)
@given(data=st.binary(max_size=300))
def test_binary_garbage_never_gives_a_traceback(data, tmp_path_factory, plugins):
    f = tmp_path_factory.mktemp("bin") / "g.yaml"
    f.write_bytes(data)
    try:
        load_procedure(f, plugins.component_types)
    except InputError:
        pass
