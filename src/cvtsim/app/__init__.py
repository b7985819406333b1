"""The local app (``cvtsim app``): a page a team opens in the pit, served from
this machine, its figures computed by the Python API.

- :mod:`cvtsim.app.vehicles`: the car the page edits (a built-in or a vehicle
  file's text, and the inputs set on it) and its inputs' units and limits;
- :mod:`cvtsim.app.saving`: the edited car as a vehicle file's text;
- :mod:`cvtsim.app.compute`: what each request answers (a run, the ratio
  sweep, the three optima, the CVT's shift curve), as JSON-ready dicts;
- :mod:`cvtsim.app.latest`: a request overtaken by a newer one is dropped;
- :mod:`cvtsim.app.server`: the Starlette application and its routes;
- ``static/``: the page (plain HTML, one JavaScript module) and the vendored
  plotting library, uPlot (MIT).

Needs the ``[app]`` extra (Starlette, uvicorn): ``pip install 'cvtsim[app]'``.
"""
