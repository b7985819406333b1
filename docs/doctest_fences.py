"""A griffe extension for the API reference: every doctest block in a
docstring (``>>>`` lines, their ``...`` continuations and their output, up
to the next blank line) is shown as a fenced Python console block, as the
docstrings are written for ``--doctest-modules`` rather than for Markdown."""

from __future__ import annotations

import griffe


def fence_doctests(text: str) -> str:
    r"""``text`` with each doctest block inside a ```` ```pycon ```` fence.

    >>> fence_doctests("Four:\n>>> 2 * 2\n4\n\nDone.").splitlines()
    ['Four:', '```pycon', '>>> 2 * 2', '4', '```', '', 'Done.']
    """
    out: list[str] = []
    inside = False
    for line in text.splitlines():
        stripped = line.lstrip()
        if not inside and stripped.startswith(">>>"):
            indent = line[:len(line) - len(stripped)]
            out.append(f"{indent}```pycon")
            inside = True
        elif inside and not stripped:
            out.append(f"{indent}```")
            inside = False
        out.append(line)
    if inside:
        out.append(f"{indent}```")
    return "\n".join(out)


class DoctestFences(griffe.Extension):
    """Fence the doctests of every docstring once the object tree is built."""

    def on_object(self, *, obj, **kwargs) -> None:  # noqa: D102
        if obj.docstring is not None:
            obj.docstring.value = fence_doctests(obj.docstring.value)
