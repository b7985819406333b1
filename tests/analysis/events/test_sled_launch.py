"""The sled pull with the launch from parts (clutch_model = "parts"): a sled
that the paper's launch cannot start (it passes only idle_clutch_torque at
rest) starts where the clutch's capacity at the flare speed allows it, and
the verdict says why; a sled too heavy for both is refused by both."""

import pytest

from cvtsim.analysis.events.sled import sled_pull
from cvtsim.io.vehiclefile import load_vehicle

#: Grippier tyres than the built-in car's, so that the clutch's drive, not
#: the tyres, decides the start; a clutch that holds the engine (0.8).
PAPER = load_vehicle("baja2025").vehicle.replace(
    gearbox_ratio=5.0, static_friction=1.2, kinetic_friction=1.0, hitch_force_growth=40.0)
PARTS = PAPER.replace(clutch_model="parts", belt_friction=0.8)


def test_a_sled_the_paper_cannot_start_starts_with_the_clutch():
    # 1100 N: the paper's launch passes 16.3 N m at rest, about 880 N at the
    # tyres at this ratio; the clutch at its flare speed 22.6 N m, 1220 N.
    paper = sled_pull(PAPER.replace(hitch_force_longitudinal=1100.0))
    parts = sled_pull(PARTS.replace(hitch_force_longitudinal=1100.0))
    assert paper.distance_pulled == 0.0 and paper.message.startswith("cannot start")
    assert parts.message.startswith("starts: the clutch slips at 2,961 rpm and passes 22.6 N m")
    assert "1219.9 N at the tyres against 1207.9 N" in parts.message
    assert parts.stalled and parts.distance_pulled > 0.05
    assert parts.top_speed == pytest.approx(parts.series["speed"].max(), rel=1e-9)
    assert parts.top_speed > 0.01
    assert parts.series["distance"].max() == pytest.approx(parts.distance_pulled, rel=1e-6)


def test_a_sled_too_heavy_for_both_is_refused_by_both():
    paper = sled_pull(PAPER.replace(hitch_force_longitudinal=1250.0))
    parts = sled_pull(PARTS.replace(hitch_force_longitudinal=1250.0))
    assert paper.message.startswith("cannot start") and paper.distance_pulled == 0.0
    assert parts.distance_pulled == 0.0
    assert parts.message.startswith("cannot start: the clutch slips at 2,961 rpm")
    assert "not more than the 1357.9 N" in parts.message
