"""Per-DOF statistics of a motion record and the most probable maximum (simulation.md §8, §9.3).

The same five numbers (results variables ``eta_mean``, ``eta_std``, ``eta_max``, ``eta_mpm``,
``eta_tz``) come from a time series (:func:`record_statistics`) or from the spectral
moments (:mod:`.spectral`):

* ``mean``;
* ``std``, the standard deviation sigma about the mean;
* ``max``, the largest excursion |x - mean| in the record (NaN in the spectral method);
* ``zero_crossing_period`` T_z, the mean zero-up-crossing period of x - mean
  (time domain: window / number of up-crossings; spectral: 2 pi sqrt(m0/m2) in encounter frequency);
* ``most_probable_maximum`` sigma sqrt(2 ln N), N = window / T_z cycles: the mode of the largest of
  N Rayleigh-distributed amplitudes of a narrow-banded Gaussian process. ``max`` looks at both
  signs (about 2N extremes), so it tends to exceed the MPM by a few per cent.
"""

from __future__ import annotations

import numpy as np

NAMES = ("mean", "std", "max", "most_probable_maximum", "zero_crossing_period")
# the results variables of the motion statistics (eta_*: room for other quantities later)
VARIABLES = {"mean": "eta_mean", "std": "eta_std", "max": "eta_max", "most_probable_maximum": "eta_mpm",
             "zero_crossing_period": "eta_tz"}
LONG_NAMES = {
    "mean": "mean of the motion over the statistics window",
    "std": "standard deviation of the motion",
    "max": "largest excursion |x - mean| in the record",
    "most_probable_maximum": "most probable maximum amplitude sigma sqrt(2 ln N) for N = window / T_z cycles",
    "zero_crossing_period": "mean zero-up-crossing period of x - mean",
}
UNITS = {"zero_crossing_period": "s"}
MOTION_UNITS = "m (translations), rad (rotations)"


def most_probable_maximum(sigma, cycles):
    """sigma sqrt(2 ln N); NaN where N <= 1 (fewer than one cycle has no maximum to speak of)."""
    sigma = np.asarray(sigma, float)
    cycles = np.asarray(cycles, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cycles > 1, sigma * np.sqrt(2 * np.log(np.where(cycles > 1, cycles, 2.0))), np.nan)


def record_statistics(x, dt: float) -> dict:
    """Statistics of uniformly sampled records ``x`` (n_samples, n_dof), step ``dt`` (s)."""
    x = np.asarray(x, float)
    window = dt * (x.shape[0] - 1)
    mean = x.mean(axis=0)
    dev = x - mean
    std = dev.std(axis=0)
    largest = np.abs(dev).max(axis=0)
    up = ((dev[:-1] < 0) & (dev[1:] >= 0)).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tz = np.where(up > 0, window / np.where(up > 0, up, 1), np.nan)
    return {"mean": mean, "std": std, "max": largest,
            "most_probable_maximum": most_probable_maximum(std, window / tz),
            "zero_crossing_period": tz}
