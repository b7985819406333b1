"""Reading a log from text in a test, and the one-line message a bad log gives."""

from __future__ import annotations

import io

import pytest

from cvtsim.errors import LogError
from cvtsim.io.logs import read_log


def read(text, **kwargs):
    """The log of ``text`` (as a file called ``run.csv`` would be read)."""
    kwargs.setdefault("source", "run.csv")
    return read_log(io.StringIO(text), **kwargs)


def error_of(text, **kwargs) -> str:
    """The one-line message reading ``text`` fails with."""
    with pytest.raises(LogError) as info:
        read(text, **kwargs)
    message = str(info.value)
    assert "\n" not in message and message.startswith("run.csv: ")
    return message


# -- sessions as a team's logger writes them ----------------------------------------

#: A team's car: the reference at ratio 7.5, idling near 2,000 rpm.
TEAM_CAR_INPUTS = {"gearbox_ratio": 7.5, "primary_inertia": 0.004, "idle_speed": 1980.0,
                   "engagement_speed": 2300.0, "shift_speed": 3500.0}

#: Idling for tens of seconds, a short roll and a stand, a pull with a coast
#: and a stop, more idling, a second pull with a coast, idling.
SESSION = (("idle", 20.0), ("roll", 2.0, 1.2), ("idle", 6.0), ("pull", 7.0, 4.0),
           ("idle", 15.0), ("pull", 6.0, 3.0), ("idle", 5.0))

#: A RaceCapture export's rates: accelerometers at 200 Hz, engine and wheel
#: rpm at 50 Hz, the GPS at 1 Hz.
RACECAPTURE_RATES = {"speed": 1, "gps_quality": 1, "gps_satellites": 1,
                     "engine_speed_rpm": 50, "wheel_speed_rpm": 50, "acceleration": 200}

#: The wheel speed's column in a RaceCapture export is RPM2: mapped by hand.
RACECAPTURE_MAP = {"wheel_speed_rpm": "RPM2"}


def team_car(reference):
    return reference.replace(**TEAM_CAR_INPUTS)


def session_log(car, plan=SESSION, *, racecapture: bool = False, seed: int = 0, **kwargs):
    """``(text, samples)`` of a session: a RaceCapture export at 200 Hz with
    :data:`RACECAPTURE_RATES`, or a plain CSV at 50 Hz."""
    from cvtsim.analysis.calibration.session import session_samples
    from cvtsim.analysis.calibration.synthetic import format_log

    rate = 200.0 if racecapture else 50.0
    samples = session_samples(car, plan, rate=rate, seed=seed, **kwargs)
    if racecapture:
        return format_log(samples, format="racecapture", rate=rate, rates=RACECAPTURE_RATES), samples
    return format_log(samples), samples
