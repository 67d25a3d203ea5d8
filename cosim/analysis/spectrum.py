"""Spectra of liquid loads (the seed's Fig. 2d) and the free-sloshing frequency of a step case.

``load_spectrum`` is the one-sided amplitude spectrum of each load channel after removing its
mean, Hann-windowed (amplitude-corrected) and zero-padded to 8x for a smooth curve; the
linear modal frequencies of the tank at the fill (:func:`cosim.pendulum.defaults.modes`) are
marked on the plot to show which sloshing modes a case excites.

``free_sloshing_frequency`` estimates the first-mode frequency of a step case from the lateral
force after the step: the FFT peak, refined by a least-squares fit of a damped cosine
``c + A exp(-s t) cos(2 pi f t + p)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CHANNELS = ("Fy", "Fz", "Mx")
UNITS = ("N", "N", "N m")


@dataclass
class Spectrum:
    """Amplitude spectra: ``freq_Hz`` (K,), ``amplitude`` (K, 3) in the channels' units."""

    freq_Hz: np.ndarray
    amplitude: np.ndarray

    def peak_Hz(self, channel: int = 0, f_min_Hz: float = 0.05) -> float:
        """Frequency of the largest peak above ``f_min_Hz``."""
        sel = self.freq_Hz >= f_min_Hz
        return float(self.freq_Hz[sel][np.argmax(self.amplitude[sel, channel])])


def load_spectrum(t_s: np.ndarray, loads: np.ndarray, t_start_s: float = 0.0, pad: int = 8) -> Spectrum:
    """Spectrum of ``loads`` (N, 3) sampled at ``t_s`` (uniform), from ``t_start_s`` on."""
    sel = t_s >= t_start_s
    x = loads[sel] - loads[sel].mean(axis=0)
    n = x.shape[0]
    if n < 8:
        raise ValueError(f"spectrum: {n} samples after t = {t_start_s} s; need at least 8")
    dt = float(np.median(np.diff(t_s)))
    w = np.hanning(n)
    nfft = pad * n
    X = np.fft.rfft(x * w[:, None], n=nfft, axis=0)
    amp = 2.0 * np.abs(X) / w.sum()
    return Spectrum(np.fft.rfftfreq(nfft, dt), amp)


def free_sloshing_frequency(t_s: np.ndarray, fy: np.ndarray, t_start_s: float = 0.1) -> tuple[float, float]:
    """(frequency [Hz], damping ratio [-]) of the dominant free oscillation of ``fy`` after ``t_start_s``."""
    from scipy.optimize import curve_fit

    sel = t_s >= t_start_s
    t, y = t_s[sel] - t_s[sel][0], fy[sel]
    spec = load_spectrum(t, np.column_stack([y, y, y]), pad=16)
    f0 = spec.peak_Hz(0, f_min_Hz=max(0.05, 1.5 / max(t[-1], 1e-9)))
    c0 = float(y.mean())
    A0 = float(np.abs(y - c0).max())

    def model(tt: np.ndarray, c: float, A: float, s: float, f: float, p: float) -> np.ndarray:
        return c + A * np.exp(-s * tt) * np.cos(2 * math.pi * f * tt + p)

    best = None
    for p0 in np.linspace(0, 2 * math.pi, 4, endpoint=False):
        try:
            popt, _ = curve_fit(model, t, y, p0=[c0, A0, 0.01, f0, p0], maxfev=4000)
        except RuntimeError:
            continue
        r = float(np.sum((model(t, *popt) - y) ** 2))
        if popt[3] > 0 and (best is None or r < best[0]):
            best = (r, popt)
    if best is None:
        return f0, float("nan")
    f, s = float(best[1][3]), float(best[1][2])
    return f, s / (2 * math.pi * f)


def plot_spectrum(spec: Spectrum, modal_Hz: list[float], title: str, path: Path, f_max_Hz: float = 3.0) -> Path:
    """Write the three channels' spectra with the modal frequencies marked (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    sel = spec.freq_Hz <= f_max_Hz
    for j, ax in enumerate(axes):
        ax.plot(spec.freq_Hz[sel], spec.amplitude[sel, j], lw=1.2)
        for i, f in enumerate(modal_Hz):
            if f <= f_max_Hz:
                ax.axvline(f, color="C3", ls="--", lw=0.8)
                if j == 0:
                    ax.text(f, ax.get_ylim()[1] * 0.9, f" mode {i + 1}\n {f:.3f} Hz", color="C3", fontsize=8,
                            va="top")
        ax.set_ylabel(f"|{CHANNELS[j]}| [{UNITS[j]}]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("frequency [Hz]")
    axes[0].set_title(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
