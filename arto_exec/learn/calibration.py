"""Temperature scaling (Guo et al. 2017) fitted on the validation split, and the measures it is judged by."""

from __future__ import annotations

import numpy as np
import torch


def softmax(logits: np.ndarray, temperature: float = 1.0) -> np.ndarray:
    z = np.asarray(logits, dtype=float) / temperature
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def nll(logits: np.ndarray, labels: np.ndarray, temperature: float = 1.0) -> float:
    """Mean negative log-likelihood of the true labels."""
    p = softmax(logits, temperature)
    return float(-np.mean(np.log(np.clip(p[np.arange(len(labels)), labels], 1e-300, None))))


def fit_temperature(logits: np.ndarray, labels: np.ndarray, bounds: tuple[float, float] = (0.05, 20.0)) -> float:
    """The T > 0 minimising the validation NLL of softmax(logits / T) (golden-section search on log T: the NLL is
    convex in 1/T, so this finds the optimum without a torch optimiser's settings)."""
    lo, hi = np.log(bounds[0]), np.log(bounds[1])
    f = lambda lt: nll(logits, labels, float(np.exp(lt)))  # noqa: E731
    g = (np.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(80):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return float(np.exp((a + b) / 2))


def expected_calibration_error(probs: np.ndarray, labels: np.ndarray, bins: int = 10) -> float:
    conf = probs.max(axis=1)
    correct = probs.argmax(axis=1) == labels
    edges = np.linspace(0, 1, bins + 1)
    ece = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (conf > lo) & (conf <= hi)
        if m.any():
            ece += m.mean() * abs(correct[m].mean() - conf[m].mean())
    return float(ece)


def logits_of(model: torch.nn.Module, x: torch.Tensor, s: torch.Tensor | None = None, batch: int = 256
              ) -> tuple[np.ndarray, np.ndarray]:
    """(logits, penultimate features) of a data set, in eval mode, without gradients."""
    model.eval()
    outs, feats = [], []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            f = model.features(x[i:i + batch], None if s is None else s[i:i + batch])
            feats.append(f)
            outs.append(model.out(f))
    return torch.cat(outs).numpy().astype(float), torch.cat(feats).numpy().astype(float)
