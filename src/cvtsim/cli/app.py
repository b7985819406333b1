"""``cvtsim app``: the local app, a page in the browser over a server on this
machine (:mod:`cvtsim.app`). Registered on the ``cvtsim`` group by
:func:`register`; Starlette and uvicorn (the ``[app]`` extra) are imported
only when the command runs."""

from __future__ import annotations

import click

from cvtsim.cli._common import CliError, vehicle_argument

#: The port the app listens on unless told otherwise.
DEFAULT_PORT = 8050

#: The address it listens on unless told otherwise: this machine alone.
DEFAULT_HOST = "127.0.0.1"


def is_loopback(host: str) -> bool:
    """Whether ``host`` is this machine alone (127.0.0.0/8, ::1, localhost).

    >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("0.0.0.0")
    (True, True, False)
    """
    import ipaddress  # noqa: PLC0415  (the command's modules load when it runs)

    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def listening_socket(host: str, port: int):
    """A socket bound to ``host`` and ``port`` (0: a free port), or the
    reason it cannot be, in one line naming the option."""
    import socket  # noqa: PLC0415

    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            host.strip("[]"), port, type=socket.SOCK_STREAM)[0]
    except (socket.gaierror, UnicodeError) as error:
        raise CliError(f"--host = {host}: not an address of this machine ({error})") from None
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
        sock.listen(128)  # connections wait from now on, before the server takes them
    except OSError as error:
        sock.close()
        raise CliError(f"--port = {port}: cannot listen on {host} port {port} "
                       f"({error.strerror or error}); choose another port, or --port 0 for "
                       "a free one") from None
    return sock


def _open_when_ready(server, url: str) -> None:
    """Open ``url`` in the browser once ``server`` has started (a thread)."""
    import threading  # noqa: PLC0415
    import time  # noqa: PLC0415
    import webbrowser  # noqa: PLC0415

    def wait_and_open():
        deadline = time.monotonic() + 30
        while not server.started and not server.should_exit and time.monotonic() < deadline:
            time.sleep(0.05)
        if server.started:
            webbrowser.open(url)
    threading.Thread(target=wait_and_open, daemon=True).start()


@click.command("app")
@vehicle_argument
@click.option("--port", type=click.IntRange(0, 65535), default=DEFAULT_PORT, show_default=True,
              metavar="N", help="The port to listen on (0: a free one).")
@click.option("--host", default=DEFAULT_HOST, show_default=True, metavar="ADDRESS",
              help="The address to listen on; beyond this machine's own (127.0.0.1) anyone "
                   "who reaches it can use the app.")
@click.option("--no-browser", is_flag=True, help="Do not open the page in the browser.")
def app_command(vehicle, port, host, no_browser):
    """Open the app: the car's inputs as sliders, and as they move its run,
    shift curve, ratio sweep and optima, in the browser; a second design
    pinned beside; load, save and the run's CSV. The server runs on this
    machine until Ctrl-C; it reads and writes only the files you pick in
    the page. Needs the app extra: pip install 'cvtsim[app]'.

    \b
    Examples:
      cvtsim app
      cvtsim app my_car.toml --port 8051
      cvtsim app baja2025 --no-browser
    """
    try:
        import uvicorn  # noqa: PLC0415

        from cvtsim.app.server import LOOPBACK_HOSTS, create_app  # noqa: PLC0415
    except ImportError as error:
        raise CliError(f"cvtsim app: needs the app extra ({error.name or error} is not "
                       "installed): pip install 'cvtsim[app]'") from None
    loopback = is_loopback(host)
    app = create_app(vehicle, trusted_hosts=LOOPBACK_HOSTS if loopback else None)
    sock = listening_socket(host, port)
    bound = sock.getsockname()[1]
    shown = f"[{host.strip('[]')}]" if ":" in host else host
    url = f"http://{shown}:{bound}/"
    if not loopback:
        click.echo(f"cvtsim: warning: --host = {host}: the app is open to every machine that "
                   f"reaches {shown}:{bound}, not to this one alone", err=True)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False))
    click.echo(f"cvtsim app: {url} (Ctrl-C stops it)")
    if not no_browser:
        _open_when_ready(server, url)
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:  # uvicorn raises the Ctrl-C again once it has stopped
        pass
    finally:
        sock.close()
    click.echo("cvtsim app: stopped")


def register(group: click.Group) -> None:
    """Add ``app`` to the ``cvtsim`` command group."""
    group.add_command(app_command)
