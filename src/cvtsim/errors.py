"""Every error and warning cvtsim raises, in one place.

Each error's ``str()`` is one line that names the field, the value and what
is allowed; the command line prints it as ``cvtsim: error: <that line>`` and
exits with status 2.
"""

from __future__ import annotations

import json
import math

NOTHING = object()
"""A value not given (a missing key), as distinct from None."""


def show_short(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(show_short(v) for v in value) + "]"
    text = str(value)
    return text if len(text) <= 80 else text[:77] + "..."


class ParameterError(ValueError):
    """A parameter that is outside what the model allows.

    ``field`` is the nomenclature name, ``value`` what was given and
    ``allowed`` a short statement of what is allowed.
    """

    def __init__(self, field: str, value, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {show_short(value)}: {allowed}")

    def __reduce__(self):  # so that it crosses to and from worker processes whole
        return type(self), (self.field, self.value, self.allowed)


class CvtsimWarning(UserWarning):
    """A value that is valid but looks wrong (a diameter given as the tyre
    radius, say). The run goes on; the command line shows it as one line,
    ``cvtsim: warning: ...``."""


class UnitError(ParameterError):
    """A value that is not a number of the kind its field needs.

    ``field`` names the field (or option), ``value`` is the value as given,
    ``allowed`` says what is expected.
    """

    def __init__(self, field: str, value, allowed: str):
        super().__init__(field, value, allowed)
        # Show strings quoted, as they are written in a file.
        shown = repr(value) if isinstance(value, str) else value
        self.args = (f"{field} = {shown}: {allowed}",)


def show_value(value, limit: int = 80, _depth: int = 0) -> str:
    """A value as it would be written in TOML, shortened to ``limit`` characters.

    >>> show_value("23 in"), show_value(0.5), show_value([1, 2.5]), show_value(True)
    ('"23 in"', '0.5', '[1, 2.5]', 'true')
    """
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
    elif isinstance(value, float):
        text = "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    elif isinstance(value, (list, tuple, dict)) and _depth >= 4:
        text = "[...]" if isinstance(value, (list, tuple)) else "{...}"
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show_value(v, limit, _depth + 1) for v in value[:limit]) + "]"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {show_value(v, limit, _depth + 1)}"
                               for k, v in list(value.items())[:limit]) + "}"
    else:
        text = str(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


class VehicleFileError(ValueError):
    """A vehicle file that cannot be read or describes an invalid vehicle.

    ``source`` is the file, ``location`` the ``section.key`` (or None),
    ``value`` the value as written (absent for a missing value), ``allowed``
    what is allowed. ``str()`` is one line:
    ``<file>: <section.key> = <value>: <allowed>``.
    """

    def __init__(self, source, location=None, value=NOTHING, allowed=""):
        self.source = str(source)
        self.location = location
        self.value = None if value is NOTHING else value
        self.allowed = allowed
        parts = [self.source]
        if location is not None and value is not NOTHING:
            parts.append(f"{location} = {show_value(value)}")
        elif location is not None:
            parts.append(location)
        parts.append(allowed)
        super().__init__(": ".join(p for p in parts if p))


class StudyFileError(VehicleFileError):
    """A study file that cannot be read or describes an invalid study; one
    line, ``<file>: <location> = <value>: <what is allowed>``."""


class LogError(ParameterError):
    """A log that cannot be read or has no run in it.

    ``source`` is the file, ``field`` the column or channel, ``value`` what
    it holds and ``allowed`` what is allowed; ``str()`` is one line,
    ``<file>: <field> = <value>: <allowed>`` (or ``<file>: <allowed>``).
    """

    def __init__(self, source, field: str | None, value, allowed: str):
        super().__init__(field or "log", value, allowed)
        self.source = str(source)
        if field is None:
            self.args = (f"{self.source}: {allowed}",)
        else:
            shown = repr(value) if isinstance(value, str) else value
            self.args = (f"{self.source}: {field} = {shown}: {allowed}",)


class FitError(ParameterError):
    """A fit that cannot be set up or run (an unknown input, bounds outside
    what the vehicle allows); one line naming the input and value."""


class NoProgressError(ParameterError):
    """An integration that cannot go on: one design's events come again and
    again in a vanishing time (a chatter its modes do not resolve). ``field``
    is ``"event"``, ``value`` the event, ``allowed`` the design, the time
    and what happened; one line."""
