"""The step loop: approach -> actuate -> retract -> persist the recording -> validate -> result.

Outcome semantics:
- PASS: the validator's class is the expected one (the commanded success, or what a negative step expects).
- FAIL: the validator is confident the action had another effect; the result carries the class and its meaning.
- INCONCLUSIVE: the validator abstains (low confidence, out of distribution, no model). Retried if the step allows.
- ERROR: a robot or software fault; the robot is stopped at once, the partial recording is kept, and the remaining
  steps are SKIPPED (a step marked ``independent`` still runs if the robot is able to).
- SKIPPED: not run, with the reason.
Ctrl-C stops the robot, keeps every result and recording, and the report is still written.
"""

from __future__ import annotations

import getpass
import platform
import socket
import subprocess
import time
import traceback
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import __version__
from .actuation import ActuationContext
from .components import ComponentType
from .errors import PlanningError, RobotFault
from .motion import stream_trajectory
from .plugins import Plugins
from .procedure.model import Component, Procedure, Step
from .recording import Recorder
from .robot.protocol import Robot
from .robot.supervisor import Limits, Supervisor
from .runinfo import Outcome, RunInfo, StepResult, Verdict, exit_code_for, program_failure
from .runlog import RUNLOG_NAME, RunLog, utc_now

UNKNOWN = None  # a component whose state can no longer be trusted (after an INCONCLUSIVE or ERROR step)
FREE_MOTION_FORCE_N = 30.0  # contact force tolerated during free motion before it counts as a collision
INTERRUPTED = "interrupted by the operator (Ctrl-C)"


@dataclass
class RunOutcome:
    results: list[StepResult]
    exit_code: int
    aborted: bool
    reason: str | None
    work_dir: Path
    run_id: str
    report_dir: Path | None = None


@dataclass
class Sequencer:
    procedure: Procedure
    robot: Robot
    plugins: Plugins
    planner: Any  # arto_exec.planning.Planner (or anything with plan_approach/plan_retract/move)
    work_dir: Path
    seed: int | None = None
    faults: dict[str, str] = field(default_factory=dict)  # step id -> fault name (simulator only)
    operator: str = ""
    model_dir: Path | None = None
    run_id: str = field(default_factory=lambda: uuid.uuid4().hex[:12])
    validators: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.work_dir = Path(self.work_dir)
        self.types: dict[str, ComponentType] = self.plugins.component_types
        self.states: dict[str, Any] = self.procedure.cockpit.initial_states()
        self.unknown_since: dict[str, str] = {}  # component id -> step that made its state unknown
        self.interrupted = False

    # ---- the run ------------------------------------------------------------------------------------------------
    def run(self) -> RunOutcome:
        (self.work_dir / "recordings").mkdir(parents=True, exist_ok=True)
        (self.work_dir / "evidence").mkdir(parents=True, exist_ok=True)
        log = RunLog(self.work_dir / RUNLOG_NAME)
        hook = self.plugins.hook
        info = RunInfo(run_id=self.run_id, procedure_id=self.procedure.id, procedure_title=self.procedure.title,
                       procedure_file=str(self.procedure.file), backend=getattr(self.robot, "backend", "?"),
                       work_dir=self.work_dir, seed=self.seed, operator=self.operator or _user(),
                       step_count=len(self.procedure.steps), started=utc_now())
        results: list[StepResult] = []
        aborted, reason = False, None
        try:
            self.robot.connect()
            if self._needs_gripper():
                self.robot.gripper.activate()  # strokes the fingers once, at home, before any approach
            log.write("run_started", run_id=self.run_id, procedure=self._procedure_info(),
                      cockpit=self._cockpit_info(), station=self._station_info(), operator=info.operator,
                      seed=self.seed, faults=self.faults, options={"speed_factor": self.procedure.speed_factor})
            hook.arto_run_started(run=info)
            for step in self.procedure.steps:
                if aborted and not (step.independent and _ready(self.robot)):
                    res = self._skipped(step, reason or "run aborted")
                elif step.component in self.unknown_since:
                    res = self._skipped(step, f"state of {step.component} unknown after step "
                                              f"{self.unknown_since[step.component]}")
                elif (why := self._precondition_problem(step)) is not None:
                    res = self._skipped(step, why)
                else:
                    try:
                        res = self._run_step(step, info, log)
                    except KeyboardInterrupt:
                        _stop(self.robot)
                        self.interrupted = True
                        res = self._error(step, INTERRUPTED + "; robot stopped")
                    if self.interrupted:
                        aborted, reason = True, INTERRUPTED
                    elif res.outcome is Outcome.ERROR and not aborted:
                        aborted, reason = True, f"not run: step {step.id} ended in ERROR"
                results.append(res)
                log.write("step_finished", step_id=step.id, result=res.to_dict())
                hook.arto_step_finished(run=info, step=step, result=res)
            if not aborted:
                self._go_home()
        except KeyboardInterrupt:
            _stop(self.robot)
            aborted, reason = True, INTERRUPTED
        except RobotFault as exc:  # connecting or going home
            _stop(self.robot)
            aborted, reason = True, exc.reason
        finally:
            done = {r.step_id for r in results}
            for step in self.procedure.steps:
                if step.id not in done:
                    res = self._skipped(step, reason or "run aborted")
                    results.append(res)
                    log.write("step_finished", step_id=step.id, result=res.to_dict())
            code = exit_code_for([r.outcome for r in results], aborted)
            summary = {o.value: sum(r.outcome is o for r in results) for o in Outcome}
            log.write("run_finished", exit_code=code, summary=summary, aborted=aborted, reason=reason)
            log.close()
            try:
                hook.arto_run_finished(run=info, results=results, exit_code=code)
            finally:
                _close(self.robot)
        return RunOutcome(results, code, aborted, reason, self.work_dir, self.run_id)

    # ---- one step -----------------------------------------------------------------------------------------------
    def _run_step(self, step: Step, info: RunInfo, log: RunLog) -> StepResult:
        comp = self.procedure.cockpit.components[step.component]
        ct = self.types[comp.type]
        state = self.states[comp.id]
        expected = self._expected_class(step, comp, ct, state)
        earlier: list[dict[str, Any]] = []
        for attempt in range(1, step.retries + 2):
            self.plugins.hook.arto_step_started(run=info, step=step, attempt=attempt)
            log.write("step_started", step_id=step.id, attempt=attempt)
            res = self._attempt(step, comp, ct, state, expected, attempt, log)
            if res.outcome is not Outcome.INCONCLUSIVE or attempt > step.retries or self.interrupted:
                res.attempts = earlier
                break
            earlier.append(res.to_dict())
        self._update_state(step, comp, ct, state, res)
        return res

    def _attempt(self, step: Step, comp: Component, ct: ComponentType, state: Any, expected: int, attempt: int,
                 log: RunLog) -> StepResult:
        res = StepResult(step_id=step.id, outcome=Outcome.ERROR, component=comp.id, action=step.action,
                         requirement=step.requirement, attempt=attempt, expected_class=expected, state_before=state)
        spec = ct.approach(comp, step.action, step.args)
        limits = self._limits(comp)
        free = Supervisor(Limits(min(FREE_MOTION_FORCE_N, limits.max_force_n), limits.max_torque_nm,
                                 limits.workspace_min, limits.workspace_max), what=f"approach to {comp.id}")
        recorder = Recorder()
        ctx = None
        t_start = time.perf_counter()
        timings: dict[str, float] = {}
        fault = self.faults.get(step.id)
        try:
            q_now = self.robot.state().q
            plan = self.planner.plan_approach(q_now, comp, self.states, spec)
            res.planning = dict(plan.figures())
            timings["planning_s"] = time.perf_counter() - t_start
            tracking = stream_trajectory(self.robot, plan.move.q, free)
            entry = stream_trajectory(self.robot, plan.entry.q, free)
            res.planning["tracking"] = {"approach": tracking, "entry": entry}
            timings["approach_robot_s"] = tracking["robot_time_s"] + entry["robot_time_s"]
            self.robot.zero_ft_sensor()
            if fault and hasattr(self.robot, "set_fault"):
                # faults that depend on the target (a knob overturn, a lever obstruction) are sized from it
                self.robot.set_fault(comp.id, fault, action=step.action, args=step.args, state=state)
            if hasattr(self.robot, "reset_timing"):
                self.robot.reset_timing()  # loop statistics per recording, not since connect
            ctx = ActuationContext(robot=self.robot, component=comp, ctype=ct, action=step.action, args=step.args,
                                   state=state, approach=spec, supervisor=Supervisor(limits, what=comp.id),
                                   recorder=recorder)
            t_act = time.perf_counter()
            try:
                ct.actuate(ctx)
            finally:
                self.robot.force_mode_stop()
                if fault and hasattr(self.robot, "set_fault"):
                    self.robot.set_fault(comp.id, None)
            timings["actuation_s"] = time.perf_counter() - t_act
            timings["actuation_robot_s"] = len(recorder) * 0.002
            self._persist(step, comp, ct, state, attempt, recorder, ctx, res, log, fault)
            # The actuated control may have moved; the planner never counts the target's own body as an obstacle.
            retract = self.planner.plan_retract(self.robot.state().q, comp, self.states, spec)
            stream_trajectory(self.robot, retract.q, free)
        except RobotFault as exc:
            _stop(self.robot)
            if res.recording is None and len(recorder):
                self._persist(step, comp, ct, state, attempt, recorder, ctx, res, log, fault, error=exc.reason)
            res.outcome = Outcome.ERROR
            res.cause = exc.reason
            res.timings = timings
            return res
        except PlanningError as exc:
            _stop(self.robot)
            res.outcome = Outcome.ERROR
            res.cause = f"no safe motion: {exc.reason}"
            res.timings = timings
            return res
        except Exception as exc:  # a bug in a program or backend: stop, keep what was recorded, report it
            _stop(self.robot)
            log.write("software_fault", step_id=step.id, attempt=attempt, error=repr(exc),
                      traceback=traceback.format_exc())
            if res.recording is None and len(recorder):
                self._persist(step, comp, ct, state, attempt, recorder, ctx, res, log, fault,
                              error=f"software fault: {exc!r}")
            res.outcome = Outcome.ERROR
            res.cause = f"software fault in the {ct.name} program or robot backend: {exc!r}; robot stopped"
            res.timings = timings
            return res
        except KeyboardInterrupt:
            _stop(self.robot)
            self.interrupted = True
            if res.recording is None and len(recorder):
                self._persist(step, comp, ct, state, attempt, recorder, ctx, res, log, fault,
                              error="interrupted by the operator")
            res.outcome = Outcome.ERROR
            res.cause = INTERRUPTED + "; robot stopped"
            res.timings = timings
            return res
        t_val = time.perf_counter()
        try:
            verdict = self._validate(step, comp, ct, expected, res, log)
        except Exception as exc:  # a validator bug is a software fault of this step, not a crash of the run
            log.write("software_fault", step_id=step.id, attempt=attempt, error=repr(exc),
                      traceback=traceback.format_exc())
            res.outcome = Outcome.ERROR
            res.cause = f"validator failed: {exc}"
            res.timings = timings
            return res
        timings["validation_s"] = time.perf_counter() - t_val
        timings["total_s"] = time.perf_counter() - t_start
        res.timings = timings
        self._judge(res, verdict, comp, ct, step)
        return res

    def _persist(self, step, comp, ct, state, attempt, recorder, ctx, res, log, fault, error: str | None = None):
        """Write the recording before anything else can fail (also the partial one of a faulted step)."""
        meta = {
            "component": comp.id, "component_type": ct.name, "action": step.action, "args": step.args,
            "step_id": step.id, "attempt": attempt, "state_before": state, "backend": getattr(self.robot, "backend", "?"),
            "sample_rate_hz": 500, "seed": self.seed, "procedure": self.procedure.id, "run_id": self.run_id,
            "complete": error is None,
        }
        if error:
            meta["error"] = error
        if fault:
            meta["fault"] = fault
        if ctx is not None and ctx.notes:
            meta["program"] = ctx.notes
        if res.planning.get("tracking"):  # how closely the arm followed the planned samples on the way in
            meta["tracking"] = res.planning["tracking"]
        if hasattr(self.robot, "timing_stats"):
            meta["loop_timing"] = self.robot.timing_stats()
        if hasattr(self.robot, "ground_truth") and error is None:
            meta["ground_truth"] = self.robot.ground_truth(comp.id, step.action, step.args, state)
        rel = f"recordings/{step.id}_a{attempt}.npz"
        rec = recorder.to_recording(meta)
        sha = rec.save(self.work_dir / rel)
        res.recording, res.recording_sha256 = rel, sha
        log.write("recording_saved", step_id=step.id, attempt=attempt, file=rel, sha256=sha, samples=len(rec))
        self._last_recording = rec

    def _validate(self, step, comp, ct, expected, res, log) -> Verdict:
        validator = self._validator(ct, log)
        if validator is None:
            return Verdict(None, "", 0.0, abstain_reason=f"no validator installed for component type {ct.name}")
        return validator.validate(self._last_recording, component=comp, expected_class=expected,
                                  evidence_dir=self.work_dir / "evidence")

    def _validator(self, ct: ComponentType, log: RunLog) -> Any:
        if ct.name not in self.validators:
            v = self.plugins.validator_for(ct, self.model_dir)
            self.validators[ct.name] = v
            if v is not None:
                log.write("model_used", component_type=ct.name, model=v.info())
        return self.validators[ct.name]

    def _judge(self, res: StepResult, v: Verdict, comp: Component, ct: ComponentType, step: Step) -> None:
        res.class_index = v.class_index
        res.class_label = v.class_label or (ct.classes.get(v.class_index, "") if v.class_index is not None else None)
        res.confidence = v.confidence
        res.evidence = dict(v.evidence)
        fig = res.evidence.get("figure")
        if fig:  # the validator names its figure inside evidence_dir; the record wants run-relative paths
            res.evidence["figure"] = f"evidence/{Path(fig).name}"
        success = ct.success_class(comp, step.action, step.args, res.state_before)
        self._judge_verdict(res, v, comp, ct, step, success)
        negative = step.expect == "failure" or res.expected_class != success
        failure = program_failure(self._last_recording, negative_test=negative)
        if failure and res.outcome is Outcome.FAIL:
            res.cause = f"{res.cause}; the actuation program saw it too: {failure}"
        elif failure:  # the program's own sensors say the action did not happen: the validator cannot pass it
            said = f"{v.class_index}: {res.class_label}" if v.class_index is not None else "no class"
            res.outcome = Outcome.INCONCLUSIVE
            res.abstain_reason = f"actuation program: {failure}"
            res.cause = f"{res.abstain_reason} (validator: {said}, overruled)"

    def _judge_verdict(self, res: StepResult, v: Verdict, comp: Component, ct: ComponentType, step: Step,
                       success: int) -> None:
        if v.abstain_reason is not None or v.class_index is None:
            res.outcome = Outcome.INCONCLUSIVE
            res.abstain_reason = v.abstain_reason or "no class predicted"
            res.cause = f"validator abstained: {res.abstain_reason}"
            return
        if step.expect == "failure":
            ok = v.class_index != success
        else:
            ok = v.class_index == res.expected_class
        res.outcome = Outcome.PASS if ok else Outcome.FAIL
        if not ok:
            if step.expect == "failure":
                res.cause = f"expected the action to fail, but {comp.id} was {ct.classes.get(success, 'actuated')}"
            else:
                res.cause = ct.cause(v.class_index, comp, step.action, step.args)

    # ---- state bookkeeping ------------------------------------------------------------------------------------
    def _precondition_problem(self, step: Step) -> str | None:
        """The step's checks against the state the component is now believed in (an earlier step may have failed,
        so the procedure's assumed state no longer holds: e.g. toggling to ON a switch that stayed ON)."""
        if step.expect != "success":
            return None
        comp = self.procedure.cockpit.components[step.component]
        problems = self.types[comp.type].check_step(comp, step.action, step.args, self.states[comp.id])
        if not problems:
            return None
        return f"precondition not met in the current state ({self.states[comp.id]}): {problems[0][1]}"

    def _expected_class(self, step: Step, comp: Component, ct: ComponentType, state: Any) -> int:
        if isinstance(step.expect, int):
            return step.expect
        return ct.success_class(comp, step.action, step.args, state)

    def _update_state(self, step: Step, comp: Component, ct: ComponentType, state: Any, res: StepResult) -> None:
        if res.outcome in (Outcome.PASS, Outcome.FAIL) and res.class_index is not None:
            new = ct.state_after(comp, step.action, step.args, state, res.class_index)
        else:
            new = UNKNOWN
        res.state_after = new
        if new is UNKNOWN:
            self.unknown_since[comp.id] = step.id
        else:
            self.states[comp.id] = new

    # ---- helpers ----------------------------------------------------------------------------------------------
    def _needs_gripper(self) -> bool:
        for s in self.procedure.steps:
            comp = self.procedure.cockpit.components[s.component]
            if self.types[comp.type].approach(comp, s.action, s.args).grasp:
                return True
        return False

    def _limits(self, comp: Component) -> Limits:
        cp = self.procedure.cockpit
        f = comp.max_force_n if self.procedure.max_force_n is None else min(comp.max_force_n, self.procedure.max_force_n)
        t = comp.max_torque_nm if self.procedure.max_torque_nm is None else min(comp.max_torque_nm,
                                                                                 self.procedure.max_torque_nm)
        station = getattr(self.robot, "station", None)
        if station is not None:  # the station's own caps (real robot) bound everything else
            f = min(f, getattr(station, "max_force_n", f))
            t = min(t, getattr(station, "max_torque_nm", t))
        return Limits(f, t, cp.workspace_min, cp.workspace_max)

    def _go_home(self) -> None:
        cp = self.procedure.cockpit
        free = Supervisor(Limits(FREE_MOTION_FORCE_N, 5.0, cp.workspace_min, cp.workspace_max), what="return home")
        traj = self.planner.move(self.robot.state().q, cp.home_q, self.states)
        stream_trajectory(self.robot, traj.q, free)

    def _skipped(self, step: Step, why: str) -> StepResult:
        return StepResult(step_id=step.id, outcome=Outcome.SKIPPED, component=step.component, action=step.action,
                          requirement=step.requirement, cause=why)

    def _error(self, step: Step, why: str) -> StepResult:
        return StepResult(step_id=step.id, outcome=Outcome.ERROR, component=step.component, action=step.action,
                          requirement=step.requirement, cause=why)

    def _procedure_info(self) -> dict[str, Any]:
        p = self.procedure
        return {
            "id": p.id, "title": p.title, "file": str(p.file), "sha256": p.sha256,
            "requirements": [{"id": r.id, "text": r.text} for r in p.requirements],
            "steps": [{"id": s.id, "action": s.action, "component": s.component,
                       "component_type": p.cockpit.components[s.component].type, "args": s.args, "expect": s.expect,
                       "requirement": s.requirement, "note": s.note, "retries": s.retries} for s in p.steps],
        }

    def _cockpit_info(self) -> dict[str, Any]:
        c = self.procedure.cockpit
        return {"id": c.id, "title": c.title, "file": str(c.file), "sha256": c.sha256}

    def _station_info(self) -> dict[str, Any]:
        try:
            robot = self.robot.info()
        except Exception as exc:  # information only; never a reason to stop
            robot = {"error": str(exc)}
        return {"backend": getattr(self.robot, "backend", "?"), "robot": robot, "software": "arto-exec",
                "software_version": __version__, "git_commit": _git_commit(), "host": socket.gethostname(),
                "python": platform.python_version(), "platform": platform.platform()}


def _ready(robot: Robot) -> bool:
    try:
        return bool(robot.ready())
    except Exception:
        return False


def _stop(robot: Robot) -> None:
    try:
        robot.stop()
    except Exception:  # stop must never mask the fault being handled
        pass


def _close(robot: Robot) -> None:
    try:
        robot.close()
    except Exception:
        pass


def _user() -> str:
    try:
        return getpass.getuser()
    except Exception:
        return "unknown"


def _git_commit() -> str | None:
    here = Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.TimeoutExpired):
        return None


def work_dir_for(archive: Path, run_id: str) -> Path:
    return Path(archive) / ".incomplete" / run_id


