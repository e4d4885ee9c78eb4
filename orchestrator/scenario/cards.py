"""The thesis's card decks (Figure 6): parsed into changes, and one card formatted."""

from __future__ import annotations

import re

from orchestrator.scenario.checks import ScenarioError
from orchestrator.scenario.model import COMMANDS, Change

# Figure 6 columns: (field, first column, last column (1-based, inclusive), command or "time", kind)
CARD_FIELDS = (
    ("TT", 1, 10, "time", float), ("UC", 11, 20, "command_speed", float),
    ("ZORD", 21, 30, "ordered_depth", float), ("PORD", 31, 40, "ordered_pitch", float),
    ("DRORD", 41, 50, "rudder", float), ("C1", 51, 60, "c1", float), ("C2", 61, 70, "c2", float),
    ("IW1", 71, 75, "iw1", int), ("IW2", 76, 80, "iw2", int),
)
CARD_FACTORS = {"time": 1.0, **{name: f for name, (_, f, _) in COMMANDS.items()}}


_FORTRAN_REAL = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([EeDd][+-]?\d+)?$")


def _card_real(text: str) -> float:
    s = text.strip()
    if not s:
        return 0.0  # Fortran: a blank field reads as zero
    if not _FORTRAN_REAL.match(s):
        raise ValueError(f"{s!r} is not a number")
    mantissa, _, exponent = s.upper().replace("D", "E").partition("E")
    value = float(mantissa) if "." in mantissa else int(mantissa) / 10 ** 4  # F10.4: implied decimals
    return value * 10 ** int(exponent) if exponent else value


def _card_int(text: str) -> int:
    s = text.strip()
    if not s:
        return 0
    if not re.match(r"^[+-]?\d+$", s):
        raise ValueError(f"{s!r} is not an integer")
    return int(s)


def parse_cards(deck: str, where: str, duration: float) -> tuple[Change, ...]:
    """Figure-6 cards -> changes (SI). Errors name file:line:columns and the field."""
    changes = []
    for number, raw in enumerate(deck.splitlines(), start=1):
        line = raw.rstrip("\n\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if "\t" in line:
            raise ScenarioError(f"{where}:{number}: a tab in a fixed-column card; use spaces")
        if len(line) > 80:
            raise ScenarioError(f"{where}:{number}:81: card longer than 80 columns ({len(line)})")
        line = line.ljust(80)
        values = {}
        for name, first, last, target, kind in CARD_FIELDS:
            text = line[first - 1:last]
            try:
                value = _card_real(text) if kind is float else _card_int(text)
            except ValueError as exc:
                raise ScenarioError(f"{where}:{number}:{first}-{last}: field {name}: {exc}") from None
            values[target] = value
        for name, first, last, target, _ in CARD_FIELDS:
            if target in ("iw1", "iw2") and not 1 <= values[target] <= 5:
                raise ScenarioError(f"{where}:{number}:{first}-{last}: field {name}: weight selector "
                                    f"{values[target]} outside 1..5")
        t = values.pop("time")
        if not 0.0 <= t <= duration:
            continue  # thesis: a TT outside [0, FINTIME] means no change
        changes.append(Change(t, {k: v * CARD_FACTORS[k] if isinstance(v, float) else v
                                  for k, v in values.items()}))
    return tuple(sorted(changes, key=lambda c: c.time))


def format_card(time_s: float, values: dict[str, float | int]) -> str:
    """One Figure-6 card from SI command values (used to write the bundled decks and in tests)."""
    out = f"{time_s:10.4f}"
    for _name, first, last, target, kind in CARD_FIELDS[1:]:
        width = last - first + 1
        v = values[target]
        out += f"{int(v):{width}d}" if kind is int else f"{v / CARD_FACTORS[target]:{width}.4f}"
    return out
