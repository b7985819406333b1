"""Reading a log's text: its header, then its rows, streamed.

The rows are read a chunk of text at a time into arrays of numbers, one a
column that is wanted (a log of any length in memory of about 8 bytes a
wanted cell, besides a chunk's text): a chunk of plain rows is split and
converted at once, one with quotes, blank rows or a row of the wrong length
row by row with :mod:`csv`. Every row must have a cell for each column of
the header (a header missing a column would shift every column after it),
except the last, which a logger that lost its power may have cut short: it
is left out, with a warning.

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
import math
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
    rates: tuple = ()  #: each column's rate [Hz] as a RaceCapture header gives it (else None)


@dataclass
class Column:
    """A column's numbers as read (arrays, a chunk of rows each), NaN for an empty cell or one that is no
    number; ``filled`` counts the non-empty cells, ``unreadable`` those that
    are no number, the first of which is ``first_bad`` on line ``first_bad_line``."""

    values: list = field(default_factory=list)  #: arrays, a chunk of rows each
    filled: int = 0
    unreadable: int = 0
    first_bad: str = ""
    first_bad_line: int = 0

    def numbers(self) -> np.ndarray:
        """The column's numbers, one a row (its chunks joined, and let go)."""
        if len(self.values) != 1:
            self.values = [np.concatenate(self.values) if self.values else np.zeros(0)]
        return self.values[0]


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
                      delimiter, line_number, tuple(_rate(cell) for cell in cells))
    cells = next(csv.reader([line], delimiter=delimiter))
    return Header([plain_cell(cell) for cell in cells], "csv", delimiter, line_number,
                  (None,) * len(cells))


def _rate(cell: str) -> float | None:
    """A RaceCapture header cell's rate [Hz] (its last field), or None."""
    try:
        rate = float(cell.split("|")[-1].strip().strip('"'))
    except ValueError:
        return None
    return rate if rate > 0 else None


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


#: Text read at a time [characters, about]: its rows are converted together.
CHUNK_CHARS = 1 << 22


def read_rows(stream, header: Header, wanted, source: str) -> Rows:
    """The rows after the header: the numbers of the ``wanted`` column
    indices, :data:`CHUNK_CHARS` of text at a time (a blank row skipped)."""
    reader = _RowReader(header, wanted, source)
    line = header.line  # the lines read so far
    while True:
        chunk = stream.readlines(CHUNK_CHARS)
        if not chunk:
            break
        if not reader.fast(chunk, line):
            reader.slow(chunk, line)
        line += len(chunk)
    said = []
    if reader.short is not None:
        line, cells = reader.short
        said.append(f"{source}: line {line} has {cells} of the header's {reader.width} cells "
                    "(the log ends mid-line: the logger stopped?); left out")
    return Rows(columns=reader.columns, lines=np.frombuffer(reader.lines, dtype=np.int64),
                warnings=tuple(said))


class _RowReader:
    """The state of :func:`read_rows`: the columns so far, each row's line,
    and a short row that is refused unless it is the last."""

    def __init__(self, header: Header, wanted, source: str):
        self.width = len(header.columns)
        self.delimiter = header.delimiter
        self.comma = header.delimiter != ","  # a decimal comma may be read
        self.source = source
        self.columns = {index: Column() for index in wanted}
        self.lines = array("q")
        self.short = None  # (line, cells)

    def fast(self, chunk, line) -> bool:
        """Convert a chunk of plain rows (no quotes, no blank row, each with
        the header's cells) at once; False, having done nothing, for another."""
        text = "".join(chunk)
        if self.short is not None or '"' in text:
            return False
        rows = text.splitlines()
        if len(rows) != len(chunk) or rows.count("") or \
                [r.count(self.delimiter) for r in rows].count(self.width - 1) != len(rows):
            return False
        joined = self.delimiter.join(rows)
        if self.comma:
            joined = joined.replace(",", ".")
        cells = joined.split(self.delimiter)
        first = len(self.lines)
        self.lines.extend(range(line + 1, line + 1 + len(rows)))
        for index, column in self.columns.items():
            self._convert(cells[index::self.width], column, first)
        return True

    def slow(self, chunk, line) -> None:
        """Convert a chunk row by row (:mod:`csv`, quotes and all), checking
        each row's cells."""
        reader = csv.reader(chunk, delimiter=self.delimiter)
        rows = []
        first = len(self.lines)
        for row in reader:
            here = line + reader.line_num
            if len(row) != self.width:
                if not any(cell.strip() for cell in row):
                    continue
                if self.short is not None or len(row) > self.width:
                    raise self._cells_error(*(self.short or (here, len(row))))
                self.short = (here, len(row))
                continue
            if self.short is not None:
                raise self._cells_error(*self.short)
            self.lines.append(here)
            rows.append(row)
        for index, column in self.columns.items():
            self._convert([row[index] for row in rows], column, first)

    def _cells_error(self, line, cells) -> LogError:
        return LogError(self.source, f"line {line}", f"{cells} cells",
                        f"the header has {self.width} columns; every row must have a cell "
                        "for each")

    def _convert(self, cells, column: Column, first: int) -> None:
        """A column's cells of a chunk (its rows from row ``first``): at once
        where each is a number, else cell by cell."""
        try:
            numbers = np.array(cells, dtype=np.float64)
            column.filled += len(cells)
        except ValueError:
            numbers = np.array([_cell(cell, self.comma, column, self.lines[first + k])
                                for k, cell in enumerate(cells)], dtype=np.float64)
        column.values.append(numbers)


def _cell(cell: str, comma: bool, column: Column, line: int) -> float:
    """One cell's number: NaN for an empty one (not counted as filled)."""
    try:
        number = float(cell)
    except ValueError:
        cell = cell.strip()
        if not cell:
            return math.nan
        number = _number(cell, comma, column, line)
    column.filled += 1
    return number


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

