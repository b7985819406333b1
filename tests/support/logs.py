"""Reading a log from text in a test, and the one-line message a bad log gives."""

from __future__ import annotations

import io

import pytest

from cvtsim.errors import LogError
from cvtsim.io.logs import read_log


def read(text, **kwargs):
    """The log of ``text`` (as a file called ``run.csv`` would be read)."""
    kwargs.setdefault("source", "run.csv")
    return read_log(io.StringIO(text), **kwargs)


def error_of(text, **kwargs) -> str:
    """The one-line message reading ``text`` fails with."""
    with pytest.raises(LogError) as info:
        read(text, **kwargs)
    message = str(info.value)
    assert "\n" not in message and message.startswith("run.csv: ")
    return message
