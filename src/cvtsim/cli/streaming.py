"""A CSV written a chunk of rows at a time (:func:`csv_stream`), for a
result too large to hold: to standard output as the rows come (``--csv -``),
or into a temporary file beside the target, renamed into place at the end:
whole or not at all, and no partial file left by an error or by Ctrl-C."""

from __future__ import annotations

import contextlib
import os
import tempfile

import click

from cvtsim.cli._common import STDOUT, CliError


class CsvStream:
    """Where :func:`csv_stream` writes: :meth:`write` takes each chunk's CSV
    text (its header row first); the header is written once."""

    def __init__(self, handle):
        self._handle = handle
        self._headed = False
        self.rows = 0

    def write(self, text: str) -> None:
        header, _, rows = text.partition("\n")
        if not self._headed:
            self._headed = True
            self._put(header + "\n")
        self.rows += rows.count("\n")
        self._put(rows)

    def _put(self, text: str) -> None:
        if self._handle is None:
            click.echo(text, nl=False)
        else:
            self._handle.write(text)


@contextlib.contextmanager
def csv_stream(path: str, option: str = "--csv"):
    """A :class:`CsvStream` to ``path`` (already checked: replaced if it
    exists) or, for ``-``, to standard output. The file appears, whole, when
    the block ends without an error; otherwise it is removed and the old file
    (if any) is left as it was. An OS error becomes a :class:`CliError`."""
    if path == STDOUT:
        yield CsvStream(None)
        return
    from cvtsim.io.files import place_file, umask, writable_target  # noqa: PLC0415

    temporary = None
    try:
        folder, name = os.path.split(writable_target(path, True)[0])
        with tempfile.NamedTemporaryFile("w", encoding="utf-8", newline="", dir=folder,
                                         prefix=f".{name}.", suffix=".tmp",
                                         delete=False) as handle:
            temporary = handle.name
            yield CsvStream(handle)
        os.chmod(temporary, 0o666 & ~umask())  # mkstemp's file is private; a new file is not
        place_file(temporary, path, overwrite=True)
    except OSError as error:
        raise CliError(f"{option} = {path}: cannot write ({error.strerror or error})") from None
    finally:
        if temporary is not None and os.path.lexists(temporary):
            os.unlink(temporary)
