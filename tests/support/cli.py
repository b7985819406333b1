"""The command line for the tests: a command run in-process with its exit
code and output, a command that must fail with one line, and vehicle-file
variants as the path text a command line takes."""

from cvtsim.cli.main import main
from tests.support.vehiclefiles import variant as vehiclefile_variant
from tests.support.vehiclefiles import with_table as vehiclefile_with_table


def invoke(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def user_error(capsys, *args) -> str:
    """Run a command that must fail with one line on stderr; return that line."""
    code, out, err = invoke(capsys, *args)
    assert code == 2, (out, err)
    assert "Traceback" not in err and "Traceback" not in out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("cvtsim: error: ")
    return lines[0]


def variant(tmp_path, *edits, **options) -> str:
    """:func:`tests.support.vehiclefiles.variant`, as the path text a command line takes."""
    return str(vehiclefile_variant(tmp_path, *edits, **options))


def with_table(tmp_path, table) -> str:
    """:func:`tests.support.vehiclefiles.with_table`, as the path text a command line takes."""
    return str(vehiclefile_with_table(tmp_path, table))
