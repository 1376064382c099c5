"""The text syntax of a campaign's specs: ``key=value`` items, numbers, and their messages.

Shared by the specs of what each run draws (:mod:`~parallel_adaptive.experiments.campaigns.draws`)
and of the campaign itself (:mod:`~parallel_adaptive.experiments.campaigns.spec`);
:func:`format_number` prints numbers back so that they read back as the same float.
"""

from __future__ import annotations

import math

from .errors import CampaignSpecError

#: The text syntax of each spec, as the messages and the command line's help give it.
SYNTAX = {
    "perturb": "lengths=0.05,masses=0.1 (relative half-widths in [0, 1); a length or link name sets its own, "
               "e.g. l0=0; start=0.05 shifts each active start coordinate by up to 0.05 rad or m)",
    "noise": "q=1e-4,v=1e-3,x=1e-5,x_dot=1e-4 (standard deviations >= 0 of some of q, v, x, x_dot)",
    "fault": "t=5,gain=0.5[,joint=A[+E]] (t [s] >= 0 and gain >= 0, each a number or a range LOW..HIGH)",
    "torque_limit": "2.0 or LOW..HIGH (a positive number, N·m for a revolute actuator and N for a prismatic one, "
                    "or a range drawn per run)",
    "controller": "NAME[:option=value,...], e.g. backstepping:projection=0.5",
}


def format_number(value: float) -> str:
    """Shortest text that reads back as the same float (``0.05``, ``1e-05``)."""
    short = format(value, "g")
    return short if float(short) == value else repr(float(value))


def parse_pairs(option: str, text: str) -> list[tuple[str, str]]:
    """``key=value`` items of a comma-separated spec; [] for '' or 'none'.

    Args:
        option: The spec the text belongs to (a key of :data:`SYNTAX`), for the message.
        text: The spec as given.

    Raises:
        CampaignSpecError: Not text, an item that is not ``key=value``, or a key given twice.
    """
    if not isinstance(text, str):
        raise CampaignSpecError(option, text, "expected text", SYNTAX[option])
    text = text.strip()
    if text.lower() in ("", "none"):
        return []
    items, seen = [], set()
    for part in text.split(","):
        key, sep, value = (s.strip() for s in part.partition("="))
        if not sep or not key or not value:
            raise CampaignSpecError(option, text, f"'{part.strip()}' is not key=value", SYNTAX[option])
        if key in seen:
            raise CampaignSpecError(option, text, f"'{key}' is given twice", SYNTAX[option])
        seen.add(key)
        items.append((key, value))
    return items


def parse_number(option: str, text: object, key: str, value: object, low: float = 0.0, high: float = math.inf,
                 strict: bool = False) -> float:
    """A finite number in [low, high) (or (low, high) when strict).

    Args:
        option: The spec the value belongs to (a key of :data:`SYNTAX`), for the message.
        text: The whole spec as given, for the message.
        key: The item's name in the spec, for the message.
        value: The item's value (text or a number).
        low: The lower bound, included unless ``strict``.
        high: The upper bound, excluded.
        strict: Exclude ``low`` too.

    Raises:
        CampaignSpecError: Not a finite number, or out of the bounds.
    """
    try:
        number = float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError):
        number = math.nan
    bad = not math.isfinite(number) or number < low or (strict and number == low) or number >= high
    if bad:
        bounds = f"{'>' if strict else '>='} {format_number(low)}" + (f" and < {format_number(high)}"
                                                                       if math.isfinite(high) else "")
        raise CampaignSpecError(option, text, f"{key} must be a number {bounds}, got {value!r}", SYNTAX[option])
    return number
