"""Reading a TOML input file (a vehicle file, a study file): its bytes, at
most :data:`MAX_FILE_SIZE` of a regular file, as UTF-8 text, and the text
parsed, a syntax error told with its line and column (and a hint for a value
with a unit left unquoted). Every problem is a :class:`VehicleFileError`
naming the file; a study file's reader words it for a study file.
"""

from __future__ import annotations

import re
import stat
import tomllib
from pathlib import Path

from cvtsim.errors import StudyFileError, VehicleFileError
from cvtsim.units import split_quantity

#: The largest vehicle file read [bytes]: a complete file is a few kB, and a
#: torque table of ten thousand points fits in a fraction of this.
MAX_FILE_SIZE = 1 << 20


def read_file_bytes(path: Path, source: str) -> bytes:
    """The bytes of the file ``path`` (at most :data:`MAX_FILE_SIZE`), or a
    :class:`VehicleFileError` naming ``source`` that says why it cannot be read."""
    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise VehicleFileError(source, allowed="is a directory, not a vehicle file")
        if not stat.S_ISREG(info.st_mode):
            raise VehicleFileError(
                source, allowed="is not a regular file (a device, a pipe or a socket); "
                "a vehicle file is a TOML text file")
        if info.st_size > MAX_FILE_SIZE:
            raise VehicleFileError(source, allowed=_too_big(info.st_size))
        with path.open("rb") as file:
            raw = file.read(MAX_FILE_SIZE + 1)
    except FileNotFoundError:
        raise VehicleFileError(source, allowed="no such file") from None
    except IsADirectoryError:
        raise VehicleFileError(source, allowed="is a directory, not a vehicle file") from None
    except PermissionError:
        raise VehicleFileError(source, allowed="permission denied") from None
    except OSError as error:
        raise VehicleFileError(source, allowed=f"cannot be read ({error.strerror or error})") \
            from None
    if len(raw) > MAX_FILE_SIZE:  # it grew while being read
        raise VehicleFileError(source, allowed=_too_big(len(raw)))
    return raw


def _too_big(size: int) -> str:
    return (f"is {size:,} bytes, more than a vehicle file can be "
            f"({MAX_FILE_SIZE:,} bytes, 1 MiB); is it the right file?")


def decode_text(raw: bytes, source: str) -> str:
    """The file's bytes ``raw`` as text, or a :class:`VehicleFileError` naming ``source``."""
    try:
        return raw.decode("utf-8-sig")  # a byte-order mark, as some editors write, is fine
    except UnicodeDecodeError as error:
        raise VehicleFileError(
            source, allowed=f"is not UTF-8 text (byte {error.start}); a vehicle file is TOML"
        ) from None


_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")
_TOML_END = re.compile(r"\s*\(at end of document\)\s*$")


def parse_toml(text: str, source: str) -> dict:
    """The TOML document ``text`` as a dict, or a :class:`VehicleFileError`
    naming ``source`` with the line and column of a syntax error."""
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise VehicleFileError(
            source, allowed="TOML nested too deeply (arrays or tables hundreds of levels "
            "inside one another); a vehicle file needs at most a list in a table") from None
    except tomllib.TOMLDecodeError as error:
        message = " ".join(str(error).split())
        position = _TOML_POSITION.search(message)
        hint = ""
        if position:
            line = int(position.group(1))
            where = f"line {line}, column {position.group(2)}"
            message = message[: position.start()]
            hint = _syntax_hint(text.splitlines()[line - 1] if line <= len(text.splitlines())
                                else "")
        elif _TOML_END.search(message):
            where = f"line {max(1, len(text.splitlines()))} (end of file)"
            message = message[: _TOML_END.search(message).start()]
        else:
            where = "TOML"
        raise VehicleFileError(
            source, where,
            allowed=f"TOML syntax error: {message[:1].lower()}{message[1:]}{hint}",
        ) from None


# key = 500 lb: a number and a unit, not quoted.
_UNQUOTED_QUANTITY = re.compile(
    r"^\s*(?P<key>[A-Za-z0-9_-]+)\s*=\s*(?P<value>[-+]?\.?\d[^\"'#\[\]{}]*?)\s*(?:#.*)?$")


def _syntax_hint(line: str) -> str:
    """A hint for a line that is a classic slip: a value with a unit unquoted."""
    match = _UNQUOTED_QUANTITY.match(line)
    if not match:
        return ""
    parts = split_quantity(match.group("value"))
    if parts is None or not parts[1]:
        return ""
    key, value = match.group("key"), match.group("value").strip()
    return f"; put a value with a unit in quotes: {key} = \"{value}\""


def read_toml(path, word: str = "file") -> tuple[dict, str]:
    """The parsed TOML file at ``path`` and its name as messages give it; a
    problem reading it is a :class:`~cvtsim.errors.StudyFileError` that
    calls it a ``word`` (``"study file"``)."""
    source = str(path)
    try:
        return parse_toml(decode_text(read_file_bytes(Path(path), source), source), source), \
            source
    except VehicleFileError as error:  # worded for a vehicle file
        raise StudyFileError(error.source, error.location,
                             allowed=error.allowed.replace("vehicle file", word)) from None

