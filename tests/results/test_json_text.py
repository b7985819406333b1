"""json_text: json's text to the byte, through orjson where that is sure."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvtsim.results.export import json_text


def rows_layout(data, indent, rows):
    """The layout json_text promises, written the slow way: json.dumps, with
    the rows one a line."""
    if indent is None:
        return json.dumps(data)
    pad = " " * indent
    parts = []
    for key, value in data.items():
        if key == rows and value:
            lines = f",\n{pad * 2}".join(json.dumps(row) for row in value)
            text = f"[\n{pad * 2}{lines}\n{pad}]"
        else:
            text = json.dumps(value, indent=indent).replace("\n", "\n" + pad)
        parts.append(f"{pad}{json.dumps(key)}: {text}")
    return "{\n" + ",\n".join(parts) + "\n}" if parts else "{}"


scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70),
    st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e-3, 1e-3),
    st.sampled_from(["completed", "cannot start", "x\\y", 'q"', "é", "\x7f", "[", "{", "},{"]),
    st.text(max_size=5))
flat_rows = st.lists(st.dictionaries(st.sampled_from(["a", "b", "time", 'k"', "é"]), scalars,
                                     max_size=4), max_size=6)


@settings(max_examples=400, deadline=None)
@given(flat_rows, st.sampled_from([None, 2, 4]))
def test_the_text_is_json_s(rows, indent):
    data = {"solver": "exact", "distance": 45.72, "runs": rows, "after": {"x": [1, 2]}}
    assert json_text(data, indent, rows="runs") == rows_layout(data, indent, "runs")
    assert json_text(data, indent) == json.dumps(data, indent=indent)


def test_a_sweep_s_rows(reference):
    from cvtsim.analysis.sweep import sweep

    result = sweep(reference, np.linspace(6.0, 10.0, 201))
    rows = result.rows()
    data = {"solver": "exact", "runs": rows}
    assert json_text(data, 2, rows="runs") == rows_layout(data, 2, "runs")
    assert json.loads(json_text(data, 2, rows="runs")) == json.loads(json.dumps(data))


@pytest.mark.parametrize("value", [1e-5, -3.2e-5, 1e-4, 2e-9, 1e-100, 20.000005, 5e-324,
                                   1e16, 1.5e300, -0.0, math.pi])
def test_floats_as_json_writes_them(value):
    data = {"runs": [{"a": value, "b": 1.0}, {"b": value}]}
    assert json_text(data, None, rows="runs") == json.dumps(data)


@pytest.mark.parametrize("word", [",", ", ", "a:b", "}{", "[", "]"])
@pytest.mark.parametrize("indent", [None, 2])
def test_a_word_holding_a_separator_is_written_as_json_writes_it(word, indent):
    # A fuzz find: {"a": ","} came out as {"a": ", "} when orjson's separators
    # were replaced inside a word.
    data = {"solver": "exact", "runs": [{"a": word}, {"a": 1.0}], "after": {"x": [1, 2]}}
    assert json.loads(json_text(data, indent, rows="runs")) == data
    if indent is None:
        assert json_text(data, indent, rows="runs") == json.dumps(data)
