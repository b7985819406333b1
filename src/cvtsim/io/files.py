"""Files written whole or not at all: into a temporary file beside the
target, then renamed into place, so that a reader never sees half a file and
an interrupted write leaves the old file as it was."""

from __future__ import annotations

import os
import tempfile


def write_new_file(path, text: str | bytes, overwrite: bool = False) -> None:
    """Write ``text`` (or bytes) to ``path`` whole or not at all: into a
    temporary file beside it, then moved into place, with the permissions of
    any new file (the umask's). Raises :class:`FileExistsError` if ``path``
    exists and ``overwrite`` is false (checked again as the file is moved into
    place: a hard link, which never replaces a file, where the file system has
    them), :class:`IsADirectoryError` if it is a folder."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a folder; give a file name")
    if not overwrite and os.path.lexists(path):
        raise _exists(path)
    folder, name = os.path.split(os.path.abspath(path))
    binary = isinstance(text, bytes)
    handle = tempfile.NamedTemporaryFile("wb" if binary else "w",
                                         encoding=None if binary else "utf-8",
                                         newline=None if binary else "", dir=folder,
                                         prefix=f".{name}.", suffix=".tmp", delete=False)
    try:
        with handle:
            handle.write(text)
        os.chmod(handle.name, 0o666 & ~umask())  # mkstemp's file is private; a new file is not
        if overwrite:
            os.replace(handle.name, path)
        else:
            _link_into_place(handle.name, path)
    finally:
        if os.path.lexists(handle.name):  # not moved, or linked: the temporary goes
            os.unlink(handle.name)


def _exists(path: str) -> FileExistsError:
    return FileExistsError(f"{path} already exists; pass overwrite=True to replace it")


def _link_into_place(temporary: str, path: str) -> None:
    """``temporary`` as the new file ``path``, never over an existing one."""
    try:
        os.link(temporary, path)  # atomic, and never over an existing file
    except FileExistsError:
        raise _exists(path) from None
    except OSError:  # no hard links on this file system
        if os.path.lexists(path):
            raise _exists(path) from None
        os.replace(temporary, path)


def umask() -> int:
    """The process's file mode creation mask (read without changing it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_or_return(text: str, path, overwrite: bool = False) -> str | None:
    """``text`` when ``path`` is None, else :func:`write_new_file` and None."""
    if path is None:
        return text
    write_new_file(path, text, overwrite)
    return None
