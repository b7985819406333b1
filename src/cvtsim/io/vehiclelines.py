"""Where an input stands among a vehicle file's lines, for the writers that
rewrite a file in place and keep its comments (the calibrated vehicle of
``cvtsim fit``, the app's saved car): a section's header, and in a section
the line of a key and the section's last line."""

from __future__ import annotations

import re

#: A section's header, ``[cvt.parts]`` (group 1 its name), with a comment or not.
SECTION = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\- ]+?)\s*\]\s*(#.*)?$")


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
