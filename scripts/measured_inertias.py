"""The reference car with a measured Baja primary pulley (0.0116 kg m^2) and
secondary (0.00485 kg m^2) in place of the file's, under each inertia model
and each traction check: the traction-limited ratio and the least-time ratio
with their 150 ft times (the table in docs/vehicles.md). Prints the Markdown table."""

from cvtsim.analysis.optimum import optimize
from cvtsim.io.vehiclefile import reference_vehicle

MEASURED = {"primary_inertia": 0.0116, "transmission_inertia": 0.00485}  # kg m^2


def cell(ratio, time, status="none"):
    return status.replace("_", " ") if ratio is None else f"{ratio:.4f}, {time:.4f} s"


def figures():
    """{(traction_check, inertia_model): OptimumResult}."""
    car = reference_vehicle().replace(**MEASURED)
    return {(check, inertia): optimize(car.replace(traction_check=check,
                                                   inertia_model=inertia))
            for check in ("paper", "force") for inertia in ("paper", "per_shaft")}


def table(values=None):
    values = values or figures()
    lines = ["| traction_check | inertia_model | traction-limited ratio, 150 ft | "
             "least-time ratio, 150 ft |", "| --- | --- | --- | --- |"]
    for (check, inertia), best in values.items():
        limited = cell(best.traction_limited_ratio, best.traction_limited_traversal_time,
                       best.traction.status)
        least = cell(best.min_time_ratio, best.min_time_traversal_time)
        lines.append(f"| {check} | {inertia} | {limited} | {least} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table())
