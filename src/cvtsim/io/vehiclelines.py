"""Where an input stands among a vehicle file's lines, for the writers that
rewrite a file in place and keep its comments (the calibrated vehicle of
``cvtsim fit``, the app's saved car): a section's header, and in a section
the line of a key and the section's last line; and one key set among them."""

from __future__ import annotations

import re

#: A section's header, ``[cvt.parts]`` (group 1 its name), with a comment or not.
SECTION = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\- ]+?)\s*\]\s*(#.*)?$")

#: A key's line on one line: what leads to its value, the value (a string,
#: a list, a number or a word) and a comment or none.
KEY_LINE = (r'^(?P<lead>\s*{key}\s*=\s*)(?P<value>"[^"]*"|\'[^\']*\'|\[[^\]]*\]|[^#\s]+)'
            r'\s*(?P<note>#.*)?$')


def locate(lines: list[str], section: str, key: str) -> tuple[int | None, int | None]:
    """``(found, last)``: the index of the line that sets ``key`` in
    ``section`` (None if none does) and of the section's last line that is
    not blank, its header if it has none (None if there is no such section).

    >>> locate(["[chassis]", "mass = 1", "", "[aero]"], "chassis", "mass")
    (1, 1)
    >>> locate(["[chassis]", "mass = 1"], "road", "grade")
    (None, None)
    """
    current, found, last = None, None, None
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
    for k, line in enumerate(lines):
        head = SECTION.match(line)
        if head:
            current = head.group(1).strip()
            if current == section:
                last = k
        elif current == section:
            if line.strip():
                last = k
            if pattern.match(line):
                found = k
    return found, last


def set_key(lines: list[str], section: str, key: str, value: str, comment: str) -> str | None:
    """Set ``key = value  comment`` in ``section`` of ``lines`` (in place):
    its own line rewritten (the old value kept in the comment, ``(was
    ...)``), else a line after the section's last, else a new section at
    the end. Returns None, or the key's line where it cannot be rewritten
    in place (a value over several lines), left as it was.

    >>> lines = ["[chassis]", "mass = 1  # kg"]
    >>> set_key(lines, "chassis", "mass", "2", "# fitted"), lines[1]
    (None, 'mass = 2  # fitted (was 1)')
    >>> set_key(lines, "road", "grade", "0.1", "# set"), lines[-2:]
    (None, ['[road]', 'grade = 0.1  # set'])
    """
    found, last = locate(lines, section, key)
    if found is not None:
        m = re.match(KEY_LINE.format(key=re.escape(key)), lines[found])
        if m is None:
            return lines[found]
        lines[found] = f"{m.group('lead')}{value}  {comment} (was {m.group('value')})"
    elif last is not None:
        lines.insert(last + 1, f"{key} = {value}  {comment}")
    else:
        lines += ["", f"[{section}]", f"{key} = {value}  {comment}"]
    return None
