"""The page in a real browser: Debian's headless Chromium driven by
Playwright (pointed at the system's browser; none is downloaded). The app
is served on 127.0.0.1 from a thread; the test moves the ratio slider,
reads back the time to the distance the page shows and holds it equal to
what ``cvtsim run --ratio`` prints, and a bad value's line to the command
line's; every request the page makes must go to 127.0.0.1. It saves the
user guide's screenshot, docs/images/app.png."""

import os
import re
import shutil
import threading
import time
from pathlib import Path
from urllib.parse import urlparse

import pytest

from tests.support.cli import invoke, user_error

CHROMIUM = Path("/usr/bin/chromium")
INSTALL = ("the browser test needs Chromium and Playwright: apt-get install chromium "
           "(Debian's headless browser) and pip install playwright (its driver; never "
           "`playwright install`, which downloads a browser)")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "images" / "app.png"

pytestmark = pytest.mark.slow


def missing(reason: str):
    """Skip the browser test, or fail it where CI asks for the browser
    (``CVTSIM_REQUIRE_BROWSER=1``, set by ``.ci/run``)."""
    if os.environ.get("CVTSIM_REQUIRE_BROWSER"):
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists() and shutil.which("chromium") is None:
        missing(f"no Chromium at {CHROMIUM}: {INSTALL}")
    try:
        from playwright import sync_api
    except ImportError:
        missing(INSTALL)
    with sync_api.sync_playwright() as playwright:
        chromium = playwright.chromium.launch(
            executable_path=str(CHROMIUM if CHROMIUM.exists() else shutil.which("chromium")),
            args=ARGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def address():
    """The app served on 127.0.0.1, a free port, from a thread."""
    uvicorn = pytest.importorskip("uvicorn", reason="pip install 'cvtsim[app]'")
    from cvtsim.app.server import LOOPBACK_HOSTS, create_app
    from cvtsim.cli.app import listening_socket

    sock = listening_socket("127.0.0.1", 0)
    server = uvicorn.Server(uvicorn.Config(create_app(trusted_hosts=LOOPBACK_HOSTS),
                                           log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.02)
    assert server.started
    yield f"http://127.0.0.1:{sock.getsockname()[1]}/"
    server.should_exit = True
    thread.join(10)
    sock.close()


def move(page, name: str, value: str) -> str:
    """Move the slider of the input ``name`` to ``value`` as a hand would
    (an input event); return the value the slider took."""
    return page.evaluate("""([name, value]) => {
        const slider = document.getElementById(`input-${name}`);
        slider.value = value;
        slider.dispatchEvent(new Event("input", {bubbles: true}));
        return slider.value;
    }""", [name, value])


def shown_for_ratio(page, ratio: str) -> str:
    page.wait_for_function("r => document.getElementById('summary').dataset.ratio === r",
                           arg=str(float(ratio)).removesuffix(".0"), timeout=20_000)
    return page.inner_text("#traversal-time")


def test_the_slider_shows_what_cvtsim_run_prints_and_nothing_leaves_the_machine(
        browser, address, capsys):
    page = browser.new_page(viewport={"width": 1400, "height": 1250})
    requests, errors = [], []
    page.on("request", lambda request: requests.append(request.url))
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(address)
    page.wait_for_selector("body[data-ready=true]", timeout=20_000)
    page.wait_for_function("document.getElementById('opt-traction').textContent !== '-'",
                           timeout=20_000)
    assert page.inner_text("#opt-traction") == "8.0314"  # cvtsim optimize's

    for wanted in ("7.5", "8.6"):
        ratio = move(page, "gearbox_ratio", wanted)
        assert ratio == wanted
        shown = shown_for_ratio(page, ratio)
        code, out, err = invoke(capsys, "run", "--ratio", ratio)
        assert code == 0, err
        printed = re.search(r"^traversal time +(\S+) s$", out, re.M).group(1)
        assert shown == printed, (ratio, shown, printed)

    # Bad input in a field: the command line's line in the page, the row marked.
    page.fill("#field-mass", "-5 kg")
    page.press("#field-mass", "Enter")
    page.wait_for_selector(".input.bad[data-name=mass]", timeout=20_000)
    assert page.inner_text("#message") == user_error(capsys, "run", "--set", "mass=-5 kg")
    page.fill("#field-mass", "226.8")
    page.press("#field-mass", "Enter")
    page.wait_for_function("!document.querySelector('.input.bad')", timeout=20_000)
    assert page.inner_text("#message") == ""

    # A second design pinned beside this one: the inputs that differ listed.
    page.click("#pin")
    move(page, "gearbox_ratio", "8.03")
    shown_for_ratio(page, "8.03")
    differences = page.inner_text("#differences")
    assert differences.strip() == "gearbox_ratio: 8.6 \u2192 8.03"
    page.wait_for_function("!document.querySelector('.pending')", timeout=20_000)
    page.wait_for_timeout(300)  # the charts' last redraw
    SCREENSHOT.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(SCREENSHOT), full_page=True)

    assert errors == []
    hosts = {urlparse(url).hostname for url in requests}
    assert hosts == {"127.0.0.1"}, sorted(set(requests))
    assert len(requests) >= 10  # the page, its files and its computations
    page.close()
