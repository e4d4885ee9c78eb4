"""A run's figures of merit (Summary), printed alone or side by side (compare)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fmu_common.units import FT, LB
from orchestrator.master import Result
from orchestrator.report.measures import (LIMIT_MARGIN, PLANE_MEAN_WINDOW_S, PLANE_TRIM_BAND, reversals, rms,
                                          rms_rate, time_above, time_within_for_good, trailing_mean)
from orchestrator.report.signals import (_TO_DEG, NA, command_series, ordered_depth, plane_limit, plane_or_order,
                                         sail_height, signal)

NOT_SETTLED = "not settled within the run"
HEADING_BAND_DEG = 1.0   # deg: the heading's settling band (issue 20: within +-1 deg of the order)


def _fmt(value, spec: str, unit: str = "") -> str:
    """A number with its unit, or "n/a" for what is not there (None, or not finite)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return NA
    text = format(value, spec)
    return f"{text} {unit}" if unit else text


@dataclass(frozen=True)
class Summary:
    """Figures of merit of a run, thesis units; None = the FMUs do not provide it (printed "n/a")."""

    depth_step_ft: float
    overshoot_ft: float
    settling_time_s: float | None   # after the last depth order change, into the band; None: not settled
    band_ft: float                  # +-max(1 ft, 2 % of the step)
    max_abs_pitch_deg: float | None
    max_abs_stern_deg: float | None
    max_abs_bow_deg: float | None
    stern_is_order: bool            # the plant gives no actual angle: the controller's order instead
    bow_is_order: bool
    speed_min_ftps: float | None
    speed_final_ftps: float | None
    busy_fraction: float | None     # mean controller compute time / sample period
    max_busy_fraction: float | None
    overruns: int | None
    max_cycles: int | None          # T-states of the longest control pass
    # over the measuring window, t >= window_start_s (Scenario.measuring_window_start); None: no samples
    window_start_s: float = 0.0
    depth_rms_error_ft: float | None = None    # depth - ordered depth
    pitch_rms_error_deg: float | None = None   # pitch - ordered pitch
    stern_rate_rms_degps: float | None = None  # the actual plane's sample-to-sample rate
    bow_rate_rms_degps: float | None = None
    stern_reversals_per_min: float | None = None   # report.reversals, hysteresis REVERSAL_HYSTERESIS
    bow_reversals_per_min: float | None = None
    # over the whole run
    stern_at_limit_s: float | None = None      # within LIMIT_MARGIN of the stop; None: no limit known
    bow_at_limit_s: float | None = None
    broach_s: float | None = None              # sail top above the surface; None: no sail height known
    least_submergence_ft: float | None = None  # least depth of the sail top below the surface
    first_broach_s: float | None = None        # first sample with the sail top above it; None: none
    # the last heading order change (issue 20); None: no heading order change, or no heading signal
    heading_step_deg: float | None = None          # the change, wrapped to -180..180 deg
    heading_overshoot_deg: float | None = None     # beyond the order in the direction of the step
    heading_settling_time_s: float | None = None   # after the change, into +-HEADING_BAND_DEG for good
    turn_depth_excursion_ft: float | None = None   # largest |depth - ordered depth| from the change on
    turn_pitch_excursion_deg: float | None = None  # largest |pitch - ordered pitch| from the change on
    # the trim system (issue 20), for a run out of trim or with the trim loop on; None: not such a run, or no
    # tank signals. A plane's steady angle is its mean over the trailing PLANE_MEAN_WINDOW_S.
    planes_trimmed_time_s: float | None = None     # until both steady angles stay within +-PLANE_TRIM_BAND
    steady_stern_deg: float | None = None          # the steady angles at the end
    steady_bow_deg: float | None = None
    trim_pumped_kg: float | None = None            # water the trim pump moved (forward tank, in and out)
    auxiliary_pumped_kg: float | None = None       # water pumped into and out of the auxiliary tank
    final_depth_error_ft: float | None = None      # depth - ordered depth at the last sample

    def settling_text(self) -> str:
        return NOT_SETTLED if self.settling_time_s is None else f"{self.settling_time_s:.1f} s"

    def plane_text(self, which: str) -> str:
        value = getattr(self, f"max_abs_{which}_deg")
        return _fmt(value, ".2f", "deg") + (" (order)" if getattr(self, f"{which}_is_order") else "")

    def _window_empty(self) -> bool:
        return self.depth_rms_error_ft is None and self.pitch_rms_error_deg is None

    def activity_text(self, which: str) -> str:
        rate, rev = getattr(self, f"{which}_rate_rms_degps"), getattr(self, f"{which}_reversals_per_min")
        limit = getattr(self, f"{which}_at_limit_s")
        order = " (order)" if getattr(self, f"{which}_is_order") else ""
        return (f"RMS rate {_fmt(rate, '.2f', 'deg/s')}, {_fmt(rev, '.1f')} reversals/min{order}; "
                f"at the limit {_fmt(limit, '.1f', 's')}")

    def lines(self) -> list[str]:
        why = "" if self.busy_fraction is not None else " (the controller reports no compute time)"
        busy = NA + why if self.busy_fraction is None else (
            f"{100 * self.busy_fraction:.2f} % of the sample period on average, "
            f"{100 * self.max_busy_fraction:.2f} % at most")
        return [
            f"depth step              {_fmt(self.depth_step_ft, '.2f', 'ft')}",
            f"overshoot               {_fmt(self.overshoot_ft, '.2f', 'ft')}",
            f"settling time           {self.settling_text()} (after the last depth order, band "
            f"+-{self.band_ft:.1f} ft)",
            f"largest |pitch|         {_fmt(self.max_abs_pitch_deg, '.2f', 'deg')}",
            f"largest |stern plane|   {self.plane_text('stern')}",
            f"largest |bow plane|     {self.plane_text('bow')}",
            f"speed min / final       {_fmt(self.speed_min_ftps, '.2f')} / {_fmt(self.speed_final_ftps, '.2f')} ft/s",
            f"controller busy         {busy}",
            f"overruns                {_fmt(self.overruns, 'd')}",
            f"longest control pass    {_fmt(self.max_cycles, ',d', 'T-states')}",
            f"measuring window        t >= {self.window_start_s:.1f} s (last order change + settling "
            f"allowance){': after the end of the run' if self._window_empty() else ''}",
            f"RMS depth / pitch error {_fmt(self.depth_rms_error_ft, '.3f', 'ft')} / "
            f"{_fmt(self.pitch_rms_error_deg, '.3f', 'deg')}",
            f"stern plane activity    {self.activity_text('stern')}",
            f"bow plane activity      {self.activity_text('bow')}",
            f"broaching               {_fmt(self.broach_s, '.1f', 's')} with the sail top above the surface"
            f"{'' if self.first_broach_s is None else f' (first at {self.first_broach_s:.1f} s)'}, "
            f"least submergence {_fmt(self.least_submergence_ft, '.2f', 'ft')}",
        ] + ([] if self.heading_step_deg is None else [
            f"heading step            {self.heading_step_deg:.2f} deg, overshoot "
            f"{_fmt(self.heading_overshoot_deg, '.2f', 'deg')}, settling time "
            f"{NOT_SETTLED if self.heading_settling_time_s is None else f'{self.heading_settling_time_s:.1f} s'}"
            f" (band +-{HEADING_BAND_DEG:g} deg)",
            f"during the turn         largest |depth error| {_fmt(self.turn_depth_excursion_ft, '.2f', 'ft')}, "
            f"largest |pitch error| {_fmt(self.turn_pitch_excursion_deg, '.2f', 'deg')}"]) + (
            [] if self.steady_bow_deg is None else self.trim_lines())

    def trim_lines(self) -> list[str]:
        trimmed = self.planes_trimmed_time_s
        return [
            f"planes trimmed          {'not within the run' if trimmed is None else f'{trimmed:.1f} s'} (both "
            f"planes' {PLANE_MEAN_WINDOW_S:g} s means within +-{PLANE_TRIM_BAND * _TO_DEG:g} deg for good)",
            f"steady planes at end    stern {self.steady_stern_deg:.2f} deg, bow {self.steady_bow_deg:.2f} deg",
            f"water pumped            trim {_mass_text(self.trim_pumped_kg)}, auxiliary "
            f"{_mass_text(self.auxiliary_pumped_kg)}",
            f"final depth error       {_fmt(self.final_depth_error_ft, '.2f', 'ft')}"]


def _mass_text(kg: float | None) -> str:
    return NA if kg is None else f"{kg:,.0f} kg ({kg / LB:,.0f} lb)"


# compare table rows: label, Summary -> cell text
COMPARE_ROWS = (
    ("depth step (ft)", lambda s: _fmt(s.depth_step_ft, ".2f")),
    ("overshoot (ft)", lambda s: _fmt(s.overshoot_ft, ".2f")),
    ("settling time (s)", lambda s: "not settled" if s.settling_time_s is None else f"{s.settling_time_s:.1f}"),
    ("largest |pitch| (deg)", lambda s: _fmt(s.max_abs_pitch_deg, ".2f")),
    ("largest |stern plane| (deg)", lambda s: _fmt(s.max_abs_stern_deg, ".2f") + " order" * s.stern_is_order),
    ("largest |bow plane| (deg)", lambda s: _fmt(s.max_abs_bow_deg, ".2f") + " order" * s.bow_is_order),
    ("speed min (ft/s)", lambda s: _fmt(s.speed_min_ftps, ".2f")),
    ("speed final (ft/s)", lambda s: _fmt(s.speed_final_ftps, ".2f")),
    ("controller busy, mean", lambda s: NA if s.busy_fraction is None else f"{s.busy_fraction:.2%}"),
    ("overruns", lambda s: _fmt(s.overruns, "d")),
    ("longest pass (T-states)", lambda s: _fmt(s.max_cycles, ",d")),
    ("window from (s)", lambda s: f"{s.window_start_s:.1f}"),
    ("RMS depth error (ft)", lambda s: _fmt(s.depth_rms_error_ft, ".3f")),
    ("RMS pitch error (deg)", lambda s: _fmt(s.pitch_rms_error_deg, ".3f")),
    ("stern RMS rate (deg/s)", lambda s: _fmt(s.stern_rate_rms_degps, ".2f")),
    ("stern reversals/min", lambda s: _fmt(s.stern_reversals_per_min, ".1f")),
    ("bow RMS rate (deg/s)", lambda s: _fmt(s.bow_rate_rms_degps, ".2f")),
    ("bow reversals/min", lambda s: _fmt(s.bow_reversals_per_min, ".1f")),
    ("stern at limit (s)", lambda s: _fmt(s.stern_at_limit_s, ".1f")),
    ("bow at limit (s)", lambda s: _fmt(s.bow_at_limit_s, ".1f")),
    ("broaching (s)", lambda s: _fmt(s.broach_s, ".1f")),
    ("least submergence (ft)", lambda s: _fmt(s.least_submergence_ft, ".2f")),
    ("first broach (s)", lambda s: _fmt(s.first_broach_s, ".1f")),
    ("heading overshoot (deg)", lambda s: _fmt(s.heading_overshoot_deg, ".2f")),
    ("heading settling time (s)", lambda s: _fmt(s.heading_settling_time_s, ".1f")),
    ("turn depth excursion (ft)", lambda s: _fmt(s.turn_depth_excursion_ft, ".2f")),
    ("turn pitch excursion (deg)", lambda s: _fmt(s.turn_pitch_excursion_deg, ".2f")),
    ("planes trimmed (s)", lambda s: _fmt(s.planes_trimmed_time_s, ".1f")),
    ("steady stern plane (deg)", lambda s: _fmt(s.steady_stern_deg, ".2f")),
    ("steady bow plane (deg)", lambda s: _fmt(s.steady_bow_deg, ".2f")),
    ("trim pump moved (kg)", lambda s: _fmt(s.trim_pumped_kg, ",.0f")),
    ("auxiliary pumped (kg)", lambda s: _fmt(s.auxiliary_pumped_kg, ",.0f")),
    ("final depth error (ft)", lambda s: _fmt(s.final_depth_error_ft, ".2f")),
)


def compare_lines(names: list[str], summaries: list[Summary]) -> list[str]:
    """The summaries of several runs side by side, one row per figure of merit."""
    rows = [(label, [cell(s) for s in summaries]) for label, cell in COMPARE_ROWS]
    width = max(12, *(len(n) for n in names), *(len(c) for _, cells in rows for c in cells))
    head = f"{'':28s}" + "".join(f"{n:>{width + 2}s}" for n in names)
    return [head] + [f"{label:28s}" + "".join(f"{c:>{width + 2}s}" for c in cells) for label, cells in rows]


def summarize(result: Result) -> Summary:
    sc = result.scenario
    t = result.time
    depth = signal(result, "depth") / FT   # a required role: the master refuses a map without it
    z0 = sc.initial["ordered_depth"] / FT
    depth_changes = [c for c in sc.changes if "ordered_depth" in c.values]
    z_final = sc.commands_at(sc.duration)["ordered_depth"] / FT
    step = z_final - z0
    t_last = depth_changes[-1].time if depth_changes else 0.0
    after = t >= t_last
    if step > 0:
        overshoot = max(0.0, float(np.max(depth[after]) - z_final))
    elif step < 0:
        overshoot = max(0.0, float(z_final - np.min(depth[after])))
    else:
        overshoot = float(np.max(np.abs(depth - z_final)))
    band = max(1.0, 0.02 * abs(step))
    outside = np.nonzero(after & ~(np.abs(depth - z_final) <= band))[0]   # a NaN depth counts as outside
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(t) - 1:
        settling = None  # still outside the band at the end
    else:
        settling = float(t[outside[-1] + 1] - t_last)

    def largest(role: str, k: float) -> float | None:
        values = signal(result, role)
        return None if values is None else float(np.max(np.abs(values))) * k

    stern, stern_is_order = plane_or_order(result, "stern_plane", "stern_plane_order")
    bow, bow_is_order = plane_or_order(result, "bow_plane", "bow_plane_order")
    speed = signal(result, "speed")
    ct = signal(result, "compute_time")
    over = signal(result, "overrun")
    cycles = signal(result, "cycles")
    h = sc.sample_period
    return Summary(**_steady_measures(result, stern, bow), **_event_measures(result, stern, bow),
        **_turn_measures(result), **_trim_measures(result, stern, bow),
        depth_step_ft=step, overshoot_ft=overshoot, settling_time_s=settling, band_ft=band,
        max_abs_pitch_deg=largest("pitch", _TO_DEG),
        max_abs_stern_deg=None if stern is None else float(np.max(np.abs(stern))) * _TO_DEG,
        max_abs_bow_deg=None if bow is None else float(np.max(np.abs(bow))) * _TO_DEG,
        stern_is_order=stern_is_order, bow_is_order=bow_is_order,
        speed_min_ftps=None if speed is None else float(np.min(speed)) / FT,
        speed_final_ftps=None if speed is None else float(speed[-1]) / FT,
        # [1:]: the value at t = 0 is from before the first control pass
        busy_fraction=None if ct is None else float(np.mean(ct[1:])) / h,
        max_busy_fraction=None if ct is None else float(np.max(ct[1:])) / h,
        overruns=None if over is None else int(np.sum(over[1:] > 0.5)),
        max_cycles=None if cycles is None else int(np.max(cycles[1:])))


def _steady_measures(result: Result, stern, bow) -> dict:
    """RMS errors and plane activity over the measuring window (the Summary's fields of that name)."""
    sc, t = result.scenario, result.time
    start = sc.measuring_window_start()
    keep = t >= start - 1e-9
    tw = t[keep]
    out = {"window_start_s": start}
    if not len(tw):
        return out
    ordered = ordered_depth(result)   # None: the map delivers no depth order, so there is no error
    if ordered is not None:
        out["depth_rms_error_ft"] = rms(signal(result, "depth")[keep] - ordered[keep]) / FT
    pitch = signal(result, "pitch")
    if pitch is not None:
        delivered = result.cmap.commands.get("ordered_pitch") is not None
        ordered_pitch = command_series(sc, "ordered_pitch", tw) if delivered else np.zeros(len(tw))
        out["pitch_rms_error_deg"] = rms(pitch[keep] - ordered_pitch) * _TO_DEG
    span = tw[-1] - tw[0]
    for which, plane in (("stern", stern), ("bow", bow)):
        if plane is None or len(tw) < 2:
            continue
        out[f"{which}_rate_rms_degps"] = rms_rate(tw, plane[keep]) * _TO_DEG
        # float(): a numpy span would make the measure np.float64 (written np.float64(..) by repr)
        out[f"{which}_reversals_per_min"] = reversals(plane[keep]) / float(span) * 60.0
    return out


def _event_measures(result: Result, stern, bow) -> dict:
    """Time at a plane limit and broaching over the whole run (the Summary's fields of that name)."""
    t, out = result.time, {}
    limit = plane_limit(result)
    for which, plane in (("stern", stern), ("bow", bow)):
        if plane is not None and limit is not None:
            out[f"{which}_at_limit_s"] = time_above(t, np.abs(plane), limit - LIMIT_MARGIN)
    height = sail_height(result)
    if height is not None:
        pitch = signal(result, "pitch")
        wave = signal(result, "wave_elevation")   # absent: the mean surface
        top = signal(result, "depth") - height * (np.cos(pitch) if pitch is not None else 1.0)
        submergence = top + (wave if wave is not None else 0.0)   # surface at earth z = -wave elevation
        out["broach_s"] = time_above(t, -submergence, 0.0)
        out["least_submergence_ft"] = float(np.min(submergence)) / FT
        broached = np.nonzero(submergence < 0)[0]
        out["first_broach_s"] = float(t[broached[0]]) if broached.size else None
    return out


def _turn_measures(result: Result) -> dict:
    """The heading autopilot's measures after the last heading order change (the Summary's fields of that
    name); none without a heading order change or a heading signal. Errors are wrapped to -180..180 deg."""
    sc, t = result.scenario, result.time
    changes = [c for c in sc.changes if "ordered_heading" in c.values]
    heading = signal(result, "heading")
    if not changes or heading is None or result.cmap.commands.get("ordered_heading") is None:
        return {}
    t_change = changes[-1].time
    after = t >= t_change - 1e-9
    final = sc.commands_at(sc.duration)["ordered_heading"]
    before = sc.commands_at(t_change - 1e-6)["ordered_heading"]   # the order before the change
    step = math.remainder(final - before, 2 * math.pi)
    error = np.remainder(heading - final + math.pi, 2 * math.pi) - math.pi
    out = {"heading_step_deg": step * _TO_DEG,
           "heading_overshoot_deg": max(0.0, float(np.max(math.copysign(1.0, step) * error[after]))) * _TO_DEG}
    outside = np.nonzero(after & ~(np.abs(error) <= math.radians(HEADING_BAND_DEG)))[0]
    out["heading_settling_time_s"] = (0.0 if outside.size == 0 else None if outside[-1] == len(t) - 1
                                      else float(t[outside[-1] + 1] - t_change))
    ordered = ordered_depth(result)
    if ordered is not None:
        out["turn_depth_excursion_ft"] = float(np.max(np.abs(signal(result, "depth")[after] - ordered[after]))) / FT
    pitch = signal(result, "pitch")
    if pitch is not None:
        delivered = result.cmap.commands.get("ordered_pitch") is not None
        ordered_pitch = command_series(sc, "ordered_pitch", t[after]) if delivered else np.zeros(len(t[after]))
        out["turn_pitch_excursion_deg"] = float(np.max(np.abs(pitch[after] - ordered_pitch))) * _TO_DEG
    return out


def _trim_measures(result: Result, stern, bow) -> dict:
    """The trim system's measures (the Summary's fields of that name); none for a run neither out of trim nor
    with the trim loop on, or without the planes' or the tanks' signals."""
    sc, t = result.scenario, result.time
    tanks = [result.signals.get(f"plant.{name}") for name in ("forward_trim_tank", "auxiliary_tank")]
    out_of_trim = sc.initial.get("trim_control") or sc.initial_excess_weight or sc.initial_excess_moment
    if not out_of_trim or stern is None or bow is None or any(tank is None for tank in tanks):
        return {}
    steady = [trailing_mean(t, plane, PLANE_MEAN_WINDOW_S) for plane in (stern, bow)]
    inside = (np.abs(steady[0]) <= PLANE_TRIM_BAND) & (np.abs(steady[1]) <= PLANE_TRIM_BAND)
    ordered = ordered_depth(result)
    return {"planes_trimmed_time_s": time_within_for_good(t, inside),
            "steady_stern_deg": float(steady[0][-1]) * _TO_DEG, "steady_bow_deg": float(steady[1][-1]) * _TO_DEG,
            # the trim pump moves water between the trim tanks: what leaves or enters the forward one
            "trim_pumped_kg": float(np.sum(np.abs(np.diff(tanks[0])))),
            "auxiliary_pumped_kg": float(np.sum(np.abs(np.diff(tanks[1])))),
            "final_depth_error_ft": None if ordered is None else
            float(signal(result, "depth")[-1] - ordered[-1]) / FT}
