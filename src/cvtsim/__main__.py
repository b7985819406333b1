"""``python -m cvtsim``: the same as the ``cvtsim`` command."""

from cvtsim.cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
