"""The parameters: the vehicle and the run settings as frozen, validated dataclasses whose fields carry unit, symbol and source."""
