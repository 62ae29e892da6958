"""Supervisor trips on the ur backend (fakes): the step ends in ERROR with the reason, the robot is stopped, the
partial recording is kept and motion never resumes by itself."""

from __future__ import annotations

import numpy as np
import pytest

from arto_exec.robot.supervisor import PROTECTIVE_STOP_ADVICE
from fakes.cell import make_cell, run_step

PRESS_START = 450  # cycles of the approach (400 samples + 50 settle) before the press begins
MOTION = {"servoJ", "forceMode", "forceModeSetDamping", "forceModeSetGainScaling", "zeroFtSensor"}


@pytest.mark.parametrize("event,kw,code,words,max_force", [
    ("protective_stop", {}, "safety_stop", PROTECTIVE_STOP_ADVICE, None),
    ("connection_loss", {}, "connection_lost", "connection to the robot lost", None),
    ("ft_saturation", {"axis": 1, "value": 49.5}, "ft_saturation", "saturated on Fy", 80.0),
    ("nan_samples", {"n": 2}, "nan_sample", "NaN", None),
])
def test_trip_mid_press(event, kw, code, words, max_force):
    cell = make_cell(max_force_n=50.0)  # station ceiling at the sensor range, so the supervisor decides
    fake = cell.fake
    fake.inject(event, after_cycles=PRESS_START + 70, **kw)  # in contact (from about cycle 43), holding
    res = run_step(cell, max_force_n=max_force)
    assert res.error is not None, "the trip must end the step"
    assert res.error.code == code and words in res.error.reason
    # the partial recording is kept, up to the trip
    n = len(res.recorder)
    assert 65 <= n <= 85
    rec = res.recorder.to_recording({"complete": False, "error": res.error.reason})
    assert rec.wrench.shape == (n, 6)
    assert np.nanmax(rec.wrench[:, :3] @ cell.button.normal) > 5.0  # it holds the contact evidence up to the trip
    # stopped, and nothing moves afterwards
    after = fake.commands(since=fake.applied[0][1])
    if event == "protective_stop":
        assert not MOTION & set(after), after  # refused from the very next call
    elif event != "connection_loss":  # the supervisor decides within a few samples of the onset, then it stops
        first_stop = after.index("forceModeStop")
        assert first_stop <= 2 * 6 and not MOTION & set(after[first_stop:]), after
    if event == "connection_loss":
        # nothing can be sent over a dead link: the watchdog armed at connect stops the controller's program
        assert after == [] and not fake.watchdog_fired
        fake.advance(1 / cell.robot.station.watchdog_min_hz + 0.01)
        assert fake.watchdog_fired
    else:
        assert {"forceModeStop", "servoStop"} <= set(after)
    assert fake.force is None and fake.servo_target is None


def test_saturation_is_caught_by_the_force_limit_first_when_the_limit_is_below_the_range():
    cell = make_cell(max_force_n=50.0)
    cell.fake.inject("ft_saturation", after_cycles=PRESS_START + 70, axis=1, value=50.0)
    res = run_step(cell)  # the button's own limit, 25 N
    assert res.error.code == "force_limit"  # the component (25 N) or the station (50 N) ceiling, whichever sees it first


def test_station_force_ceiling_stops_at_once_even_above_the_supervisor_limits():
    cell = make_cell(max_force_n=12.0)
    fake = cell.fake

    def overpress(ctx):
        for _ in range(400):
            ctx.force_mode([0, 0, 1, 0, 0, 0], [0, 0, -11.0, 0, 0, 0], [0.01, 0.01, 0.02, 0.1, 0.1, 0.1])
            ctx.cycle()
        fake.inject("ft_saturation", axis=1, value=30.0)  # a spike well above the station ceiling, below 49 N
        ctx.force_mode([0, 0, 1, 0, 0, 0], [0, 0, -11.0, 0, 0, 0], [0.01, 0.01, 0.02, 0.1, 0.1, 0.1])
        ctx.cycle()
        ctx.force_mode([0, 0, 1, 0, 0, 0], [0, 0, -11.0, 0, 0, 0], [0.01, 0.01, 0.02, 0.1, 0.1, 0.1])

    res = run_step(cell, overpress, max_force_n=45.0)
    assert res.error.code == "force_limit" and "station limits 12 N" in res.error.reason
    names = [n for n, _ in fake.log("control")]
    last_fm = max(i for i, n in enumerate(names) if n == "forceMode")
    rest = names[last_fm:]
    assert rest.count("initPeriod") == 0  # the last forceMode was the spike's cycle: no further cycle began
    assert rest.index("forceModeStop") < rest.index("waitPeriod") + 6  # stopped while reading that very sample
    assert fake.force is None
    assert np.isclose(res.recorder.last_wrench(1)[0, 1], 30.0)  # the sample that tripped is in the recording
