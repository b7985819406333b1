"""The app's server: a Starlette application (:func:`create_app`) serving
the page (``static/``) and its JSON requests.

Every request but the first two is a POST of one JSON object naming the
car, ``{"vehicle": {"builtin": NAME} | {"text": TOML, "file": NAME},
"set": {input: value, ...}}`` (see :mod:`cvtsim.app.vehicles`), and for the
computations ``"seq"`` and ``"client"`` (see :mod:`cvtsim.app.latest`):

====================  =====================================================
``GET /api/vehicles`` the built-in vehicles, each one's name and description
``GET /api/start``    the car the app was started with, as ``/api/load``
``/api/load``         the car's inputs with units, limits and values, and
                      the vehicle as the page sends it back
``/api/inputs``       the same for the car with its inputs set
``/api/run``          one run: its summary and time series
``/api/sweep``        traversal time against gearbox ratio, slip, eq 8
``/api/optimum``      the three optima, as ``cvtsim optimize --json``
``/api/cvt``          the CVT's shift curve from its parts
``/api/save``         the edited car as a vehicle file's text
``/api/csv``          the run's time series as ``cvtsim run --csv``
====================  =====================================================

Bad input is answered with status 422 and ``{"error": LINE}``, LINE the
message the command line prints after ``cvtsim: error:``; a body that is not
a JSON object with 400; a request overtaken by a newer one with 409
(nothing computed). Warnings come back as ``"warnings": [LINE, ...]``, and
the time the computation took as a ``Server-Timing`` header. The
server reads no file the page names and writes none.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import orjson
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from cvtsim.app import compute, saving, vehicles
from cvtsim.app.latest import LatestOnly
from cvtsim.errors import CvtsimWarning, ParameterError, VehicleFileError
from cvtsim.io import builtins

#: The page and its script, styles and the vendored plotting library.
STATIC = Path(__file__).parent / "static"

#: The host names a server listening on the loopback answers to (others
#: are refused: a web page elsewhere cannot reach it through a name of its
#: own that resolves here).
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "[::1]", "::1")

#: Status of bad input, of a malformed request and of an overtaken one.
BAD_INPUT, BAD_REQUEST, OVERTAKEN = 422, 400, 409


class JSONResponse(Response):
    """JSON by orjson (numpy arrays and NaN, as null, allowed)."""

    media_type = "application/json"

    def render(self, content) -> bytes:
        return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY)


def one_line(error: BaseException) -> str:
    """An error's message on one line, as ``cvtsim: error:`` prints it."""
    return " ".join(str(error).split())


class RequestFault(Exception):
    """A body that is not a JSON object (status 400)."""


async def _body(request: Request) -> dict:
    try:
        body = orjson.loads(await request.body())
    except orjson.JSONDecodeError:
        raise RequestFault("request: the body must be one JSON object, e.g. "
                           '{"vehicle": {"builtin": "reference"}}') from None
    if not isinstance(body, dict):
        raise RequestFault("request: the body must be one JSON object, e.g. "
                           '{"vehicle": {"builtin": "reference"}}')
    return body


def _sequence(body: dict) -> tuple[str, int | None]:
    client, seq = body.get("client", ""), body.get("seq")
    if seq is not None and (isinstance(seq, bool) or not isinstance(seq, int)):
        raise ParameterError("seq", seq, "must be a whole number, the request's place in "
                             "the page's order")
    if not isinstance(client, str):
        raise ParameterError("client", client, "must be the page's id, some text")
    return client, seq


def _answer(work) -> Response:
    """``work()``'s dict as JSON with the warnings it raised, or its error;
    the time it took in a ``Server-Timing`` header (``compute;dur=`` ms)."""
    started = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CvtsimWarning)
        try:
            data = work()
        except (ParameterError, VehicleFileError) as error:
            return JSONResponse({"error": one_line(error)}, status_code=BAD_INPUT)
    shown = []
    for w in caught:
        text = one_line(w.message)
        if issubclass(w.category, CvtsimWarning) and text not in shown:
            shown.append(text)
    if shown and isinstance(data, dict):
        data = {**data, "warnings": shown}
    response = data if isinstance(data, Response) else JSONResponse(data)
    response.headers["Server-Timing"] = f"compute;dur={(time.perf_counter() - started) * 1e3:.3f}"
    return response


def _loaded_description(spec, sets=None) -> dict:
    loaded = vehicles.load(spec, sets)
    kept = spec if isinstance(spec, dict) and "builtin" in spec else {
        "text": spec["text"], "file": vehicles.vehicle_source(spec)[1]}
    return {"vehicle": kept, **vehicles.describe(loaded)}


def create_app(vehicle: str | None = None, *, trusted_hosts=None) -> Starlette:
    """The app. ``vehicle`` is the car it starts with: a built-in's name
    (None: the default) or a vehicle file the user named on the command
    line (read once, here). ``trusted_hosts``: the host names it answers to
    (None: any, for a server listening beyond the loopback)."""
    if vehicle is None or builtins.is_builtin(vehicle):
        start = {"builtin": vehicle or builtins.DEFAULT}
    else:
        from cvtsim.io.tomlfile import decode_text, read_file_bytes  # noqa: PLC0415
        from cvtsim.io.vehiclefile import load_vehicle  # noqa: PLC0415

        load_vehicle(vehicle)  # a bad file refused before the server starts, by its path
        raw = read_file_bytes(Path(vehicle), str(vehicle))
        start = {"text": decode_text(raw, str(vehicle)), "file": Path(vehicle).name}
    gate = LatestOnly()

    async def page(request):
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def no_icon(request):
        return Response(status_code=204)

    async def builtin_list(request):
        rows = [{"name": name, "description": text, "default": name == builtins.DEFAULT}
                for name, text in builtins.descriptions().items()]
        return JSONResponse({"vehicles": rows})

    async def start_car(request):
        return await run_in_threadpool(_answer, lambda: _loaded_description(start))

    def handler(work, kind=None):
        """A POST route: ``work(body)``; with ``kind``, one at a time and
        the newest only (see :mod:`cvtsim.app.latest`)."""
        async def endpoint(request):
            try:
                body = await _body(request)
                client, seq = _sequence(body)
            except RequestFault as fault:
                return JSONResponse({"error": str(fault)}, status_code=BAD_REQUEST)
            except ParameterError as error:
                return JSONResponse({"error": one_line(error)}, status_code=BAD_INPUT)
            if kind is None:
                return await run_in_threadpool(_answer, lambda: work(body))
            gate.arrive(client, kind, seq)

            def in_turn():
                with gate.lock(kind):
                    if not gate.is_newest(client, kind, seq):
                        return JSONResponse({"error": f"{kind}: overtaken by a newer request",
                                             "overtaken": True}, status_code=OVERTAKEN)
                    return _answer(lambda: work(body))
            return await run_in_threadpool(in_turn)
        return endpoint

    def car(body):
        return vehicles.load(body.get("vehicle"), body.get("set"))

    def save(body):
        text, file = saving.saved_text(body.get("vehicle"), body.get("set"))
        return {"text": text, "file": file}

    def csv(body):
        text = compute.csv_text(car(body))
        return Response(text, media_type="text/csv", headers={
            "Content-Disposition": 'attachment; filename="run.csv"'})

    routes = [
        Route("/", page),
        Route("/favicon.ico", no_icon),
        Route("/api/vehicles", builtin_list),
        Route("/api/start", start_car),
        Route("/api/load", handler(lambda b: _loaded_description(b.get("vehicle"))),
              methods=["POST"]),
        Route("/api/inputs", handler(lambda b: _loaded_description(b.get("vehicle"),
                                                                   b.get("set"))),
              methods=["POST"]),
        Route("/api/run", handler(lambda b: compute.run_data(car(b)), "run"), methods=["POST"]),
        Route("/api/sweep", handler(lambda b: compute.sweep_data(car(b)), "sweep"),
              methods=["POST"]),
        Route("/api/optimum", handler(lambda b: compute.optimum_data(car(b)), "optimum"),
              methods=["POST"]),
        Route("/api/cvt", handler(lambda b: compute.cvt_data(car(b)), "cvt"), methods=["POST"]),
        Route("/api/save", handler(save), methods=["POST"]),
        Route("/api/csv", handler(csv), methods=["POST"]),
        Mount("/static", StaticFiles(directory=STATIC), name="static"),
    ]
    middleware = [] if trusted_hosts is None else [
        Middleware(TrustedHostMiddleware, allowed_hosts=list(trusted_hosts))]
    app = Starlette(routes=routes, middleware=middleware)
    app.state.gate = gate
    return app
