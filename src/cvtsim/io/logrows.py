"""Reading a log's text: its header, then its rows, streamed.

The rows are read one at a time into one array of numbers a column that is
wanted (a log of any length in memory of about 8 bytes a wanted cell); every
row must have a cell for each column of the header (a header missing a
column would shift every column after it), except the last, which a logger
that lost its power may have cut short: it is left out, with a warning.

The separator is the header's most frequent of comma, semicolon and tab.
With semicolons or tabs a cell may have a decimal comma (``1,5``), as a
spreadsheet in a comma-decimal locale writes it. A cell that is no number
(``abc``) is no sample; how many there are is counted, column by column.

A file is read as UTF-8, else as Latin-1 (a Windows logger's degree sign in
a unit).
"""

from __future__ import annotations

import codecs
import contextlib
import csv
import io
from array import array
from dataclasses import dataclass, field

import numpy as np

from cvtsim.errors import LogError

#: Separators a log may use, the first winning a tie.
DELIMITERS = (",", ";", "\t")


@dataclass(frozen=True)
class Header:
    """A log's header: ``columns`` as ``(name, unit or None)`` pairs, the
    ``format`` (``"csv"`` or ``"racecapture"``), the ``delimiter`` and the
    ``line`` it is on (1 for the file's first)."""

    columns: list
    format: str
    delimiter: str
    line: int


@dataclass
class Column:
    """A column's numbers as read, NaN for an empty cell or one that is no
    number; ``filled`` counts the non-empty cells, ``unreadable`` those that
    are no number, the first of which is ``first_bad`` on line ``first_bad_line``."""

    values: array = field(default_factory=lambda: array("d"))
    filled: int = 0
    unreadable: int = 0
    first_bad: str = ""
    first_bad_line: int = 0


@dataclass(frozen=True)
class Rows:
    """The wanted columns (index -> :class:`Column`, values as arrays),
    the file line of each row, and the warnings the reading gave."""

    columns: dict
    lines: np.ndarray
    warnings: tuple


@contextlib.contextmanager
def open_text(path, source: str):
    """A text stream of the log at ``path`` (a file name or a stream)."""
    if hasattr(path, "read"):
        first = path.read(0)
        if isinstance(first, bytes):
            yield io.StringIO(_decode(path.read(), source))
        else:
            yield path
        return
    try:
        encoding = _encoding(path, source)
        with open(path, encoding=encoding, newline="") as stream:
            yield stream
    except FileNotFoundError:
        raise LogError(source, None, None, "no such file") from None
    except IsADirectoryError:
        raise LogError(source, None, None, "is a directory; give a log file (CSV)") from None
    except OSError as error:
        raise LogError(source, None, None,
                       f"cannot be read ({error.strerror or error})") from None


def _encoding(path, source: str) -> str:
    """UTF-8 (with or without its byte-order mark) if the whole file is, else
    Latin-1; checked a megabyte at a time."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    with open(path, "rb") as handle:
        chunk = handle.read(1 << 20)
        if b"\0" in chunk[:4096]:
            raise LogError(source, None, None, "is a binary file; export the log as CSV")
        try:
            while chunk:
                decoder.decode(chunk)
                chunk = handle.read(1 << 20)
            decoder.decode(b"", final=True)
        except UnicodeDecodeError:
            # Loggers on Windows write Latin-1 (a degree sign in a unit).
            return "latin-1"
    return "utf-8-sig"


def _decode(raw: bytes, source: str) -> str:
    if b"\0" in raw[:4096]:
        raise LogError(source, None, None, "is a binary file; export the log as CSV")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def read_header(stream, source: str, plain_cell, racecapture_cell) -> Header:
    """The first non-blank line as a :class:`Header`; ``plain_cell`` and
    ``racecapture_cell`` turn a header cell into ``(name, unit)``."""
    line_number = 0
    for line in stream:
        line_number += 1
        line = line.rstrip("\r\n")
        if line.strip():
            break
    else:
        raise LogError(source, None, None, "is empty; a log is CSV with a header row")
    line = line.lstrip("\ufeff")
    delimiter = max(DELIMITERS, key=line.count)
    cells = split_cells(line, delimiter)
    if cells[0].count("|") == 4:
        return Header([racecapture_cell(cell, source) for cell in cells], "racecapture",
                      delimiter, line_number)
    cells = next(csv.reader([line], delimiter=delimiter))
    return Header([plain_cell(cell) for cell in cells], "csv", delimiter, line_number)


def split_cells(line: str, delimiter: str) -> list[str]:
    """A line's cells, split on ``delimiter`` outside double quotes (quotes kept)."""
    cells, current, quoted = [], [], False
    for char in line:
        if char == '"':
            quoted = not quoted
            current.append(char)
        elif char == delimiter and not quoted:
            cells.append("".join(current))
            current = []
        else:
            current.append(char)
    cells.append("".join(current))
    return cells


def _cells_error(source, line, cells, columns) -> LogError:
    return LogError(source, f"line {line}", f"{cells} cells",
                    f"the header has {columns} columns; every row must have a cell for each")


def read_rows(stream, header: Header, wanted, source: str) -> Rows:
    """The rows after the header: the numbers of the ``wanted`` column
    indices, row by row (a blank row skipped)."""
    width = len(header.columns)
    columns = {index: Column() for index in wanted}
    targets = [(index, column, column.values.append) for index, column in columns.items()]
    lines = array("q")
    comma = header.delimiter != ","
    reader = csv.reader(stream, delimiter=header.delimiter)
    short = None  # (line, cells) of a short row: refused unless it is the last
    nan = float("nan")
    for row in reader:
        if len(row) != width:
            if not any(cell.strip() for cell in row):
                continue
            if short is not None or len(row) > width:
                raise _cells_error(source, *(short or (header.line + reader.line_num, len(row))),
                                   width)
            short = (header.line + reader.line_num, len(row))
            continue
        if short is not None:
            raise _cells_error(source, *short, width)
        line = header.line + reader.line_num
        lines.append(line)
        for index, column, append in targets:
            cell = row[index]
            try:
                append(float(cell))
            except ValueError:
                cell = cell.strip()
                if not cell:
                    append(nan)
                    continue
                append(_number(cell, comma, column, line))
            column.filled += 1
    said = []
    if short is not None:
        said.append(f"{source}: line {short[0]} has {short[1]} of the header's {width} cells "
                    "(the log ends mid-line: the logger stopped?); left out")
    return Rows(columns=columns, lines=np.array(lines, dtype=np.int64), warnings=tuple(said))


def _number(cell: str, comma: bool, column: Column, line: int) -> float:
    """A cell that ``float`` did not read: with a decimal comma, else no number."""
    if comma and "," in cell:
        try:
            return float(cell.replace(",", "."))
        except ValueError:
            pass
    if column.unreadable == 0:
        column.first_bad, column.first_bad_line = cell, line
    column.unreadable += 1
    return float("nan")

