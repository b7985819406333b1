"""Physical constants and fixed conversion factors: the one place each is defined.

>>> round(RPM_PER_RAD_S, 6)
9.549297
"""

from __future__ import annotations

import math

#: Gravitational acceleration used by the paper (section III.A) [m/s^2].
GRAVITY = 9.81

#: Standard gravity (CGPM 1901) [m/s^2]: reads a weight ("500 lbf") as a mass.
#: The model itself uses the paper's :data:`GRAVITY`.
STANDARD_GRAVITY = 9.80665

#: 150 ft, the SAE Baja acceleration event and the paper's distance [m].
BAJA_DISTANCE = 45.72

#: Revolutions per minute in one radian per second: 60 / (2 pi).
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)

#: The channels a logged run may have (cvtsim.io.logs), by name.
LOG_CHANNELS = ("time", "speed", "distance", "wheel_speed_rpm", "engine_speed_rpm",
                "acceleration")
