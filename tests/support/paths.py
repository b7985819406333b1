"""Where the repository's files are, for the tests that read the README, the
examples or the scripts."""

from pathlib import Path

#: The repository's root folder: README.md, examples/, scripts/, src/.
ROOT = Path(__file__).resolve().parents[2]
