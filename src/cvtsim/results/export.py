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


def json_text(data: dict, indent: int | None = 2, rows: str | None = None) -> str:
    """``data`` (JSON-ready) as one JSON object. With ``indent`` and ``rows``,
    the list ``data[rows]`` is written one item a line, each item compactly
    (one encoder call for the whole list: a long list is fast to write). The
    items must be flat objects of numbers, flags, null and fixed words, so
    that ``}, {`` only ever separates two of them."""
    if indent is None or rows is None or not data:
        return json.dumps(data, indent=indent)
    pad = " " * indent
    lines = []
    for key, value in data.items():
        if key == rows:
            items = json.dumps(value)[1:-1].replace("}, {", "},\n" + pad * 2 + "{")
            text = f"[\n{pad * 2}{items}\n{pad}]" if value else "[]"
        else:
            text = json.dumps(value, indent=indent).replace("\n", "\n" + pad)
        lines.append(f"{pad}{json.dumps(key)}: {text}")
    return "{\n" + ",\n".join(lines) + "\n}"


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
        return json_text(data, indent, rows)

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
