"""Robotiq Hand-E over the Robotiq URCap's ASCII socket (port 63352 on the UR controller).

The URCap answers ``SET VAR value [VAR value ...]`` with ``ack`` and ``GET VAR`` with ``VAR value``. Registers:
ACT (activate), GTO (go to), POS/SPE/FOR (0..255; POS 0 = open), STA (0 reset, 1 activating, 3 active), PRE (echo of
the requested position), OBJ (0 moving, 1 stopped on an object while opening, 2 while closing, 3 at the requested
position), FLT (fault code, 0 = none). Every failure to answer in time is a ``RobotFault`` with what to check.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

from ..errors import RobotFault

HANDE_PORT = 63352
STA_RESET, STA_ACTIVATING, STA_ACTIVE = 0, 1, 3
OBJ_MOVING, OBJ_OPENING_STOPPED, OBJ_CLOSING_STOPPED, OBJ_AT_POSITION = 0, 1, 2, 3

# gFLT codes from the Hand-E manual (the register is documented in hex).
FAULTS = {
    0x05: "action delayed: the activation (or reactivation) must finish first",
    0x07: "the activation bit must be set before this action",
    0x08: "maximum operating temperature exceeded: let the gripper cool down",
    0x09: "no communication for at least 1 s",
    0x0A: "supply voltage below the minimum",
    0x0B: "automatic release in progress",
    0x0C: "internal processor fault",
    0x0D: "activation fault: check that nothing obstructs the fingers",
    0x0E: "overcurrent triggered",
    0x0F: "automatic release completed",
}


def fault_text(code: int) -> str:
    return f"Hand-E fault 0x{code:02X}: {FAULTS.get(code, 'unknown fault code')}"


def _parse_code(text: str) -> int:
    # Decimal and hex spellings agree for every documented code ("14" and "0E" are both 0x0E).
    try:
        return int(text, 10)
    except ValueError:
        return int(text, 16)


def _fraction(name: str, value: float) -> int:
    v = float(value)
    if not 0.0 <= v <= 1.0:
        raise ValueError(f"Hand-E {name} must be within 0..1, got {value!r}")
    return int(round(v * 255))


class HandE:
    """The ``Gripper`` protocol on a Hand-E. Connects on first use; ``move`` returns when the fingers stop."""

    def __init__(self, host: str, port: int = HANDE_PORT, timeout: float = 2.0, *, activation_timeout: float = 10.0,
                 move_timeout: float = 5.0, poll_s: float = 0.01) -> None:
        self.host = host
        self.port = port
        self.timeout = timeout
        self.activation_timeout = activation_timeout
        self.move_timeout = move_timeout
        self.poll_s = poll_s
        self._sock: socket.socket | None = None
        self._buf = b""
        self._lock = threading.Lock()

    @property
    def where(self) -> str:
        return f"Hand-E at {self.host}:{self.port}"

    # ---- connection -------------------------------------------------------------------------------------------
    def connect(self) -> None:
        if self._sock is not None:
            return
        try:
            self._sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
        except OSError as exc:
            raise RobotFault(f"{self.where} does not accept a connection ({exc}): check that the Robotiq URCap is "
                             "installed and the gripper is plugged into the tool flange", code="gripper") from None
        self._sock.settimeout(self.timeout)
        self._buf = b""

    def close(self) -> None:
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.close()
            except OSError:
                pass

    # ---- the gripper protocol -----------------------------------------------------------------------------------
    def activate(self) -> None:
        """Reset (clears faults) and activate, waiting for STA 3; nothing to do when already active."""
        if self.get("ACT") == 1 and self.get("STA") == STA_ACTIVE and self.fault() == 0:
            return
        self.set(ACT=0, ATR=0)
        self._wait(lambda: self.get("STA") == STA_RESET, 2.0, "reset (STA 0)")
        self.set(ACT=1)
        self._wait(lambda: self.get("STA") == STA_ACTIVE, self.activation_timeout, "activation (STA 3)",
                   check_fault=True)

    def move(self, position: float, speed: float = 1.0, force: float = 0.5) -> None:
        pos, spe, frc = _fraction("position", position), _fraction("speed", speed), _fraction("force", force)
        if self.get("STA") != STA_ACTIVE:
            raise RobotFault(f"{self.where} is not activated: call activate() first", code="gripper")
        self.set(POS=pos, SPE=spe, FOR=frc, GTO=1)
        self._wait(lambda: self.get("PRE") == pos, self.timeout, f"the position request {pos}", check_fault=True)
        self._wait(lambda: self.get("OBJ") != OBJ_MOVING, self.move_timeout, "the end of the move", check_fault=True)

    def position(self) -> float:
        return self.get("POS") / 255.0

    def object_detected(self) -> bool:
        return self.get("OBJ") in (OBJ_OPENING_STOPPED, OBJ_CLOSING_STOPPED)

    def fault(self) -> int:
        return self.get("FLT")

    def status(self) -> dict[str, Any]:
        return {name: self.get(name) for name in ("ACT", "GTO", "STA", "OBJ", "FLT", "PRE", "POS")}

    # ---- the ASCII protocol -------------------------------------------------------------------------------------
    def set(self, **values: int) -> None:
        cmd = "SET " + " ".join(f"{k} {int(v)}" for k, v in values.items())
        reply = self._request(cmd)
        if reply != "ack":
            raise RobotFault(f"{self.where} answered {reply!r} to {cmd!r} instead of 'ack'", code="gripper")

    def get(self, var: str) -> int:
        reply = self._request(f"GET {var}")
        parts = reply.split()
        if len(parts) != 2 or parts[0] != var:
            raise RobotFault(f"{self.where} answered {reply!r} to 'GET {var}'", code="gripper")
        try:
            return _parse_code(parts[1])
        except ValueError:
            raise RobotFault(f"{self.where} answered {reply!r} to 'GET {var}': not a number", code="gripper") from None

    def _request(self, line: str) -> str:
        with self._lock:
            self.connect()
            assert self._sock is not None
            try:
                self._sock.sendall(line.encode("ascii") + b"\n")
                return self._read_reply(line)
            except socket.timeout:
                self.close()
                raise RobotFault(f"{self.where} did not answer {line!r} within {self.timeout:g} s",
                                 code="gripper") from None
            except OSError as exc:
                self.close()
                raise RobotFault(f"connection to the {self.where} lost ({exc})", code="gripper") from None

    def _read_reply(self, line: str) -> str:
        # Replies are not reliably newline-terminated ("ack" has none): one request, one reply, so a reply is
        # complete at a newline or as soon as what arrived has its full shape.
        want_get = line.startswith("GET")
        while True:
            if b"\n" in self._buf:
                reply, self._buf = self._buf.split(b"\n", 1)
                return reply.decode("ascii", "replace").strip()
            text = self._buf.decode("ascii", "replace").strip()
            if text and (len(text.split()) == 2 if want_get else text in ("ack", "?")):
                self._buf = b""
                return text
            assert self._sock is not None
            chunk = self._sock.recv(1024)
            if not chunk:
                raise OSError("the URCap closed the socket")
            self._buf += chunk

    def _wait(self, done, timeout: float, what: str, *, check_fault: bool = False) -> None:
        deadline = time.monotonic() + timeout
        while True:
            if done():
                return
            if check_fault:
                code = self.fault()
                if code not in (0, 0x05):  # 0x05: the request waits for the activation to end, not a failure
                    raise RobotFault(f"{self.where}: {fault_text(code)}", code="gripper")
            if time.monotonic() > deadline:
                raise RobotFault(f"{self.where}: no {what} within {timeout:g} s (status {self.status()})",
                                 code="gripper")
            time.sleep(self.poll_s)
