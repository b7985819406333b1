"""Calibrating the model to logged runs: the overlay of a log on the
simulated run, and the fit of chosen vehicle inputs to one or more logs.

One concern a module, each importing only those before it:

- :mod:`~cvtsim.analysis.calibration.trace`: the simulated run as functions of time;
- :mod:`~cvtsim.analysis.calibration.channels`: the channels compared, their noise;
- :mod:`~cvtsim.analysis.calibration.bounds`: the free inputs and their bounds;
- :mod:`~cvtsim.analysis.calibration.problem`: the residuals of inputs and starts,
  solved by bounded least squares from several starting points;
- :mod:`~cvtsim.analysis.calibration.overlay`: logs against the model
  (:func:`~cvtsim.analysis.calibration.overlay.compare_log`);
- :mod:`~cvtsim.analysis.calibration.fitting`: the fit
  (:func:`~cvtsim.analysis.calibration.fitting.fit`) and its standard errors;
- :mod:`~cvtsim.analysis.calibration.calibrated`: the calibrated vehicle file;
- :mod:`~cvtsim.analysis.calibration.synthetic`: synthetic logs, to test all of it.
"""
