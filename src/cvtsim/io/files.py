"""Files written whole or not at all: into a temporary file beside the
target, then renamed into place, so that a reader never sees half a file and
an interrupted write leaves the old file as it was."""

from __future__ import annotations

import os
import tempfile


def write_new_file(path, text: str, overwrite: bool = False) -> None:
    """Write ``text`` to ``path`` whole or not at all: into a temporary file
    beside it, then renamed into place. Raises :class:`FileExistsError` if
    ``path`` exists and ``overwrite`` is false, :class:`IsADirectoryError` if
    it is a folder."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a folder; give a file name")
    if not overwrite and os.path.lexists(path):
        raise FileExistsError(f"{path} already exists; pass overwrite=True to replace it")
    folder, name = os.path.split(os.path.abspath(path))
    handle = tempfile.NamedTemporaryFile("w", encoding="utf-8", newline="", dir=folder,
                                         prefix=f".{name}.", suffix=".tmp", delete=False)
    try:
        with handle:
            handle.write(text)
        if not overwrite and os.path.lexists(path):  # appeared meanwhile
            raise FileExistsError(f"{path} already exists; pass overwrite=True to replace it")
        os.replace(handle.name, path)
    except BaseException:
        os.unlink(handle.name)
        raise


def write_or_return(text: str, path, overwrite: bool = False) -> str | None:
    """``text`` when ``path`` is None, else :func:`write_new_file` and None."""
    if path is None:
        return text
    write_new_file(path, text, overwrite)
    return None
