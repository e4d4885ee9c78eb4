"""The seaway measures, small and checkable by hand (tests/test_measures.py)."""

from __future__ import annotations

import numpy as np

from fmu_common.units import DEG

REVERSAL_HYSTERESIS = 0.1 * DEG   # rad: a plane must move back this far to count as a reversal
LIMIT_MARGIN = 1.0 * DEG          # rad: "at the limit" = within this of the stop (the dead zone is 0.5 deg)
# the planes' steady angle: their mean over a trailing minute. Sample by sample the planes dither by up to
# +-5 deg about it whenever they carry a load, with or without the trim loop: the depth loop turns one count
# (1 in) of depth into about 1.7 deg of bow plane (docs/orchestrator.md "Out of trim")
PLANE_MEAN_WINDOW_S = 60.0        # s
PLANE_TRIM_BAND = 1.0 * DEG       # rad: issue 20's "mean planes within +-1 deg"


def rms(values: np.ndarray) -> float | None:
    """Root mean square, None for no values."""
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else None


def rms_rate(times: np.ndarray, angle: np.ndarray) -> float | None:
    """RMS of the sample-to-sample rate (unit of `angle` per s); None with fewer than two samples."""
    return rms(np.diff(angle) / np.diff(times)) if len(times) > 1 else None


def reversals(angle: np.ndarray, hysteresis: float = REVERSAL_HYSTERESIS) -> int:
    """How often the motion reverses: after moving one way, the angle comes back more than `hysteresis`
    from its extreme (so moves smaller than the hysteresis never count, and a sine of amplitude above
    hysteresis / 2 reverses twice per period)."""
    count, direction = 0, 0
    extreme = start = float(angle[0]) if len(angle) else 0.0
    for x in angle[1:]:
        x = float(x)
        if direction == 0:                      # not yet moved beyond the hysteresis from the start
            if abs(x - start) > hysteresis:
                direction, extreme = (1 if x > start else -1), x
        elif (x - extreme) * direction > 0:     # further the same way
            extreme = x
        elif (extreme - x) * direction > hysteresis:
            count, direction, extreme = count + 1, -direction, x
    return count


def time_above(times: np.ndarray, values: np.ndarray, level: float) -> float:
    """s the piecewise-linear signal through the samples spends above `level`."""
    t0, t1, a, b = times[:-1], times[1:], values[:-1] - level, values[1:] - level
    both = (a > 0) & (b > 0)
    cross = (a > 0) != (b > 0)
    share = np.where(cross, np.maximum(a, b) / np.where(cross, np.abs(b - a), 1.0), 0.0)
    return float(np.sum((t1 - t0) * np.where(both, 1.0, share)))


def trailing_mean(times: np.ndarray, values: np.ndarray, window: float) -> np.ndarray:
    """Each sample's mean over the samples of the last `window` s (t - window < t_k <= t; shorter at the start)."""
    sums = np.concatenate(([0.0], np.cumsum(values, dtype=float)))
    first = np.searchsorted(times, times - window, side="right")
    last = np.arange(1, len(times) + 1)
    return (sums[last] - sums[first]) / (last - first)


def time_within_for_good(times: np.ndarray, inside: np.ndarray) -> float | None:
    """s from the start until `inside` holds at every later sample: 0 if it always holds, None if it does not
    hold at the last sample."""
    outside = np.nonzero(~inside)[0]
    if outside.size == 0:
        return 0.0
    return None if outside[-1] == len(times) - 1 else float(times[outside[-1] + 1] - times[0])
