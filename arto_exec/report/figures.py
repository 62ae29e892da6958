"""The raw-signal figure of a step, for the HTML report when the validator left no figure of its own."""

from __future__ import annotations

import io

import numpy as np

from ..recording import Recording

FORCE_LABELS = ("Fx", "Fy", "Fz")
TORQUE_LABELS = ("Tx", "Ty", "Tz")


def wrench_png(rec: Recording, title: str) -> bytes:
    """PNG of the recorded TCP wrench (base frame, as the controller reports it): forces above, torques below.

    Uses the object-oriented Agg canvas, so it neither needs nor changes pyplot's global backend.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 3.6), dpi=90)
    FigureCanvasAgg(fig)
    ax_f, ax_t = fig.subplots(2, 1, sharex=True)
    t = np.asarray(rec.t, dtype=float)
    w = np.asarray(rec.wrench, dtype=float)
    for i, label in enumerate(FORCE_LABELS):
        ax_f.plot(t, w[:, i], lw=0.8, label=label)
    for i, label in enumerate(TORQUE_LABELS):
        ax_t.plot(t, w[:, 3 + i], lw=0.8, label=label)
    ax_f.set_ylabel("force [N]", fontsize=8)
    ax_t.set_ylabel("torque [N m]", fontsize=8)
    ax_t.set_xlabel("time [s]", fontsize=8)
    for ax in (ax_f, ax_t):
        ax.legend(fontsize=7, loc="upper right", ncol=3)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.13, hspace=0.12)  # tight_layout costs 3x more
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()
