"""Physical constants and fixed conversion factors: the one place each is defined.

>>> round(RPM_PER_RAD_S, 6), round(RAD_S_PER_RPM, 8)
(9.549297, 0.10471976)
>>> BAJA_DISTANCE
45.72
>>> round(road_speed_from_wheel_rpm(1000.0, 0.3), 6)
31.415927
>>> round(wheel_rpm_from_road_speed(31.415927, 0.3), 3)
1000.0
"""

from __future__ import annotations

import math

#: Gravitational acceleration used by the paper (section III.A) [m/s^2].
GRAVITY = 9.81

#: Standard gravity (CGPM 1901) [m/s^2]: reads a weight ("500 lbf") as a mass.
#: The model itself uses the paper's :data:`GRAVITY`.
STANDARD_GRAVITY = 9.80665

#: Radians in one revolution: 2 pi.
RAD_PER_REV = 2.0 * math.pi

#: Revolutions per minute in one radian per second: 60 / (2 pi).
RPM_PER_RAD_S = 60.0 / RAD_PER_REV

#: Radians per second in one revolution per minute: 2 pi / 60.
RAD_S_PER_RPM = RAD_PER_REV / 60.0

#: The international foot (1959) [m], exact.
FOOT = 0.3048

#: 150 ft, the SAE Baja acceleration event and the paper's distance [m]
#: (45.72, to the bit).
BAJA_DISTANCE = 150 * FOOT

#: The international inch (1959) [m], exact.
INCH = 0.0254

#: The international avoirdupois pound (1959) [kg], exact.
POUND = 0.45359237

#: Metres per second in one mile per hour, exact.
M_S_PER_MPH = 0.44704

#: Kilometres per hour in one metre per second, exact.
KMH_PER_M_S = 3.6

def road_speed_from_wheel_rpm(wheel_speed_rpm, tyre_radius):
    """The road speed [m/s] of a wheel turning at ``wheel_speed_rpm`` [rpm]
    on a rolling radius ``tyre_radius`` [m]: v = omega r."""
    return wheel_speed_rpm * RAD_S_PER_RPM * tyre_radius


def wheel_rpm_from_road_speed(speed, tyre_radius):
    """The wheel speed [rpm] that rolls at ``speed`` [m/s] on a rolling
    radius ``tyre_radius`` [m]: omega = v / r."""
    return speed / tyre_radius / RAD_S_PER_RPM


#: The channels a logged run may have (cvtsim.io.logs), by name.
LOG_CHANNELS = ("time", "speed", "distance", "wheel_speed_rpm", "engine_speed_rpm",
                "acceleration")

#: The unit each log channel is held in (and a unit-less column is taken to be in).
LOG_CHANNEL_UNITS = {
    "time": "s",
    "speed": "m/s",
    "distance": "m",
    "wheel_speed_rpm": "rpm",
    "engine_speed_rpm": "rpm",
    "acceleration": "m/s^2",
}
