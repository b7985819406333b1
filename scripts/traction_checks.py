"""The reference car's traction-limited ratio and 150 ft time under each
traction check and each inertia model: level ground, a 15 deg grade and
behind a 300 lbf sled (the table in docs/model.md). Prints the Markdown table."""

import math

from cvtsim.analysis.traction_limit import traction_limited_ratio
from cvtsim.io.vehiclefile import reference_vehicle

LBF = 4.4482216152605  # N
ROADS = (("level", {}), ("15 deg", {"grade": math.radians(15.0)}),
         ("300 lbf sled", {"hitch_force_longitudinal": 300 * LBF}))


def figures():
    """{(road, traction_check, inertia_model): (ratio or None, time or None, text)}."""
    car = reference_vehicle()
    out = {}
    for road, changes in ROADS:
        for check in ("paper", "force"):
            for inertia in ("paper", "per_shaft"):
                v = car.replace(traction_check=check, inertia_model=inertia, **changes)
                limit = traction_limited_ratio(v)
                if limit.found:
                    text = f"{limit.ratio:.4f}, {limit.run.traversal_time:.4f} s"
                    out[road, check, inertia] = (limit.ratio, limit.run.traversal_time, text)
                elif limit.run is not None and limit.run.status == "cannot_start":
                    out[road, check, inertia] = (None, None, "cannot start")
                else:
                    out[road, check, inertia] = (None, None, limit.status.replace("_", " "))
    return out


def table(values=None):
    values = values or figures()
    lines = ["| road | traction_check | inertia_model = paper | inertia_model = per_shaft |",
             "| --- | --- | --- | --- |"]
    for road, _ in ROADS:
        for check in ("paper", "force"):
            lines.append(f"| {road} | {check} | {values[road, check, 'paper'][2]} "
                         f"| {values[road, check, 'per_shaft'][2]} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table())
