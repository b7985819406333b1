"""The sled pull for a batch of designs at once (:func:`sled_pull_batch`):
vectorised DOP853, each design with its own step and its own pull, the
events located on the method's continuous extension."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.events.pulling import BATCH_ATOL, BATCH_RTOL, pull
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Column, Exportable, flag_cell, json_ready, number_cell

#: Per-design columns of :class:`SledPullBatch` after the varied inputs.
SLED_COLUMNS = (
    ("distance_pulled", "m"),
    ("time", "s"),
    ("top_speed", "m/s"),
    ("stalled", "-"),
    ("wheel_slip", "-"),
    ("final_hitch_force", "N"),
    ("cannot_start", "-"),
)
#: The columns of :data:`SLED_COLUMNS` that hold yes or no.
FLAG_COLUMNS = ("stalled", "wheel_slip", "cannot_start")


@dataclass(frozen=True)
class SledPullBatch(Exportable):
    """The sled pull (:func:`cvtsim.analysis.events.sled.sled_pull`) for every
    design of a batch, one array entry a
    design: ``distance_pulled`` [m], ``time`` [s] (to the stall, or
    ``max_time``), ``top_speed`` [m/s], ``stalled``, ``wheel_slip``,
    ``final_hitch_force`` [N] and ``cannot_start`` (the car does not move
    off: eq 15 not positive at rest, or spinning tyres that cannot move it)
    and ``front_lift`` (the pull ended where the front wheels lift; neither
    stalled nor out of time); ``inputs`` holds the inputs that vary (name -> array), the gearbox ratio
    always among them."""

    distance_pulled: np.ndarray
    time: np.ndarray
    top_speed: np.ndarray
    stalled: np.ndarray
    wheel_slip: np.ndarray
    final_hitch_force: np.ndarray
    cannot_start: np.ndarray
    inputs: dict
    settings: RunSettings
    #: the pull ended where the front wheels lift (eq 1's front axle load at zero)
    front_lift: np.ndarray | None = None

    def __len__(self):
        return len(self.distance_pulled)

    @property
    def gearbox_ratio(self) -> np.ndarray:
        return self.inputs["gearbox_ratio"]

    def headings(self) -> tuple[tuple[str, str], ...]:
        """(name, unit) of each column: the varied inputs, then :data:`SLED_COLUMNS`."""
        from cvtsim.params.fields import field_info  # noqa: PLC0415

        return tuple((k, field_info(k).unit) for k in self.inputs) + SLED_COLUMNS

    def columns(self) -> dict:
        out = dict(self.inputs)
        out.update((name, getattr(self, name)) for name, _ in SLED_COLUMNS)
        return out

    def rows(self) -> list[dict]:
        """One JSON-ready dict a design (engine speeds keyed ``_rpm``)."""
        from cvtsim.params.metadata import ENGINE_SPEED_FIELDS  # noqa: PLC0415

        cols = self.columns()
        keys = [k + "_rpm" if k in ENGINE_SPEED_FIELDS else k for k, _ in self.headings()]
        lists = [np.asarray(cols[k]).tolist() for k, _ in self.headings()]
        return [json_ready(dict(zip(keys, row))) for row in zip(*lists)]

    def json_data(self) -> dict:
        return {"max_time": self.settings.max_time, "pulls": self.rows()}

    def table(self) -> list[Column]:
        """One column a varied input, then one a figure (:data:`SLED_COLUMNS`);
        one row a design."""
        cols = self.columns()
        return [Column(k, u, cols[k], flag_cell if k in FLAG_COLUMNS else number_cell)
                for k, u in self.headings()]


def sled_pull_batch(vehicle: Vehicle, designs=None, settings: RunSettings | None = None, *,
                    rtol: float = BATCH_RTOL, atol: float = BATCH_ATOL) -> SledPullBatch:
    """The sled pull for a batch of designs at once (``designs`` as in
    :func:`cvtsim.simulate.simulate_batch`: an array of gearbox ratios, or a
    mapping of any inputs, ``hitch_force_longitudinal`` and
    ``hitch_force_growth`` among them, to arrays). A design with nothing to
    pull (no hitch force at rest, no growth) is refused at once, naming its
    row (:func:`cvtsim.analysis.events.pulling.check_something_to_pull`).

    Gripping, sliding and sliding with no sliding speed in turn (the slip
    onset, the grip again, the stall as events), integrated for every design
    at once by DOP853 (:func:`cvtsim.analysis.events.pulling.pull` on the
    event driver of :mod:`cvtsim.solvers.events_driver`), each design with
    its own step size, the model refolded at every stage with each design's
    hitch force at its own distance. Events are located on the continuous
    extension, and so is each design's top speed (where its acceleration
    turns negative).

    While the tyres slide, each step keeps the surface speed's CVT phase
    (so that the rates are smooth within it) and a phase boundary ends it.
    Sliding wheels that reach a boundary eq 29 cannot cross (positive below
    it, not above: the CVT's efficiency drops there, or the governor) are
    held on it, as the exact solver holds them, until eq 29 lets them go
    (an integrator that steps across it, as scipy's solve_ivp does, chatters
    there instead, to the same motion, in many small steps).
    """
    return SledPullBatch(**pull(vehicle, designs, settings, rtol, atol, sled=True).figures)


__all__ = ["SledPullBatch", "sled_pull_batch", "SLED_COLUMNS"]
