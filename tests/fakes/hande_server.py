"""A fake Robotiq URCap gripper socket on loopback, speaking the real ASCII protocol of port 63352.

The gripper it serves behaves in wall-clock time like a Hand-E: activation takes ``activation_s`` (STA 1, then 3),
fingers travel at a speed set by SPE (full stroke in ``stroke_s`` at SPE 255), an object at ``object_at`` (a POS
value) stops the fingers with OBJ 2 (closing) or 1 (opening), and ``fault`` puts the gripper in a fault state (FLT
code, no motion) when the next move starts. ``silent`` makes it accept requests and never answer.
"""

from __future__ import annotations

import socket
import socketserver
import threading
import time


class FakeHandE:
    def __init__(self, *, activation_s: float = 0.1, stroke_s: float = 0.1, object_at: int | None = None,
                 fault_on_move: int | None = None, newline: bool = False, flt_format: str = "{:02d}") -> None:
        self.activation_s = activation_s
        self.stroke_s = stroke_s
        self.object_at = object_at
        self.fault_on_move = fault_on_move
        self.newline = newline  # whether replies end with "\n" (the real URCap's "ack" does not)
        self.flt_format = flt_format
        self.silent = False
        self.requests: list[str] = []
        self._lock = threading.Lock()
        self.act = 0
        self.gto = 0
        self.atr = 0
        self.spe = 255
        self.frc = 0
        self.pre = 0
        self._pos_req = 0
        self.flt = 0
        self._sta = 0
        self._activation_t: float | None = None
        self._from = 0.0
        self._to = 0.0
        self._move_t = 0.0
        self._server: socketserver.ThreadingTCPServer | None = None

    # ---- the simulated gripper ----------------------------------------------------------------------------------
    def _sta_now(self, now: float) -> int:
        if self._sta == 1 and self._activation_t is not None and now - self._activation_t >= self.activation_s:
            self._sta = 3
        return self._sta

    def _motion(self, now: float) -> tuple[float, int]:
        """Finger position (POS units) and OBJ at ``now``."""
        if self._sta_now(now) != 3 or self.gto == 0:
            return self._from, 3 if self._sta == 3 else 0
        rate = 255.0 / self.stroke_s * max(self.spe, 1) / 255.0
        dist = self._to - self._from
        travelled = min(abs(dist), rate * (now - self._move_t))
        pos = self._from + travelled * (1 if dist >= 0 else -1)
        if self.object_at is not None and min(self._from, self._to) < self.object_at < max(self._from, self._to):
            if (pos >= self.object_at) if dist > 0 else (pos <= self.object_at):
                return float(self.object_at), 2 if dist > 0 else 1
        return pos, 3 if travelled >= abs(dist) else 0

    def _set(self, var: str, value: int, now: float) -> None:
        if var == "ACT":
            if value == 0:
                self.act, self._sta, self.gto, self.flt, self._activation_t = 0, 0, 0, 0, None
            elif self.act == 0:
                self.act, self._sta, self._activation_t = 1, 1, now
                self._from = self._to = 0.0
        elif var == "GTO":
            if value == 1:
                self._start_move(now)
            else:
                self._from, _ = self._motion(now)
                self.gto = 0
        elif var == "POS":
            self._pos_req = max(0, min(255, value))
        elif var == "SPE":
            self.spe = max(0, min(255, value))
        elif var == "FOR":
            self.frc = max(0, min(255, value))
        elif var == "ATR":
            self.atr = value

    def _start_move(self, now: float) -> None:
        if self.act == 0:
            self.flt = 0x07
            return
        if self._sta_now(now) != 3:
            self.flt = 0x05
            return
        if self.fault_on_move is not None:
            self.flt = self.fault_on_move
            return
        self._from, _ = self._motion(now)
        self._to = float(self._pos_req)
        self.pre = int(self._to)
        self._move_t = now
        self.gto = 1

    def _get(self, var: str, now: float) -> str:
        pos, obj = self._motion(now)
        values = {"ACT": self.act, "GTO": self.gto, "STA": self._sta_now(now), "SPE": self.spe, "FOR": self.frc,
                  "PRE": self.pre, "POS": int(round(pos)), "OBJ": obj if self.flt == 0 else 0}
        if var == "FLT":
            return f"FLT {self.flt_format.format(self.flt)}"
        if var not in values:
            return "?"
        return f"{var} {values[var]}"

    def handle(self, line: str) -> str:
        now = time.monotonic()
        with self._lock:
            self.requests.append(line)
            words = line.split()
            if len(words) >= 3 and words[0] == "SET" and len(words) % 2 == 1:
                pairs = list(zip(words[1::2], words[2::2]))
                # GTO last, as the URCap applies a combined request: position, speed and force before the motion.
                for var, value in sorted(pairs, key=lambda p: p[0] == "GTO"):
                    self._set(var, int(value), now)
                return "ack"
            if len(words) == 2 and words[0] == "GET":
                return self._get(words[1], now)
            return "?"

    # ---- the socket -------------------------------------------------------------------------------------------
    def start(self) -> tuple[str, int]:
        fake = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self) -> None:
                for raw in self.rfile:
                    line = raw.decode("ascii", "replace").strip()
                    if not line:
                        continue
                    reply = fake.handle(line)
                    if fake.silent:
                        continue
                    try:
                        self.wfile.write(reply.encode("ascii") + (b"\n" if fake.newline else b""))
                        self.wfile.flush()
                    except OSError:
                        return

        socketserver.ThreadingTCPServer.allow_reuse_address = True
        self._server = socketserver.ThreadingTCPServer(("127.0.0.1", 0), Handler)
        self._server.daemon_threads = True
        threading.Thread(target=self._server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        return self._server.server_address

    def stop(self) -> None:
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None


def free_port() -> int:
    """A loopback port nobody listens on (for the connection-refused case)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
