"""``cvtsim app``: its address printed, the browser opened (or not), a
warning in one line for an address beyond the loopback, one line for a
missing extra, a port in use and a bad vehicle; and Ctrl-C stopping it
cleanly (a real server in a subprocess, the slow tier)."""

import os
import signal
import subprocess
import sys
import urllib.request

import pytest

from tests.support.cli import invoke, user_error

pytest.importorskip("uvicorn", reason="the app needs its extra: pip install 'cvtsim[app]'")
pytest.importorskip("starlette", reason="the app needs its extra: pip install 'cvtsim[app]'")


@pytest.fixture
def no_serving(monkeypatch):
    """uvicorn's server made to start and return at once; the pages the
    command opens recorded instead of opened."""
    import uvicorn

    def run(self, sockets=None):
        self.started = True
        self.ran_on = sockets[0].getsockname()

    monkeypatch.setattr(uvicorn.Server, "run", run)
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url: opened.append(url))
    return opened


def test_it_prints_its_address_and_opens_the_browser(capsys, no_serving):
    code, out, err = invoke(capsys, "app", "--port", "0")
    assert code == 0, err
    line = out.splitlines()[0]
    assert line.startswith("cvtsim app: http://127.0.0.1:") and line.endswith("(Ctrl-C stops it)")
    url = line.split()[2]
    for _ in range(200):  # the browser is opened from a thread once the server is up
        if no_serving:
            break
        import time

        time.sleep(0.01)
    assert no_serving == [url]
    assert err == ""  # no warning on the loopback


def test_no_browser_opens_none_and_another_host_warns_in_one_line(capsys, no_serving):
    code, out, err = invoke(capsys, "app", "--host", "0.0.0.0", "--port", "0", "--no-browser")
    assert code == 0
    assert out.startswith("cvtsim app: http://0.0.0.0:")
    assert err.count("\n") == 1 and err.startswith("cvtsim: warning: --host = 0.0.0.0: the app "
                                                   "is open to every machine that reaches")
    assert no_serving == []


def test_a_port_in_use_is_refused_in_one_line(capsys, no_serving):
    import socket

    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    try:
        port = str(taken.getsockname()[1])
        line = user_error(capsys, "app", "--port", port, "--no-browser")
    finally:
        taken.close()
    assert line.startswith(f"cvtsim: error: --port = {port}: cannot listen on 127.0.0.1 port")
    assert line.endswith("choose another port, or --port 0 for a free one")


def test_a_bad_host_and_a_bad_vehicle_are_refused_in_one_line(capsys, tmp_path, no_serving):
    line = user_error(capsys, "app", "--host", "no such host.invalid", "--no-browser")
    assert line.startswith("cvtsim: error: --host = no such host.invalid: not an address")
    bad = tmp_path / "bad.toml"
    bad.write_text("[chassis]\nmass = -3\n", encoding="utf-8")
    line = user_error(capsys, "app", str(bad), "--no-browser")
    assert line == user_error(capsys, "vehicle", str(bad))


def test_without_the_extra_it_says_how_to_install_it(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "uvicorn", None)  # import uvicorn now fails
    line = user_error(capsys, "app", "--no-browser")
    assert line == ("cvtsim: error: cvtsim app: needs the app extra (uvicorn is not installed): "
                    "pip install 'cvtsim[app]'")


@pytest.mark.slow
def test_ctrl_c_stops_the_server_cleanly(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(p) for p in (os.path.dirname(os.path.dirname(os.path.dirname(__file__))),
                          os.path.join(os.path.dirname(__file__), "..", "..", "src"))])}
    process = subprocess.Popen([sys.executable, "-m", "cvtsim", "app", "--port", "0",
                                "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=env)
    try:
        line = process.stdout.readline()
        url = line.split()[2]
        with urllib.request.urlopen(url + "api/vehicles", timeout=10) as answer:
            assert answer.status == 200
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=20)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    assert "Traceback" not in err and err == ""
    assert out.strip() == "cvtsim app: stopped"
