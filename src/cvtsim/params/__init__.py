"""The parameters: the vehicle and the run settings as frozen, validated
dataclasses whose fields carry unit, symbol and source.

``metadata`` declares an input's field; ``reading`` turns the values given
into floats; ``validation``, ``magnitudes`` and ``plausibility`` hold the
checks made when a vehicle is built; ``vehicle`` the two dataclasses;
``fields`` the inputs by name; ``checks`` the checks of a run's gearbox ratio,
vehicle and settings handed to the API.
"""
