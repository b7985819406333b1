"""One export layer for every result: a result describes its fields once, as
a JSON object (:meth:`Exportable.json_data`) and as a table of columns
(:meth:`Exportable.table`); ``to_json``, ``to_csv`` and ``to_pandas`` are
written here, from that description, and nowhere else.

A CSV header cell is ``name [unit]`` (``name`` alone for a column without a
unit); a cell is written by its column's formatter (:func:`number_cell`,
:func:`significant_cell`, :func:`flag_cell`, :func:`text_cell`, :func:`value_cell`)."""

from __future__ import annotations

import csv
import io
import json
import math
import re
from typing import Callable, NamedTuple

import numpy as np

from cvtsim.io.files import write_or_return


def json_ready(value):
    """JSON has no NaN or infinity; numpy scalars become Python numbers."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def json_text(data: dict, indent: int | None = 2, *, rows: str | None = None) -> str:
    """``json.dumps(data, indent=indent)``, the same text, except that with
    ``rows`` (a key of ``data`` whose value is a list of flat objects: numbers,
    booleans, null and plain words) that list is written one object a line,
    each object as ``json.dumps`` writes it without ``indent``:

    >>> print(json_text({"solver": "exact", "runs": [{"t": 5.0, "slip": False},
    ...                  {"t": None, "slip": True}]}, rows="runs"))
    {
      "solver": "exact",
      "runs": [
        {"t": 5.0, "slip": false},
        {"t": null, "slip": true}
      ]
    }
    >>> json_text({"runs": [{"t": 1e-05}]}, None, rows="runs")
    '{"runs": [{"t": 1e-05}]}'

    The rows go through orjson (tens of times faster than json for a sweep of
    10,000 designs) wherever its text is sure to be json's, else through
    json."""
    if rows is None:
        return json.dumps(data, indent=indent)
    pad = "" if indent is None else " " * indent
    between = "}, {" if indent is None else "},\n" + pad * 2 + "{"
    parts = []
    for key, value in data.items():
        if key != rows:
            text = json.dumps(value, indent=indent).replace("\n", "\n" + pad)
        elif value:
            text = "[" + _rows_text(list(value), between) + "]"
            if indent is not None:
                text = f"[\n{pad * 2}{text[1:-1]}\n{pad}]"
        else:
            text = "[]"
        parts.append(f"{pad}{json.dumps(key)}: {text}")
    if indent is None:
        return "{" + ", ".join(parts) + "}"
    return "{\n" + ",\n".join(parts) + "\n}" if parts else "{}"


#: An exponent of one digit, which orjson writes otherwise than json (1e-07
#: as 1e-7; json writes 1e-05 as orjson writes 0.00001, a value after ':').
_SHORT_EXPONENT = re.compile(r"e-\d(?!\d)")
#: What a word in a row may not hold for orjson's text to be made json's by
#: replacing its separators.
_SEPARATORS = re.compile(r'[,:{}\[\]"\\]')


def _rows_text(rows: list, between: str) -> str:
    """The flat objects of ``rows`` as ``json.dumps(rows)[1:-1]`` writes
    them, with ``between`` for the ``}, {`` between two of them."""
    fast = _orjson_rows(rows, between)
    return json.dumps(rows)[1:-1].replace("}, {", between) if fast is None else fast


def _orjson_rows(rows: list, between: str) -> str | None:
    """:func:`_rows_text` through orjson, or None where its text could
    differ from json's: a NaN or infinity (null in orjson), a value that is
    not a number, a boolean, null or a word, a word that is not printable
    ASCII or holds a quote, a backslash or a bracket, a float written
    otherwise (a short exponent), a word holding a separator, an integer
    beyond 64 bits, or orjson not installed."""
    try:
        import orjson  # noqa: PLC0415
    except ImportError:
        return None
    isfinite = math.isfinite
    for row in rows:
        if type(row) is not dict:
            return None
        for value in row.values():
            if value.__class__ is float and not isfinite(value):
                return None
            # (a word with a separator in it would be read as two by the
            # replacements below: such rows go through json)
            if value.__class__ is str and _SEPARATORS.search(value):
                return None
    try:
        text = orjson.dumps(rows).decode()[1:-1]
    except TypeError:  # (orjson's JSONEncodeError)
        return None
    # No quote in a word (so '":' only ends a key and ',"' only starts one),
    # one '{' a row and no '[' (no nested value, no bracket in a word).
    if (not text.isascii() or "\\" in text or "\x7f" in text or "[" in text
            or text.count("{") != len(rows) or ":0.0000" in text or ":-0.0000" in text
            or ("e-" in text and _SHORT_EXPONENT.search(text))):
        return None
    return text.replace(',"', ', "').replace('":', '": ').replace("},{", between)


def number_cell(value) -> str:
    """A number to ten significant digits; empty where it does not exist
    (None, NaN, infinite)."""
    if value is None:
        return ""
    value = float(value)
    return f"{value:.10g}" if math.isfinite(value) else ""


def significant_cell(digits: int) -> Callable:
    """A cell writer of numbers to ``digits`` significant digits (``%g``),
    an infinite or NaN one as Python writes it (``inf``, ``nan``); empty for
    None.

    >>> significant_cell(4)(2.2712345), significant_cell(4)(float("inf"))
    ('2.271', 'inf')
    """
    def cell(value) -> str:
        return "" if value is None else f"{float(value):.{digits}g}"

    return cell


def flag_cell(value) -> str:
    """``true`` or ``false``."""
    return "true" if value else "false"


def text_cell(value) -> str:
    """The value as text; empty for None."""
    return "" if value is None else str(value)


def value_cell(value) -> str:
    """A value of any kind, for a column that mixes them: a flag as
    :func:`flag_cell`, a float as :func:`number_cell`, anything else (an
    integer, a word, a list) as :func:`text_cell`.

    >>> [value_cell(v) for v in (None, True, 226.8, 1600, "paper", [1.5, 2])]
    ['', 'true', '226.8', '1600', 'paper', '[1.5, 2]']
    """
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return flag_cell(value)
    if isinstance(value, float):
        return number_cell(value)
    return text_cell(value)


class Column(NamedTuple):
    """One column of a result's table: its name, unit (None for none), one
    value a row, and how a value is written in a CSV cell."""

    name: str
    unit: str | None
    values: object
    cell: Callable = number_cell

    @property
    def heading(self) -> str:
        return self.name if self.unit is None else f"{self.name} [{self.unit}]"


def require_pandas(what: str):
    """The pandas module, or an :class:`ImportError` saying that ``what``
    needs it (pandas is optional: ``pip install pandas``)."""
    try:
        import pandas  # noqa: PLC0415
    except ImportError:
        raise ImportError(f"{what}() needs pandas, which is optional and not installed: "
                          "pip install pandas (or pip install 'cvtsim[pandas]')") from None
    return pandas


def csv_text(columns) -> str:
    """The columns as CSV text: a header row, then one row a value."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([c.heading for c in columns])
    cells = [[c.cell(v) for v in _values(c.values)] for c in columns]
    writer.writerows(zip(*cells))
    return buffer.getvalue()


def _values(values):
    return values.tolist() if isinstance(values, np.ndarray) else values


class Exportable:
    """What every result exports, from one description of its fields.

    A subclass gives :meth:`json_data` (a dict; NaN and numpy scalars are
    made JSON-ready here) and, where it has rows, :meth:`table` (a list of
    :class:`Column`). ``json_rows`` names a key of :meth:`json_data` whose
    list of flat objects :meth:`to_json` writes as given (JSON-ready
    already: it is long), one a line (see :func:`json_text`)."""

    json_rows: str | None = None

    def json_data(self) -> dict:
        raise NotImplementedError

    def table(self) -> list[Column]:
        raise NotImplementedError(f"{type(self).__name__} has no table to export")

    def to_json(self, indent: int | None = 2) -> str:
        """The result as one JSON object (NaN and infinities as null)."""
        rows = self.json_rows
        data = {key: value if key == rows else json_ready(value)
                for key, value in self.json_data().items()}
        return json_text(data, indent, rows=rows)

    def to_csv(self, path=None, *, overwrite: bool = False) -> str | None:
        """The result's table as CSV, header ``name [unit]``. Returns the text
        when ``path`` is None, else writes the file (whole or not at all; an
        existing file only with ``overwrite=True``)."""
        return write_or_return(csv_text(self.table()), path, overwrite)

    def to_pandas(self):
        """The result's table as a :class:`pandas.DataFrame`, the columns
        named as in the CSV without their units (those are in
        ``frame.attrs["units"]``). Needs pandas (optional)."""
        pandas = require_pandas(f"{type(self).__name__}.to_pandas")
        columns = self.table()
        frame = pandas.DataFrame({c.name: _frame_values(c) for c in columns})
        frame.attrs["units"] = {c.name: c.unit for c in columns}
        return frame


def _frame_values(column: Column):
    values = column.values
    return values if isinstance(values, (list, tuple)) else np.asarray(values)
