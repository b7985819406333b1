"""The app's endpoints without a browser (Starlette's TestClient): each one
against the Python API or the command line it composes, every bad input
with the command line's own message, the saved file loading back to the
same car, the run's CSV, and a request overtaken by a newer one."""

import json
import threading
import time
import warnings

import numpy as np
import pytest

pytest.importorskip("starlette", reason="the app needs its extra: pip install 'cvtsim[app]'")
pytest.importorskip("httpx", reason="Starlette's TestClient needs httpx: pip install httpx")

with warnings.catch_warnings():  # Starlette >= 1.1 would have httpx2 in its place
    warnings.simplefilter("ignore", DeprecationWarning)
    warnings.simplefilter("ignore", UserWarning)
    from starlette.testclient import TestClient  # noqa: E402

from cvtsim.analysis.cvt_curve import cvt_curve  # noqa: E402
from cvtsim.app import compute  # noqa: E402
from cvtsim.app.server import LOOPBACK_HOSTS, create_app  # noqa: E402
from cvtsim.app.vehicles import MAIN_INPUTS, PART_INPUTS_SHOWN  # noqa: E402
from cvtsim.errors import ParameterError  # noqa: E402
from cvtsim.io.vehiclefile import load_vehicle  # noqa: E402
from cvtsim.params.fields import field_info  # noqa: E402
from cvtsim.simulate import simulate  # noqa: E402
from tests.support.cli import invoke, user_error  # noqa: E402

REFERENCE = {"builtin": "reference"}
BAJA = {"builtin": "baja2025"}


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app()) as c:
        yield c


def post(http, path, **body):
    return http.post(path, json=body)


def test_start_and_load_give_every_shown_input_with_unit_limits_and_value(client):
    start = client.get("/api/start").json()
    car = load_vehicle("reference").vehicle
    assert start["vehicle"] == REFERENCE
    assert [i["name"] for i in start["inputs"]] == list(MAIN_INPUTS)  # no parts on this car
    assert start["has_parts"] is False and start["choices"] == []
    for shown in start["inputs"]:
        info = field_info(shown["name"])
        assert shown["unit"] == info.unit and shown["symbol"] == info.symbol
        assert shown["value"] == getattr(car, shown["name"])
        s = shown["slider"]
        assert s["min"] <= shown["value"] <= s["max"] and s["step"] > 0
    mass = next(i for i in start["inputs"] if i["name"] == "mass")
    assert mass["allowed"] == {"min": 0.0, "max": None, "words": "greater than zero"}
    baja = post(client, "/api/load", vehicle=BAJA).json()
    assert [i["name"] for i in baja["inputs"]] == list(MAIN_INPUTS + PART_INPUTS_SHOWN)
    assert baja["choices"][0]["name"] == "cvt_model"
    assert baja["choices"][0]["options"] == ["paper", "parts"]
    names = [row["name"] for row in client.get("/api/vehicles").json()["vehicles"]]
    assert names == ["reference", "baja2025"]


def test_inputs_apply_the_set_values_read_with_units(client):
    got = post(client, "/api/inputs", vehicle=REFERENCE, set={"mass": "500 lb"}).json()
    assert got["values"]["mass"] == pytest.approx(500 * 0.45359237, rel=1e-12)


def test_run_is_what_cvtsim_run_prints(client, capsys):
    data = post(client, "/api/run", vehicle=REFERENCE, set={"gearbox_ratio": 7.5}).json()
    code, out, _ = invoke(capsys, "run", "--ratio", "7.5", "--json")
    assert code == 0
    cli = json.loads(out)
    for key in ("traversal_time", "top_speed", "top_speed_limit", "wheel_slip", "slip_time",
                "phases"):
        assert data["summary"][key] == cli[key], key
    run = simulate(load_vehicle("reference").vehicle, 7.5)
    for name in compute.SERIES:
        np.testing.assert_array_equal(np.asarray(data["series"][name]),
                                      np.asarray(run.series[name]), err_msg=name)
    assert data["phase_names"][:4] == ["clutching", "low", "shifting", "overdrive"]


def test_sweep_rows_are_the_python_sweep_over_the_ratio_slider(client):
    data = post(client, "/api/sweep", vehicle=REFERENCE).json()
    car = load_vehicle("reference").vehicle
    import cvtsim

    start = post(client, "/api/load", vehicle=REFERENCE).json()
    slider = start["inputs"][0]["slider"]
    ratios = [row["gearbox_ratio"] for row in data["rows"]]
    assert len(ratios) == compute.SWEEP_RATIOS
    # The ratio slider's range (rounded out to its step) holds the sweep's.
    assert slider["min"] <= ratios[0] < ratios[-1] <= slider["max"]
    expected = cvtsim.sweep(car, ratios, solver="exact").rows()
    assert data["rows"] == expected
    slipping = [row["gearbox_ratio"] for row in data["rows"] if row["wheel_slip"]]
    assert slipping and min(slipping) > 8.03  # the slip region starts past the limit
    times = [row["traversal_time"] for row in data["rows"]]
    assert data["least_time_row"] == int(np.nanargmin(np.array(times, dtype=float)))
    assert data["analytic_ratio"] == pytest.approx(7.2300, abs=5e-5)  # the paper's eq 8


def test_optimum_is_what_cvtsim_optimize_prints_and_kept_across_ratios(client):
    data = post(client, "/api/optimum", vehicle=REFERENCE).json()
    # The README's quick start, to the digits cvtsim optimize prints.
    assert [f"{data[k]:.4f}" for k in ("analytic_ratio", "traction_limited_ratio",
                                       "min_time_ratio", "analytic_traversal_time",
                                       "traction_limited_traversal_time")] == \
        ["7.2300", "8.0314", "8.0314", "5.1334", "5.0633"]
    assert f"{data['improvement_percent']:.2f}" == "1.37"
    # Another ratio of the same car: the same optima, not searched again.
    started = time.perf_counter()
    again = post(client, "/api/optimum", vehicle=REFERENCE, set={"gearbox_ratio": 6.5})
    assert again.json() == data
    assert time.perf_counter() - started < 0.1  # a search takes about 0.3 s; a look-up, ms
    assert float(again.headers["Server-Timing"].split("dur=")[1]) < 50


@pytest.mark.slow
def test_optimum_is_cvtsim_optimize_json_key_for_key(client, capsys):
    data = post(client, "/api/optimum", vehicle=BAJA).json()
    code, out, _ = invoke(capsys, "optimize", "baja2025", "--json")
    assert code == 0
    for key, value in json.loads(out).items():
        assert data[key] == value, key


def test_ratio_free_cache_computes_once_a_car():
    calls = []
    cache = compute.RatioFreeCache(lambda loaded: calls.append(loaded) or len(calls))
    car = load_vehicle("reference")
    assert cache(car) == 1
    assert cache(car._replace(vehicle=car.vehicle.with_ratio(6.0))) == 1
    assert cache(car._replace(vehicle=car.vehicle.replace(mass=250.0))) == 2
    assert len(calls) == 2


def test_cvt_is_the_parts_shift_curve_and_refused_without_parts(client):
    data = post(client, "/api/cvt", vehicle=BAJA).json()
    assert data == json.loads(json.dumps(cvt_curve(load_vehicle("baja2025").vehicle).to_dict()))
    refused = post(client, "/api/cvt", vehicle=REFERENCE)
    assert refused.status_code == 422
    with pytest.raises(ParameterError) as error:  # the Python API's message
        cvt_curve(load_vehicle("reference").vehicle)
    assert refused.json()["error"] == str(error.value)


def _load_back(tmp_path, text, name="saved.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return load_vehicle(str(path))


@pytest.mark.parametrize("spec, sets", [
    (BAJA, {"mass": 300.0, "helix_angle": "40 deg", "shift_speed": 3500,
            "cvt_model": "parts", "flyweight_mass": 0.072, "name": "our car"}),
    (REFERENCE, {"gearbox_ratio": 7.75, "grade": "3 deg", "hitch_force_longitudinal": 120.0,
                 "static_friction": 0.8, "rolling_resistance_coefficient": 0.05,
                 "traction_check": "force"}),
])
def test_saved_file_loads_back_to_the_same_car(client, tmp_path, spec, sets):
    saved = post(client, "/api/save", vehicle=spec, set=sets).json()
    assert saved["file"] == f"{spec['builtin']}.toml"
    edited = post(client, "/api/inputs", vehicle=spec, set=sets).json()
    back = _load_back(tmp_path, saved["text"])
    got = post(client, "/api/load", vehicle={"text": saved["text"], "file": "saved.toml"}).json()
    assert got["values"] == edited["values"]  # every input, the parts' too
    assert back.name == edited["name"]
    expected = post(client, "/api/run", vehicle=spec, set=sets).json()["summary"]
    assert simulate(back.vehicle, None, back.settings).summary() == expected
    assert "set in cvtsim app" in saved["text"]
    # Saved again unchanged, the file stays as it is.
    again = post(client, "/api/save", vehicle={"text": saved["text"], "file": "x.toml"}).json()
    assert again == {"text": saved["text"], "file": "x.toml"}


def test_csv_is_what_cvtsim_run_writes(client, capsys):
    got = post(client, "/api/csv", vehicle=REFERENCE, set={"gearbox_ratio": 9.0})
    assert got.headers["content-type"].startswith("text/csv")
    assert "attachment" in got.headers["content-disposition"]
    code, out, _ = invoke(capsys, "run", "--ratio", "9", "--csv", "-")
    assert code == 0 and got.text == out


@pytest.mark.parametrize("sets, argv", [
    ({"mass": -5}, ["--set", "mass=-5"]),
    ({"mass": "5 parsecs"}, ["--set", "mass=5 parsecs"]),
    ({"mss": 250}, ["--set", "mss=250"]),
    ({"shift_speed": 1000}, ["--set", "shift_speed=1000"]),
    ({"traction_check": "grip"}, ["--set", "traction_check=grip"]),
    ({"helix_angle": "30 deg"}, ["--set", "helix_angle=30deg"]),
])
def test_bad_input_gets_the_command_lines_line(client, capsys, sets, argv):
    got = post(client, "/api/run", vehicle=REFERENCE, set=sets)
    assert got.status_code == 422
    assert "cvtsim: error: " + got.json()["error"] == user_error(capsys, "run", *argv)


def test_bad_vehicle_file_gets_the_command_lines_line(client, capsys, tmp_path, monkeypatch):
    text = tmp_path / "bad.toml"
    text.write_text('name = "bad"\n[chassis]\nmass = -3\n', encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    got = post(client, "/api/load", vehicle={"text": text.read_text(), "file": "bad.toml"})
    assert got.status_code == 422
    assert "cvtsim: error: " + got.json()["error"] == user_error(capsys, "vehicle", "bad.toml")
    broken = post(client, "/api/run", vehicle={"text": "mass = = 3", "file": "dir/b.toml"})
    assert broken.status_code == 422 and broken.json()["error"].startswith("b.toml")


@pytest.mark.parametrize("body, status, words", [
    (b"not json", 400, "request: the body must be one JSON object"),
    (b"[1, 2]", 400, "request: the body must be one JSON object"),
    (b"{}", 422, "vehicle = None: must be"),
    (b'{"vehicle": {"builtin": "ref"}}', 422, "vehicle.builtin = ref: not a built-in vehicle"),
    (b'{"vehicle": {"text": 3}}', 422, "vehicle.text = 3: must be the vehicle file's text"),
    (b'{"vehicle": {"builtin": "reference"}, "set": [1]}', 422, "set = [1]: must be an object"),
    (b'{"vehicle": {"builtin": "reference"}, "set": {"mass": true}}', 422, "mass = True: must be"),
    (b'{"vehicle": {"builtin": "reference"}, "set": {"name": ""}}', 422, "name = : must be"),
    (b'{"vehicle": {"builtin": "reference"}, "seq": "2"}', 422, "seq = 2: must be a whole"),
    (b'{"vehicle": {"builtin": "reference"}, "client": 5}', 422, "client = 5: must be"),
])
def test_malformed_requests_are_refused_in_one_line(client, body, status, words):
    got = client.post("/api/run", content=body)
    assert got.status_code == status
    message = got.json()["error"]
    assert message.startswith(words) and "\n" not in message


def test_a_vehicle_text_too_long_is_refused(client):
    got = post(client, "/api/load", vehicle={"text": "#" * 1_000_001, "file": "big.toml"})
    assert got.status_code == 422
    assert got.json()["error"].startswith("vehicle.text = (1,000,001 characters): must be at most")


def test_the_server_keeps_running_after_bad_input(client):
    assert post(client, "/api/run", vehicle=REFERENCE, set={"mass": -1}).status_code == 422
    assert post(client, "/api/run", vehicle=REFERENCE).status_code == 200


def test_warnings_come_back_as_lines(client):
    got = post(client, "/api/run", vehicle=REFERENCE,
               set={"traction_check": "paper", "grade": "2 deg"}).json()
    assert any(w.startswith('traction_check = "paper" with grade not 0') for w in got["warnings"])


def test_an_older_request_is_dropped_once_a_newer_one_arrived(client):
    first = post(client, "/api/run", vehicle=REFERENCE, seq=5, client="page-a")
    assert first.status_code == 200
    older = post(client, "/api/run", vehicle=REFERENCE, seq=4, client="page-a")
    assert older.status_code == 409 and older.json()["overtaken"] is True
    # Another page's numbers, and another kind's, are their own (computed:
    # this car has no parts to draw the shift curve of, not overtaken).
    assert post(client, "/api/run", vehicle=REFERENCE, seq=1, client="page-b").status_code == 200
    assert post(client, "/api/cvt", vehicle=REFERENCE, seq=1, client="page-a").status_code == 422


def test_a_request_overtaken_while_waiting_is_not_computed(monkeypatch):
    """Two runs wait behind a third; the older of the two is answered 409
    without a run, the newer is run."""
    app = create_app()
    gate = app.state.gate
    runs = []
    real = compute.run_data
    monkeypatch.setattr(compute, "run_data", lambda loaded: runs.append(1) or real(loaded))
    results = {}
    with TestClient(app) as c:
        lock = gate.lock("run")
        lock.acquire()

        def send(seq):
            results[seq] = post(c, "/api/run", vehicle=REFERENCE, seq=seq, client="p").status_code

        threads = [threading.Thread(target=send, args=(seq,)) for seq in (1, 2)]
        for seq, thread in enumerate(threads, start=1):
            thread.start()
            while gate.is_newest("p", "run", seq - 1):  # until request seq has arrived
                time.sleep(0.005)
        lock.release()
        for t in threads:
            t.join(10)
            assert not t.is_alive()
    assert results == {1: 409, 2: 200}
    assert len(runs) == 1


def test_a_server_on_the_loopback_refuses_other_host_names():
    with TestClient(create_app(trusted_hosts=LOOPBACK_HOSTS), base_url="http://127.0.0.1") as c:
        assert c.get("/api/vehicles").status_code == 200
        assert c.get("/api/vehicles", headers={"host": "evil.example"}).status_code == 400


def test_create_app_refuses_a_bad_vehicle_file(tmp_path):
    from cvtsim.errors import VehicleFileError

    bad = tmp_path / "bad.toml"
    bad.write_text("[chassis]\nmass = -3\n", encoding="utf-8")
    with pytest.raises(VehicleFileError, match="bad.toml: chassis.wheelbase: missing"):
        create_app(str(bad))
