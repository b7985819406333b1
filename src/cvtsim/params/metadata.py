"""How an input is declared: a dataclass field whose metadata holds its kind
of quantity, unit, symbol (the paper's), vehicle-file section and source, and
the two kinds that are not quantities: eq 16's coefficients and the readings
of the model chosen by name.
"""

from __future__ import annotations

import dataclasses


def input_field(kind: str, unit: str, symbol: str, section: str, source: str,
                default=dataclasses.MISSING):
    """A dataclass field of an input, with its metadata: ``kind`` (the kind of
    quantity in :data:`cvtsim.units.KINDS` that reads a value with a unit),
    ``unit`` (as CSV headers write it, ``-`` for a plain number), ``symbol``
    (the paper's), ``section`` (of the vehicle file) and ``source`` (the
    equations that use it, and where a default comes from)."""
    return dataclasses.field(default=default, metadata={
        "kind": kind, "unit": unit, "symbol": symbol, "section": section, "source": source,
    })


#: The kind of ``torque_polynomial``: a list of plain numbers.
COEFFICIENTS = "coefficients"

#: The kind of a table of quantities (a tuple of floats), as the ramp's.
PROFILE = "profile"

#: The kind of the vehicle's ``cvt_parts``: a :class:`~cvtsim.params.parts.CvtParts`
#: or None, not an input by name (its fields are).
PARTS = "parts"

#: The kind of an input that names one of a few readings of the model.
CHOICE = "choice"

#: The readings each choice input allows, the first the default.
CHOICES = {
    "traction_check": ("force", "paper"),
    "inertia_model": ("paper", "per_shaft"),
    "cvt_model": ("paper", "parts"),
    "clutch_model": ("paper", "parts"),
}

#: The choice inputs that read the CVT's parts: left out of
#: :meth:`~cvtsim.params.vehicle.Vehicle.to_dict` at the paper's reading, as
#: every vehicle is read without them.
PARTS_CHOICES = ("cvt_model", "clutch_model")


def choice_field(section: str, source: str, name: str):
    """A dataclass field of the choice input ``name`` (a key of
    :data:`CHOICES`), its first reading the default."""
    return dataclasses.field(default=CHOICES[name][0], metadata={
        "kind": CHOICE, "unit": "-", "symbol": "", "section": section, "source": source,
    })


#: The inputs in rpm (the paper's eqs 16, 20, 24, 25 and 26 are written in
#: rpm): :meth:`cvtsim.params.vehicle.Vehicle.to_dict` keys them ``_rpm``.
ENGINE_SPEED_FIELDS = ("idle_speed", "engagement_speed", "shift_speed", "governed_speed")
