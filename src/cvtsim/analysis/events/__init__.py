"""The Baja events off level ground: the hill climb and the sled pull.

* :mod:`.hill`: :func:`~.hill.steepest_grade`, for a gearbox ratio the steepest
  grade on which the car starts and keeps climbing to the run's distance (the
  batch pull over many grades at once, then bisection on the grade), and
  :func:`~.hill.hill_run`, the run up a grade (:func:`cvtsim.simulate.simulate`
  with the grade set).
* :mod:`.sled`: :func:`~.sled.sled_pull`, a hitch that pulls ``R_hx + k s``
  (``hitch_force_longitudinal`` and ``hitch_force_growth``) until the car stalls.
* :mod:`.sled_batch`: :func:`~.sled_batch.sled_pull_batch`, the sled pull for a
  batch of designs at once (vectorised DOP853, each design with its own step
  and its own pull).
* :mod:`.pull_rates`: the pulled car's right-hand side and event functions.
"""
