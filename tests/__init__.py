"""The tests, one folder a package of cvtsim; the top-level modules (units, simulate) here."""
