"""Labelled training recordings from the simulator: one standalone scene per recording, no planning needed.

A scene: a randomised arm configuration; a randomised component of the type placed where the tool is (its contact
point at the approach standoff along the TCP axis, with a small pose error); the type's own actuation program run
through an ``ActuationContext`` exactly as in a procedure run. The label is what the mechanism did
(``SimRobot.ground_truth``). Recording ``i`` of seed ``S`` uses ``np.random.SeedSequence(S).spawn(N)[i]`` alone, so
the files are the same bytes whatever the number of workers.

The type's plugin supplies the randomised scenario (``sim_scenario(rng, fault, target_class)`` -> params, state,
action, args) and, for ``--balanced``, the classes its nominal action can produce (``sim_nominal_classes``).
"""

from __future__ import annotations

import math
import multiprocessing
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...actuation import ActuationContext
from ...errors import RobotFault
from ...procedure.model import Component
from ...recording import SAMPLE_RATE_HZ, Recorder, Recording
from ..supervisor import Limits
from ..supervisor import Supervisor
from .mechanism import ToolGeometry
from .robot import SimRobot

# ---- randomisation of the scene (see docs/simulator.md for the reasons) -----------------------------------------
ARM_SPREAD_DEG = (60.0, 25.0, 25.0, 40.0, 40.0, 180.0)  # around the demo cockpit's home posture
MIN_JACOBIAN_CONDITION = 0.04
POSITION_ERROR_M = 0.0004  # std of the lateral approach error (planning, calibration of the cockpit model)
NORMAL_ERROR_M = 0.0003  # std along the normal
TILT_ERROR_RAD = math.radians(1.0)  # std of the panel normal against the tool axis
FINGER_RADIUS_M = (0.004, 0.006)
PAD_STIFFNESS_N_M = (0.8e4, 2e4)
PAD_TORSION_NM_RAD = (5.0, 15.0)
PAD_FRICTION = (0.7, 1.0)
CENTRING_STIFFNESS_N_M = (2e3, 8e3)
TCP_OFFSET_M = 0.20
NOMINAL_SHARE = 0.5  # without --balanced: nominal actions, the rest spread over the type's mechanism faults


@dataclass
class Scene:
    component: Component
    q: np.ndarray
    action: str
    args: dict
    state: Any
    fault: str | None
    intent_class: int | None
    tool: ToolGeometry
    drawn: dict


def mechanism_faults(ct: Any) -> list[str]:
    return [f.name for f in ct.faults.values() if not f.robot_level]


def pick_intent(ct: Any, rng: np.random.Generator, balanced: bool, index: int) -> tuple[str | None, int | None]:
    """The fault (or None) and the class aimed at. Balanced: class ``index mod n`` in turn, by a condition that
    is expected to produce it (the label is still what the physics does)."""
    faults = mechanism_faults(ct)
    if balanced:
        classes = sorted(ct.classes)
        c = classes[index % len(classes)]
        options: list[str | None] = [f for f in faults if ct.faults[f].expected_class == c]
        if c in getattr(ct, "sim_nominal_classes", ()):
            options.append(None)
        if not options:
            raise ValueError(f"no simulated condition of type {ct.name!r} produces class {c}")
        return options[int(rng.integers(len(options)))], c
    if not faults or rng.random() < NOMINAL_SHARE:
        return None, None
    return faults[int(rng.integers(len(faults)))], None


def random_arm(rng: np.random.Generator, tcp_offset_m: float = TCP_OFFSET_M) -> np.ndarray:
    from ...planning.ur5e import shared_model

    ur = shared_model(tcp_offset_m)
    home = np.deg2rad(np.asarray((-90.0, -100.0, 110.0, -100.0, -90.0, 0.0)))  # the demo cockpit's home
    spread = np.deg2rad(np.asarray(ARM_SPREAD_DEG))
    for _ in range(200):
        q = home + rng.uniform(-1.0, 1.0, 6) * spread
        p, _ = ur.fk(q)
        if math.hypot(p[0], p[1]) < 0.25 or p[2] < -0.35 or np.linalg.norm(p) > 0.8:
            continue
        J = ur.jacobian(q)
        s = np.linalg.svd(J, compute_uv=False)
        if s[-1] / s[0] >= MIN_JACOBIAN_CONDITION:
            return q
    raise RuntimeError("no well-conditioned arm configuration found")  # pragma: no cover


def _small_rotation(rng: np.random.Generator, std: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(rng.normal(0.0, std, 3)).as_matrix()


def make_scene(ct: Any, rng: np.random.Generator, *, fault: str | None, intent_class: int | None,
               tcp_offset_m: float = TCP_OFFSET_M) -> Scene:
    if not hasattr(ct, "sim_scenario"):
        raise ValueError(f"component type {ct.name!r} provides no sim_scenario: it cannot generate data")
    sc = ct.sim_scenario(rng, fault=fault, target_class=intent_class)
    return scene_for(ct, sc, rng, fault=fault, intent_class=intent_class, tcp_offset_m=tcp_offset_m)


def scene_for(ct: Any, sc: dict, rng: np.random.Generator, *, fault: str | None = None,
              intent_class: int | None = None, q: np.ndarray | None = None,
              tcp_offset_m: float = TCP_OFFSET_M) -> Scene:
    """The scene of a given scenario (``params``, ``state``, ``action``, ``args``, ``max_force_n``)."""
    from ...planning.ur5e import shared_model

    q = random_arm(rng, tcp_offset_m) if q is None else np.asarray(q, float)
    p, R = shared_model(tcp_offset_m).fk(q)
    # the component frame the tool meets: z against the tool axis, x along the tool x (tool_yaw 0), then the errors
    Rc = np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]]) @ _small_rotation(rng, TILT_ERROR_RAD)
    err = np.array([rng.normal(0.0, POSITION_ERROR_M), rng.normal(0.0, POSITION_ERROR_M),
                    rng.normal(0.0, NORMAL_ERROR_M)])
    comp = Component(id=f"SIM_{ct.name.upper()}", type=ct.name, position=np.zeros(3), rotation=Rc,
                     max_force_n=float(sc["max_force_n"]), max_torque_nm=float(sc.get("max_torque_nm", 2.0)),
                     params=sc["params"], state=sc["state"], name=f"simulated {ct.name}")
    spec = ct.approach(comp, sc["action"], sc["args"])
    contact = p - Rc[:, 2] * spec.standoff + Rc @ err
    comp.position = contact - (comp.contact_point(sc["state"]) - comp.position)
    tool = ToolGeometry(finger_radius_m=float(rng.uniform(*FINGER_RADIUS_M)),
                        pad_stiffness_n_m=float(rng.uniform(*PAD_STIFFNESS_N_M)),
                        pad_torsion_nm_rad=float(rng.uniform(*PAD_TORSION_NM_RAD)),
                        pad_friction=float(rng.uniform(*PAD_FRICTION)),
                        centring_stiffness_n_m=float(rng.uniform(*CENTRING_STIFFNESS_N_M)))
    drawn = {"q0": q.tolist(), "pose_error_m": err.tolist(), "normal": Rc[:, 2].tolist(),
             "tool": {"finger_radius_m": tool.finger_radius_m, "pad_stiffness_n_m": tool.pad_stiffness_n_m,
                      "pad_torsion_nm_rad": tool.pad_torsion_nm_rad, "pad_friction": tool.pad_friction,
                      "centring_stiffness_n_m": tool.centring_stiffness_n_m}}
    return Scene(comp, q, sc["action"], sc["args"], sc["state"], fault, intent_class, tool, drawn)


def simulate_one(type_name: str, seed: int, index: int, count: int, balanced: bool,
                 seq: np.random.SeedSequence | None = None) -> Recording:
    """Recording ``index`` of ``count`` for ``seed`` (its generator is the index-th child of the seed)."""
    from ...plugins import get_plugins

    ct = get_plugins().component_types[type_name]
    if seq is None:
        seq = np.random.SeedSequence(seed).spawn(count)[index]
    s_scene, s_robot = seq.spawn(2)
    rng = np.random.default_rng(s_scene)
    fault, intent = pick_intent(ct, rng, balanced, index)
    scene = make_scene(ct, rng, fault=fault, intent_class=intent)
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(s_robot), tcp_offset_m=TCP_OFFSET_M,
                     tool=scene.tool)
    return run_scene(ct, scene, robot, meta_extra={"seed": int(seed), "index": int(index)})


def run_scene(ct: Any, scene: Scene, robot: SimRobot, meta_extra: dict | None = None) -> Recording:
    comp = scene.component
    robot.gripper.activate()
    spec = ct.approach(comp, scene.action, scene.args)
    if spec.grasp:
        robot.gripper.move(0.0, 1.0, 0.5)
    robot.set_fault(comp.id, scene.fault, action=scene.action, args=scene.args, state=scene.state)
    robot._run_unrecorded(lambda: robot.cycles >= 25, 1.0)  # at rest before zeroing, as after an approach
    robot.zero_ft_sensor()
    p0 = np.array(robot.arm.pl)
    limits = Limits(max_force_n=float(comp.max_force_n), max_torque_nm=float(comp.max_torque_nm),
                    workspace_min=p0 - 0.5, workspace_max=p0 + 0.5)
    ctx = ActuationContext(robot=robot, component=comp, ctype=ct, action=scene.action, args=dict(scene.args),
                           state=scene.state, approach=spec, supervisor=Supervisor(limits, comp.id),
                           recorder=Recorder(4096))
    ctx.last = robot.state()
    error = None
    try:
        ct.actuate(ctx)
    except RobotFault as exc:
        robot.stop()
        error = {"code": exc.code, "reason": exc.reason}
    truth = robot.ground_truth(comp.id, scene.action, scene.args, scene.state)
    meta = {
        "label": truth["label"], "label_meaning": truth["label_meaning"], "component_type": ct.name,
        "action": scene.action, "args": scene.args, "state_before": scene.state, "final_state": truth["final_state"],
        "fault": scene.fault, "intent_class": scene.intent_class, "backend": "sim",
        "sample_rate_hz": SAMPLE_RATE_HZ, "robot_error": error, "notes": dict(ctx.notes),
        "params": {"component": comp.params, "max_force_n": comp.max_force_n, "max_torque_nm": comp.max_torque_nm,
                   "mechanism": truth["mechanism"], "robot": robot.info(), **scene.drawn},
        **(meta_extra or {}),
    }
    rec = ctx.recorder.to_recording(meta)
    if len(rec):  # seconds from the start of the recorded action, the first sample one interval in (as in ARTO)
        rec.t -= rec.t[0] - robot.clock.median_s
    return rec


def _work(job: tuple) -> str:
    type_name, seed, index, count, balanced, out = job
    rec = simulate_one(type_name, seed, index, count, balanced)
    path = Path(out) / f"{type_name}_{seed}_{index}.npz"
    rec.save(path)
    return str(path)


def generate(type_name: str, count: int, seed: int, out: str | os.PathLike, *, balanced: bool = False,
             workers: int | None = None, progress: Any = None) -> list[str]:
    """Write ``count`` recordings ``<type>_<seed>_<i>.npz`` into ``out``; returns their paths in index order."""
    Path(out).mkdir(parents=True, exist_ok=True)
    jobs = [(type_name, int(seed), i, int(count), bool(balanced), str(out)) for i in range(count)]
    workers = max(1, min(int(workers or os.cpu_count() or 1), count)) if count else 1
    if workers == 1:
        paths = []
        for job in jobs:
            paths.append(_work(job))
            if progress:
                progress(len(paths))
        return paths
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    with multiprocessing.get_context(method).Pool(workers) as pool:
        paths = []
        for path in pool.imap(_work, jobs, chunksize=max(1, min(8, count // (4 * workers) or 1))):
            paths.append(path)
            if progress:
                progress(len(paths))
    return paths



def trial(type_name: str, seed: int, *, fault: str | None = None, target_class: int | None = None) -> dict:
    """One randomised actuation of a type under a condition (used by the per-type tests and benchmarks): the
    label the physics produced, the class the condition is declared to produce and the recording."""
    from ...plugins import get_plugins

    ct = get_plugins().component_types[type_name]
    s_scene, s_robot = np.random.SeedSequence(seed).spawn(2)
    rng = np.random.default_rng(s_scene)
    scene = make_scene(ct, rng, fault=fault, intent_class=target_class)
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(s_robot), tool=scene.tool)
    rec = run_scene(ct, scene, robot)
    declared = (ct.faults[fault].expected_class if fault is not None
                else ct.success_class(scene.component, scene.action, scene.args, scene.state))
    return {"label": rec.meta["label"], "declared": int(declared), "recording": rec, "scene": scene}
