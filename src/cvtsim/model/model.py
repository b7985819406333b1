"""The vehicle model for a batch of designs: every input of the vehicle, one
value shared by all designs or one value a design, and the parameters that
follow from them, worked out once by the leaf functions of :mod:`engine`,
:mod:`cvt`, :mod:`resistance`, :mod:`traction` and :mod:`dynamics`.

A :class:`Model` holds no equation of its own: :mod:`cvtsim.model.phases` composes
the leaf functions phase by phase, and the solvers, the studies and the
figures call that. The model only folds parameters (the overall ratios, the
phase boundaries, the clutch curve of eq 24, eq 13's inertia and eq 15's
mass at the fixed ratios, the moment at rest of eq 1, ...) by calling the
same leaf functions with the inputs, so a change to an equation reaches every
solver at once.

A model of floats is one run (the stepping solver's). A model with arrays is
a batch: every array has one entry a design (shape ``(n,)``); inputs that
do not vary stay floats. ``model.take(rows)`` is the model of some designs,
``model.take(rows, column=True)`` the same with every array shaped
``(k, 1)``, to broadcast against ``(k, m)`` speeds (m speeds a design).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from cvtsim.model import cvt_parts, launch, phases
from cvtsim.params.parts import PART_INPUTS
from cvtsim.params.vehicle import Vehicle
from cvtsim.physics import cvt, dynamics, engine, resistance, traction
from cvtsim.physics.cvt import CLUTCHING, LOW, SHIFTING

#: Every input of a design: the fields of :class:`Vehicle` (the choices of
#: reading, ``traction_check`` and ``inertia_model``, are one for a batch).
INPUTS = tuple(f.name for f in dataclasses.fields(Vehicle))
CHOICE_INPUTS = tuple(f.name for f in dataclasses.fields(Vehicle)
                      if f.metadata.get("kind") == "choice")


def _plain(x):
    """A 0-d array as a float (numpy's functions return them for floats)."""
    return float(x) if isinstance(x, np.ndarray) and x.ndim == 0 else x


class Model:
    """A vehicle's designs: ``model.<input>`` for every input (a float, or an
    array with one entry a design), and the parameters folded from them.

    Build one with :meth:`Model.of`.
    """

    def __init__(self, vehicle: Vehicle, values: dict, n: int | None):
        self.vehicle = vehicle  #: the base vehicle (its own values of every input)
        self.n = n  #: designs in the batch, or None for one run of floats
        self.__dict__.update(values)
        g = self.gearbox_ratio
        r = self.tyre_radius
        if self.cvt_model == "parts":  # the parts' shift curve and stops
            cvt_parts.fold_shift(self)
        if self.clutch_model == "parts":  # the parts' clutch (eqs K1-K5)
            launch.fold_launch(self)
        self.boundaries = tuple(cvt.phase_boundaries(self, g))
        if self.cvt_model == "parts":
            ve, _, _, vmax = self.boundaries
            self.boundaries = (ve, *cvt_parts.shift_boundaries(self, g), vmax)
        self.low_ratio = cvt.overall_ratio(self.cvt_low_ratio, g, self.final_drive_ratio)
        self.high_ratio = cvt.overall_ratio(self.cvt_high_ratio, g, self.final_drive_ratio)
        self.clutch_coefficients = cvt.clutch_torque_coefficients(
            self.idle_clutch_torque, self.idle_speed, self.engagement_speed,
            self.torque_polynomial)
        self.weight = Vehicle.weight.fget(self)
        self.driveline_efficiency = Vehicle.driveline_efficiency.fget(self)
        self.efficiency_clutching = _plain(cvt.phase_efficiency(CLUTCHING, self))
        self.efficiency_fixed = _plain(cvt.phase_efficiency(LOW, self))
        self.efficiency_shifting = _plain(cvt.phase_efficiency(SHIFTING, self))
        self._fold_loads()
        if self.inertia_model == "per_shaft":
            self.inertia_low, self.inertia_high, self.inertia_unlinked = (
                dynamics.shaft_inertia(g, self.transmission_inertia, self.wheel_inertia,
                                       self.driveshaft_inertia, self.final_drive_ratio,
                                       ratio, self.primary_inertia)
                for ratio in (self.low_ratio, self.high_ratio, 0.0))
        else:
            self.inertia_low, self.inertia_high = (
                dynamics.equivalent_inertia(ratio, self.primary_inertia,
                                            self.transmission_inertia, self.wheel_inertia,
                                            self.driveshaft_inertia, self.final_drive_ratio)
                for ratio in (self.low_ratio, self.high_ratio))
            # Eq 13 charges the low ratio's inertia while clutching and the
            # shifting ratio's (worked out at each speed) while shifting.
            self.inertia_unlinked = None
        self.mass_low = dynamics.effective_mass(self.mass, self.inertia_low, r)
        self.mass_high = dynamics.effective_mass(self.mass, self.inertia_high, r)
        self.mass_unlinked = (None if self.inertia_unlinked is None else
                              dynamics.effective_mass(self.mass, self.inertia_unlinked, r))
        self.torque_shift = engine.engine_torque(self.shift_speed, self.torque_polynomial)
        self.torque_governed = engine.engine_torque(self.governed_speed,
                                                    self.torque_polynomial)
        self.per_design = _per_design(self.__dict__)

    def _fold_loads(self):
        """The parameters that the grade and the hitch forces enter: rolling
        resistance (eq 12), grade and hitch resistance, eq 1's moment at rest."""
        self.rolling_force = _plain(resistance.rolling_resistance(
            self.weight, self.rolling_resistance_coefficient, self.grade))
        self.other_force = _plain(resistance.grade_resistance(self.weight, self.grade)
                                  + self.hitch_force_longitudinal)
        self.moment_at_rest = _plain(traction.moment_at_rest(
            self.weight, self.cg_to_front_axle, self.grade, self.cg_height,
            self.hitch_force_longitudinal, self.hitch_height, self.hitch_force_vertical,
            self.hitch_to_rear_axle, self.wheelbase))

    # -- building -------------------------------------------------------------
    @classmethod
    def of(cls, vehicle: Vehicle, gearbox_ratio=None, designs: dict | None = None) -> "Model":
        """The model of ``vehicle``: one run of floats when ``gearbox_ratio`` is
        a float (or None: the vehicle's own) and ``designs`` is None; else a
        batch, in which ``gearbox_ratio`` (an array) and every entry of
        ``designs`` (input name -> array) give one value a design. Arrays
        broadcast together and are flattened."""
        values = {name: getattr(vehicle, name) for name in INPUTS}
        varying = dict(designs or {})
        if gearbox_ratio is not None:
            if np.ndim(gearbox_ratio) == 0 and designs is None:
                values["gearbox_ratio"] = float(gearbox_ratio)
            else:
                varying["gearbox_ratio"] = gearbox_ratio
        if designs is None and "gearbox_ratio" not in varying:
            return cls(vehicle, values, None)
        unknown = sorted(set(varying) - set(INPUTS) - set(PART_INPUTS))
        if unknown:
            raise KeyError(f"not an input of the vehicle: {', '.join(unknown)}")
        arrays = [np.asarray(v, dtype=float) for v in varying.values()]
        shape = np.broadcast_shapes(*(a.shape for a in arrays)) if arrays else (1,)
        n = int(np.prod(shape)) if shape else 1
        for name, a in zip(varying, arrays):
            # (A batch of one design holds floats, as one run: its arithmetic
            # is then Python's, not numpy's on arrays of one entry.)
            values[name] = float(a.reshape(-1)[0]) if n == 1 else (
                np.broadcast_to(a, shape).reshape(n).copy())
        model = cls(vehicle, values, n)
        model.design_order = tuple(varying)
        return model

    def __len__(self):
        return 1 if self.n is None else self.n

    def __getstate__(self):
        return self._state()

    def __setstate__(self, state):
        self.__dict__.update(state)

    def _state(self) -> dict:
        """The inputs and folded parameters, without what is cached from them."""
        state = dict(self.__dict__)
        for key in _CACHED:
            state.pop(key, None)
        return state

    def take(self, rows, column: bool = False) -> "Model":
        """The model of the designs ``rows`` (an index array or a slice); with
        ``column``, every per-design array shaped ``(k, 1)``.

        A batch of one design answers any slice and any index array that is
        not empty (its one row, repeated or not) with itself, or with its
        column form, shape ``(1, 1)``: its arrays broadcast against any
        number of rows, and a single run's root scans and quadrature take
        rows (of its phases) often."""
        if not self.per_design and column:
            return self
        whole = type(rows) is slice and rows == _ALL
        if self.n == 1 and not whole and (type(rows) is slice or (
                np.count_nonzero(rows) if np.asarray(rows).dtype == bool else np.size(rows))):
            rows, whole = _ALL, True
        if whole:  # (the solvers ask for every row often: the answer is kept)
            if not column:
                return self
            cached = self.__dict__.get("_column")
            if cached is not None:
                return cached
        index = (rows, None) if column else rows
        out = object.__new__(Model)
        state = self._state()
        for key in self.per_design:
            x = state[key]
            state[key] = (tuple(c[index] if isinstance(c, np.ndarray) else c for c in x)
                          if isinstance(x, tuple) else x[index])
        out.__dict__.update(state)
        if not column:
            rows = np.asarray(rows) if not isinstance(rows, slice) else rows
            out.n = (len(range(self.n)[rows]) if isinstance(rows, slice)
                     else int(np.count_nonzero(rows)) if rows.dtype == bool else rows.size)
        elif whole:
            self.__dict__["_column"] = out
        return out

    def with_hitch_force(self, force) -> "Model":
        """The same designs with the hitch's longitudinal pull ``force`` [N] (a
        float, or one value a design): only the parameters it enters are
        folded again (a sled's pull changes along the run). An array needs
        one value a design of this batch."""
        out = object.__new__(Model)
        state = self._state()
        out.__dict__.update(state)
        out.hitch_force_longitudinal = _plain(force)
        out._fold_loads()
        out.per_design = _per_design(out.__dict__)
        return out

    def row(self, i: int) -> "Model":
        """The model of design ``i`` alone, as one run of floats."""
        out = object.__new__(Model)
        state = self._state()
        for key in self.per_design:
            x = state[key]
            state[key] = (tuple(float(c[i]) if isinstance(c, np.ndarray) else c for c in x)
                          if isinstance(x, tuple) else float(x[i]))
        out.__dict__.update(state)
        out.n, out.per_design = None, ()
        return out

    def varying(self) -> tuple[str, ...]:
        """The inputs that vary from design to design, in the order the
        designs named them."""
        order = getattr(self, "design_order", ())
        if self.n == 1:  # (its inputs are floats: those the design named)
            return tuple(order)
        return tuple(k for k in order if k in self.per_design) + tuple(
            k for k in INPUTS if k in self.per_design and k not in order
            and k != "torque_polynomial")

    def column(self, name: str) -> np.ndarray:
        """An input or parameter as one value a design, shape ``(n,)``."""
        return np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (len(self),))

    def bounds(self) -> np.ndarray:
        """``(n, 5)``: the speeds at which each phase starts, 0, V_e, the start
        and end of shifting, and the governed speed [m/s]."""
        cached = self.__dict__.get("_bounds")
        if cached is None:
            cached = np.zeros((len(self), 5))
            for j, b in enumerate(self.boundaries, start=1):
                cached[:, j] = np.ravel(b) if np.ndim(b) else b
            cached.flags.writeable = False
            self.__dict__["_bounds"] = cached
        return cached

    # -- the model at one instant (forwarding to cvtsim.model.phases) ----------------
    def phase(self, road_speed):
        """Phase at a tyre surface speed (a :class:`cvt.Phase` number)."""
        return phases.phase_at(self, road_speed)

    def drive(self, road_speed, slipping=False, phase=None):
        """:func:`cvtsim.model.phases.drive_state`."""
        return phases.drive_state(self, road_speed, slipping, phase)

    def road(self, speed):
        """:func:`cvtsim.model.phases.road_state`."""
        return phases.road_state(self, speed)

    def power_limited_acceleration(self, speed, drive=None, road=None):
        """Eq 15 at a vehicle speed with gripping tyres [m/s^2]; zero once governed."""
        return phases.power_limited_acceleration(self, speed, drive, road)

    def rear_axle_load(self, road, acceleration):
        """Dynamic rear axle load W_r, eq 1 (eq 27 on level ground) [N]."""
        return traction.rear_axle_load_at(road.moment, self.mass, acceleration,
                                          self.cg_height, self.wheelbase)

    def sliding_rates(self, speed, road_speed):
        """:func:`cvtsim.model.phases.sliding_state`."""
        return phases.sliding_state(self, speed, road_speed)


#: What a model keeps once worked out (dropped from its subsets and pickles).
_CACHED = ("_column", "_bounds")
_ALL = slice(None)


def _per_design(state: dict) -> tuple:
    """The keys of a model's state that hold one value a design."""
    return tuple(k for k, x in state.items() if type(x) in (np.ndarray, tuple) and _per_row(x))


def _per_row(x) -> bool:
    if isinstance(x, np.ndarray):
        return x.ndim >= 1
    if isinstance(x, tuple):
        return any(isinstance(c, np.ndarray) and c.ndim >= 1 for c in x)
    return False


__all__ = ["INPUTS", "Model"]
