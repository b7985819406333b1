"""Gearbox ratios as the user gives them: ``"START:STOP:STEP"`` or a list
(:func:`parse_ratios`, :func:`as_ratios`; a range of any input:
:func:`value_range`), and the ratios of the report's
sweep of traversal time (:func:`parse_sweep_ratios`, :func:`sweep_ratios`:
denser about the slip onset and the least-time ratio)."""

from __future__ import annotations

import math
import re

import numpy as np

from cvtsim.errors import ParameterError

#: Most ratios one sweep may hold (and most values a range of any input
#: gives). A run takes milliseconds to tens of milliseconds, so 1e5 runs are
#: already minutes to an hour; more is a typo.
MAX_RATIOS = 100_000

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"


# -- parsing ratios ------------------------------------------------------------

def parse_ratios(text: str) -> np.ndarray:
    """Gearbox ratios from ``"START:STOP:STEP"`` or ``"R1,R2,..."``.

    A range includes STOP when it falls on the grid (within 1e-9 of a step,
    float rounding of the decimal input); a list keeps the order given.

    >>> parse_ratios("7:8:0.25").tolist()
    [7.0, 7.25, 7.5, 7.75, 8.0]
    >>> parse_ratios("8.03, 7.23").tolist()
    [8.03, 7.23]

    Raises :class:`ParameterError` (field ``ratios``) for an empty text, a
    value that is not a number, a ratio that is not positive, a reversed
    range, a step that is not positive or more than :data:`MAX_RATIOS` ratios.
    """
    allowed_form = ("'START:STOP:STEP' (e.g. '6:10:0.1') or a comma-separated list "
                    "'R1,R2,...' of positive gearbox ratios")
    if not isinstance(text, str):
        raise ParameterError("ratios", text, "must be text: " + allowed_form)
    body = text.strip()
    if not body:
        raise ParameterError("ratios", text, "is empty; give " + allowed_form)

    def number(item, what):
        item = item.strip()
        if not re.fullmatch(_NUMBER, item):
            raise ParameterError("ratios", text,
                                 f"{what} {item!r} is not a number; give " + allowed_form)
        value = float(item)
        if not math.isfinite(value):
            raise ParameterError("ratios", text, f"{what} must be finite")
        return value

    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3:
            raise ParameterError("ratios", text,
                                 "a range needs exactly three parts, START:STOP:STEP")
        start, stop, step = (number(p, w) for p, w in zip(parts, ("START", "STOP", "STEP")))
        if start <= 0:
            raise ParameterError("ratios", text,
                                 f"START = {start:g}: gearbox ratios must be greater than zero")
        return value_range(start, stop, step, field="ratios", text=text, noun="ratios")

    items = body.split(",")
    if len(items) > MAX_RATIOS:
        raise ParameterError("ratios", text,
                             f"gives {len(items)} ratios; at most {MAX_RATIOS} are allowed")
    values = []
    for item in items:
        if not item.strip():
            raise ParameterError("ratios", text, "has an empty item; give " + allowed_form)
        value = number(item, "ratio")
        if value <= 0:
            raise ParameterError("ratios", text,
                                 f"ratio {value:g}: gearbox ratios must be greater than zero")
        values.append(value)
    return np.array(values, dtype=float)


def value_range(start: float, stop: float, step: float, *, field: str = "ratios",
                text=None, noun: str = "values") -> np.ndarray:
    """The values ``START, START + STEP, ...`` up to ``STOP`` (included when it
    falls on the grid, within 1e-9 of a step: float rounding of the decimal
    input), of any sign: what an input allows is checked where it is used.

    >>> value_range(-100, 100, 50).tolist()
    [-100.0, -50.0, 0.0, 50.0, 100.0]

    Raises :class:`ParameterError` (``field``, ``text`` as its value, default
    the range) for a reversed range, a step that is not positive, or more
    than :data:`MAX_RATIOS` values (``noun``: what the message calls them).
    """
    text = f"{start:g}:{stop:g}:{step:g}" if text is None else text
    if stop < start:
        raise ParameterError(field, text,
                             f"reversed range: STOP = {stop:g} is below START = {start:g}")
    if step <= 0:
        raise ParameterError(field, text,
                             f"STEP = {step:g}: the step must be greater than zero")
    # 1e-9 of a step absorbs the rounding of decimal inputs such as 0.1.
    steps = (stop - start) / step
    if not steps < MAX_RATIOS:  # also catches an infinite count (a tiny step)
        raise ParameterError(field, text,
                             f"gives more than {MAX_RATIOS} {noun}; at most "
                             f"{MAX_RATIOS} are allowed")
    count = math.floor(steps + 1e-9) + 1
    if count > MAX_RATIOS:
        raise ParameterError(field, text,
                             f"gives {count} {noun}; at most {MAX_RATIOS} are allowed")
    values = start + step * np.arange(count, dtype=float)
    if abs(steps - (count - 1)) <= 1e-9:
        values[-1] = stop
    return values


def as_ratios(ratios) -> np.ndarray:
    """Ratios from text (see :func:`parse_ratios`) or any sequence of numbers."""
    if isinstance(ratios, str):
        return parse_ratios(ratios)
    try:
        array = np.atleast_1d(np.asarray(ratios, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError("ratios", ratios, "must be numbers (positive gearbox ratios)") from None
    if array.ndim != 1 or array.size == 0:
        raise ParameterError("ratios", ratios, "must be a non-empty list of gearbox ratios")
    if array.size > MAX_RATIOS:
        raise ParameterError("ratios", f"{array.size} ratios", f"at most {MAX_RATIOS} are allowed")
    if not np.all(np.isfinite(array)) or not np.all(array > 0):
        raise ParameterError("ratios", ratios, "gearbox ratios must be finite and greater than zero")
    return array


# -- the report's sweep --------------------------------------------------------------

#: Ratios of the report's sweep between START and STOP when no step is given:
#: spaced geometrically (as the least-time search's coarse sweep, 7 % apart
#: over its factor of 9), before the points about the onset and the optimum.
SWEEP_POINTS = 33

#: Relative offsets of the extra ratios either side of the slip onset and of
#: the least-time ratio: from 5e-5 (0.0004 at a ratio of 8, inside the
#: search's 1e-3) to 4 %, roughly geometric, so the curve is resolved where it
#: bends or jumps and the 7 % grid takes over beyond.
DENSE_OFFSETS = (5e-5, 2e-4, 1e-3, 4e-3, 0.015, 0.04)


def parse_sweep_ratios(text: str) -> np.ndarray:
    """The base ratios of the report's sweep from ``"START:STOP"``
    (:data:`SWEEP_POINTS` ratios spaced geometrically, both ends included),
    ``"START:STOP:STEP"`` or ``"R1,R2,..."`` (as :func:`parse_ratios`).
    Raises :class:`ParameterError` (field ``sweep_ratios``)."""
    try:
        if isinstance(text, str) and text.count(":") == 1:
            start, stop = parse_ratios(text.replace(":", ",")).tolist()
            if not stop > start:
                raise ParameterError("ratios", text, f"reversed range: STOP = {stop:g} is not "
                                     f"above START = {start:g}")
            return np.geomspace(start, stop, SWEEP_POINTS)
        ratios = parse_ratios(text)
        if np.unique(ratios).size < 2:
            raise ParameterError("ratios", text, "a sweep needs at least two different ratios; "
                                 "give " + "'START:STOP:STEP' (e.g. '6:10:0.1')")
        return ratios
    except ParameterError as error:
        allowed = str(error.allowed).replace(
            "'START:STOP:STEP' (e.g. '6:10:0.1')",
            "'START:STOP' (33 ratios spaced geometrically), 'START:STOP:STEP' (e.g. '6:10:0.1')")
        raise ParameterError("sweep_ratios", text, allowed) from None


def sweep_ratios(optimum, ratios=None) -> np.ndarray:
    """The gearbox ratios of the report's sweep of traversal time about
    ``optimum`` (a :class:`cvtsim.analysis.optimum.OptimumResult`), sorted:
    ``ratios`` (text as :func:`parse_sweep_ratios`, or numbers; default
    :data:`SWEEP_POINTS` spaced geometrically over the range of the
    least-time search's coarse sweep), and within their range the
    traction-limited ratio and the first slipping one (the onset lies
    between them), the least-time ratio, and each of these times
    ``1 -/+`` every :data:`DENSE_OFFSETS`: so the sweep shows the jump at the
    onset where it is and resolves the curve about the optimum."""
    if ratios is None:
        coarse = np.asarray(optimum.sweep.gearbox_ratio, dtype=float)
        base = np.geomspace(coarse.min(), coarse.max(), SWEEP_POINTS)
    elif isinstance(ratios, str):
        base = parse_sweep_ratios(ratios)
    else:
        base = as_ratios(ratios)
    lo, hi = float(base.min()), float(base.max())
    offsets = np.asarray(DENSE_OFFSETS, dtype=float)
    extra = []
    for centre in (optimum.traction_limited_ratio, optimum.min_time_ratio):
        if centre is not None:
            extra += [centre, *(centre * (1 - offsets)), *(centre * (1 + offsets))]
    if optimum.traction.slipping_ratio is not None:
        extra.append(optimum.traction.slipping_ratio)
    extra = np.asarray(extra, dtype=float)
    extra = extra[(extra >= lo) & (extra <= hi)]
    out = np.unique(np.concatenate([base, extra]))
    # The same ratio reached twice (the least-time ratio is often the
    # traction-limited one) differs in its last bits: keep one.
    keep = np.concatenate([[True], np.diff(out) > 1e-12 * out[1:]])
    return out[keep]
