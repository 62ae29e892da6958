"""The fakes have the real ur_rtde 1.6.5 signatures: checked against the installed bindings' own docstrings."""

from __future__ import annotations

import inspect
import re

import pytest

from fakes.rtde import FakeDashboardClient, FakeRTDEControlInterface, FakeRTDEReceiveInterface, FakeUR

rtde_control = pytest.importorskip("rtde_control")
rtde_receive = pytest.importorskip("rtde_receive")
dashboard_client = pytest.importorskip("dashboard_client")

PAIRS = [
    (FakeRTDEControlInterface, rtde_control.RTDEControlInterface),
    (FakeRTDEReceiveInterface, rtde_receive.RTDEReceiveInterface),
    (FakeDashboardClient, dashboard_client.DashboardClient),
]


def real_params(cls, name: str) -> list[tuple[str, bool]]:
    """(parameter name, has a default) from the pybind11 docstring's first line, self excluded."""
    doc = getattr(cls, name).__doc__.strip().splitlines()[0]
    m = re.match(rf"{name}\(self: [\w.]+(?:, )?(.*)\) -> ", doc)
    assert m, doc
    params = []
    depth, cur = 0, ""
    for ch in m.group(1):  # split on top-level commas (defaults may be lists)
        if ch in "[(<":
            depth += 1
        elif ch in "])>":
            depth -= 1
        if ch == "," and depth == 0:
            params.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip():
        params.append(cur.strip())
    return [(p.split(":")[0], "=" in p) for p in params]


def fake_methods(fake):
    return [n for n, v in vars(fake).items() if callable(v) and (not n.startswith("_") or n == "__init__")]


@pytest.mark.parametrize("fake,real", PAIRS, ids=lambda c: getattr(c, "__name__", ""))
def test_every_fake_method_has_the_real_positional_signature(fake, real):
    checked = 0
    for name in fake_methods(fake):
        assert hasattr(real, name), f"{real.__name__} has no {name}: the fake invents an API"
        want = real_params(real, name)
        sig = inspect.signature(getattr(fake, name))
        got = [p for p in sig.parameters.values() if p.name != "self"]
        assert [p.name for p in got] == [n for n, _ in want], (name, got, want)
        for p, (pname, has_default) in zip(got, want):
            assert (p.default is not inspect.Parameter.empty) == has_default, (name, pname)
            # pybind11 parameters without a name (argN) cannot be passed by keyword
            positional_only = p.kind is inspect.Parameter.POSITIONAL_ONLY
            assert positional_only == bool(re.fullmatch(r"arg\d+", pname)), (name, pname)
        checked += 1
    assert checked >= 5


def test_fake_rejects_what_the_bindings_reject():
    ur = FakeUR([0.0] * 6)
    c = ur.factory().control("127.0.0.1", 500.0)
    with pytest.raises(TypeError):  # keyword for a pybind11 argN parameter
        c.servoJ(q=[0.0] * 6)
    with pytest.raises(TypeError):  # a float where the selection vector needs ints
        c.forceMode([0.0] * 6, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0] * 6, 2, [0.1] * 6)
    with pytest.raises(ValueError):  # ur_rtde's range check on the lookahead time
        c.servoJ([0.0] * 6, 0.0, 0.0, 0.002, 0.5, 300.0)
    with pytest.raises(TypeError):  # waitPeriod takes what initPeriod returned
        c.waitPeriod(0.002)


def test_fake_constructors_fail_like_an_unreachable_robot():
    ur = FakeUR([0.0] * 6, refuse_receive=1)
    with pytest.raises(RuntimeError, match="Could not connect to: 10.0.0.9 at 30004"):
        ur.factory().receive("10.0.0.9", 500.0)
    ur.factory().receive("10.0.0.9", 500.0)  # the second attempt answers
