"""Every command and code example in the README and the guide runs, and
prints what the page shows.

Each page's fenced blocks run in order in one fresh folder (with a copy of
``examples/``), so that a block may use a file an earlier block made:

- a ``sh`` block: each ``cvtsim`` command runs in this process through the
  console script that pyproject names; ``python -c CODE`` runs CODE. The
  plain block right after it, if any, is what the commands print: it must
  be the whole output, line for line, except where a line ``...`` stands
  for lines left out. ``pip install`` is not run (the suite runs in the
  installed package), nor are the test suite and the benchmarks (their
  extras, markers and scripts are checked instead);
- a ``python`` block: run as doctests when it starts with ``>>>`` (so the
  shown values are checked), else run as it is;
- a ``toml`` block: a vehicle file or a study file that loads.

A page whose examples take more than a few seconds is in the slow tier.
"""

from __future__ import annotations

import contextlib
import doctest
import importlib
import io
import re
import shlex
import shutil
import tomllib
from pathlib import Path

import pytest

import cvtsim

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
pytestmark = pytest.mark.skipif(not README.is_file() or not DOCS.is_dir(),
                                reason="the README and the guide are beside the tests in a checkout")

#: Pages whose examples take more than a few seconds (reports, fits, tuning
#: studies, hill climbs).
SLOW_PAGES = {"calibration.md", "events.md", "getting-started.md", "python-api.md",
              "tuning.md", "uncertainty.md"}

#: The top-level names of ``import cvtsim`` that the examples are written
#: against.
PUBLIC_NAMES = ("Vehicle", "RunSettings", "ParameterError", "load_vehicle", "reference_vehicle",
                "simulate", "simulate_batch", "optimize", "sweep", "compare", "sled_pull",
                "steepest_grade", "load_study", "tune", "read_log", "compare_log", "fit",
                "write_calibrated_vehicle", "write_report", "__version__")


def pages() -> list[Path]:
    return [README] + sorted(DOCS.glob("*.md")) if DOCS.is_dir() else [README]


def fenced_blocks(text: str) -> list[tuple[str, str, str | None]]:
    """(language, body, shown output) of each fenced block but the plain
    ones; the shown output is the plain block right after an ``sh`` one."""
    found = [(m.group(1), m.group(2), m.start(), m.end())
             for m in re.finditer(r"^```(\w*)\n(.*?)^```[ \t]*$", text, flags=re.M | re.S)]
    blocks = []
    for i, (language, body, _, end) in enumerate(found):
        if not language:
            continue
        shown = None
        if language == "sh" and i + 1 < len(found):
            next_language, next_body, next_start, _ = found[i + 1]
            if not next_language and not text[end:next_start].strip():
                shown = next_body
        blocks.append((language, body, shown))
    return blocks


def shell_commands(body: str) -> list[list[str]]:
    """The commands of an ``sh`` block as word lists: lines joined where a
    quote is open or a line ends in a backslash, comments dropped, and
    ``a && b`` as two commands."""
    commands, pending = [], ""
    for line in body.splitlines():
        pending += line + "\n"
        if line.endswith("\\"):
            continue
        try:
            words = shlex.split(pending.replace("\\\n", " "), comments=True)
        except ValueError:  # a quote still open: the command goes on
            continue
        pending = ""
        while words:
            if "&&" in words:
                cut = words.index("&&")
                commands.append(words[:cut])
                words = words[cut + 1:]
            else:
                commands.append(words)
                words = []
    assert not pending.strip(), f"unfinished command: {pending!r}"
    return commands


def console_script():
    """The function that the ``cvtsim`` command runs, as pyproject names it."""
    module, function = PYPROJECT["project"]["scripts"]["cvtsim"].split(":")
    return getattr(importlib.import_module(module), function)


def matches(shown: str, printed: str) -> bool:
    """Whether ``printed`` is what ``shown`` shows: the same lines (trailing
    spaces aside), where a line ``...`` stands for any lines."""
    def lines(text):
        # How many runs a fit simulates depends on scipy's version (its
        # least_squares takes other steps to the same solution), so the count
        # is not compared; the fitted figures and the RMS error are.
        text = re.sub(r"\d+ simulated runs", "N simulated runs", text)
        return [line.rstrip() for line in text.rstrip("\n").splitlines()]

    segments = [[]]
    for line in lines(shown):
        if line.strip() == "...":
            segments.append([])
        else:
            segments[-1].append(line)
    out = lines(printed)
    if len(segments) == 1:
        return out == segments[0]
    first, middle, last = segments[0], segments[1:-1], segments[-1]
    end = len(out) - len(last)
    if out[:len(first)] != first or out[end:] != last or end < len(first):
        return False
    at = len(first)
    for segment in middle:
        for start in range(at, end - len(segment) + 1):
            if out[start:start + len(segment)] == segment:
                at = start + len(segment)
                break
        else:
            return False
    return True


def run_command(words: list[str], capsys, namespace: dict) -> tuple[str, int]:
    """Run one command of a page; its output and exit status."""
    if words[:2] == ["pip", "install"]:
        for target in words[2:]:
            extras = re.fullmatch(r"\.(?:\[([\w,]+)\])?", target.strip("'\""))
            if target.startswith("-"):
                continue
            assert extras, f"installs what? {words}"
            for extra in filter(None, (extras.group(1) or "").split(",")):
                assert extra in PYPROJECT["project"]["optional-dependencies"], extra
        return "", 0
    if words[:3] == ["python", "-m", "pytest"]:
        markers = [m.split(":")[0] for m in PYPROJECT["tool"]["pytest"]["ini_options"]["markers"]]
        for i, word in enumerate(words):
            if word == "-m" and i > 2:
                assert words[i + 1] in markers, words[i + 1]
        return "", 0
    if words[0] == "python" and words[1].startswith("benchmarks/"):
        assert (ROOT / words[1]).is_file(), words[1]
        return "", 0
    if words[:2] == ["python", "-c"]:
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            exec(compile(words[2], "<python -c>", "exec"), {})
        return buffer.getvalue(), 0
    assert words[0] == "cvtsim", f"no way to run {words}"
    capsys.readouterr()
    code = console_script()(words[1:])
    out, err = capsys.readouterr()
    return (out if code == 0 else err), code


def run_python(body: str, namespace: dict, name: str) -> None:
    if body.lstrip().startswith(">>>"):
        test = doctest.DocTestParser().get_doctest(body, namespace, name, name, 0)
        runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
        report = io.StringIO()
        runner.run(test, out=report.write, clear_globs=False)
        namespace.update(test.globs)  # the DocTest ran on a copy
        assert not runner.failures, report.getvalue()
    else:
        exec(compile(body, name, "exec"), namespace)


def check_toml(body: str, folder: Path, name: str) -> None:
    if body.startswith("--8<--"):  # a file of the package, included whole
        return
    path = folder / "example.toml"
    path.write_text(body, encoding="utf-8")
    if "[inputs]" in body:
        from cvtsim.io.studyfile import load_study  # noqa: PLC0415

        load_study(path)
    else:
        from cvtsim.io.vehiclefile import load_vehicle  # noqa: PLC0415

        load_vehicle(path)


def needs_public_names(text: str) -> bool:
    return bool(re.search(r"\bcvtsim\.(%s)\b" % "|".join(PUBLIC_NAMES), text))


def public_names_missing() -> bool:
    # Until the package's small public face lands, the examples written
    # against it cannot run; once any name beyond the first three is there,
    # all must be.
    return not set(PUBLIC_NAMES[3:-1]) & set(getattr(cvtsim, "__all__", ()))


def page_params():
    for page in pages():
        marks = [pytest.mark.slow] if page.name in SLOW_PAGES and page != README else []
        yield pytest.param(page, id=str(page.relative_to(ROOT)), marks=marks)


@pytest.mark.parametrize("page", list(page_params()))
def test_every_example_of_the_page_runs_and_prints_what_it_shows(page, tmp_path, capsys,
                                                                  monkeypatch):
    text = page.read_text(encoding="utf-8")
    if needs_public_names(text) and public_names_missing():
        pytest.skip("the examples use the top-level names of `import cvtsim`")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for i, (language, body, shown) in enumerate(fenced_blocks(text)):
        where = f"{page.name}, block {i + 1}"
        if language == "sh":
            printed = ""
            for words in shell_commands(body):
                out, code = run_command(words, capsys, namespace)
                assert code == 0 or (shown or "").startswith("cvtsim: error:"), (where, words, out)
                printed += out
            if shown is not None:
                assert matches(shown, printed), f"{where}: shows\n{shown}\nprints\n{printed}"
        elif language == "python":
            run_python(body, namespace, where)
        elif language == "toml":
            check_toml(body, tmp_path, where)


def test_the_quick_start_shows_the_papers_figures():
    text = README.read_text(encoding="utf-8")
    shown = text.split("```sh\npip install . && cvtsim optimize\n```\n\n```\n", 1)[1]
    shown = shown.split("```", 1)[0]
    for figure in ("7.2300", "8.0314", "5.0633", "1.37 %", "5.1334"):
        assert figure in shown
    assert "```sh\npip install -e '.[test]' && python -m pytest -q\n```" in text


def test_the_readme_keeps_to_its_width_and_links_to_every_guide_page():
    text = README.read_text(encoding="utf-8")
    outside_code = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    assert all(len(line) <= 100 for line in outside_code.splitlines())
    assert len(text.splitlines()) <= 250
    for page in sorted(DOCS.glob("*.md")):
        if page.name not in ("index.md", "benchmarks.md"):
            assert f"(docs/{page.name}" in text, page.name
    assert "(benchmarks/README.md)" in text


def test_every_function_the_equation_table_names_exists():
    text = (DOCS / "model.md").read_text(encoding="utf-8")
    table = text.split("## Each equation and the one function that holds it", 1)[1]
    table = table.split("\n## ", 1)[0]
    names = re.findall(r"`(cvtsim(?:\.\w+)+)`", table)
    assert len(names) > 20
    for name in names:
        module, function = name.rsplit(".", 1)
        assert callable(getattr(importlib.import_module(module), function)), name


def test_every_link_between_pages_has_its_page():
    for page in pages():
        for target in re.findall(r"\]\(([^)#]+\.md)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            assert (page.parent / target).is_file(), (page.name, target)


def test_the_fence_extension_fences_doctests():
    # The API reference's griffe extension, by its own doctest.
    import importlib.util  # noqa: PLC0415

    spec = importlib.util.spec_from_file_location("doctest_fences", DOCS / "doctest_fences.py")
    try:
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except ImportError:
        pytest.skip("griffe is in the docs extra")
    failures, _ = doctest.testmod(module)
    assert failures == 0


@pytest.mark.slow
def test_the_tables_of_the_traction_checks_are_the_models():
    import sys  # noqa: PLC0415

    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import measured_inertias  # noqa: PLC0415
        import traction_checks  # noqa: PLC0415
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    text = (DOCS / "model.md").read_text(encoding="utf-8")
    section = text[text.index("## Traction off level ground"):]
    section = section.split("\n## ", 1)[0]
    shown = [line for line in section.splitlines() if line.startswith("| ")]
    assert shown == traction_checks.table().splitlines()
    # And the table says something: the force check's ratio is below the
    # paper's on the hill (the figures are the model's, not typed in).
    values = traction_checks.figures()
    assert values["15 deg", "force", "paper"][0] < values["15 deg", "paper", "paper"][0]
    assert re.search(r"cannot start", section)

    text = (DOCS / "vehicles.md").read_text(encoding="utf-8")
    start = text.index("| traction_check | inertia_model | traction-limited ratio")
    assert text[start:].split("\n\n")[0].splitlines() == measured_inertias.table().splitlines()


@pytest.mark.slow
def test_the_calibration_pages_figures_of_the_report_are_the_calibrated_cars(tmp_path, capsys,
                                                                            monkeypatch):
    text = (DOCS / "calibration.md").read_text(encoding="utf-8")
    said = re.search(r"the log's 45.72 m take (\S+) s and the model's\s+(\S+) s, at an RMS "
                     r"speed error of (\S+) m/s", text)
    assert said, "the page's sentence on the report's figures"
    monkeypatch.chdir(tmp_path)
    blocks = fenced_blocks(text)
    make_log = shell_commands(blocks[0][1])[0]
    run_command(make_log, capsys, {})
    fit = [words for _, body, _ in blocks[1:] for words in shell_commands(body)
           if words[1] == "fit" and "--out" in words]
    assert len(fit) == 1
    assert run_command(fit[0], capsys, {})[1] == 0
    out, code = run_command(["cvtsim", "compare-log", "my_car_calibrated.toml", "run.csv"],
                            capsys, {})
    assert code == 0
    log_time, model_time, rms = said.groups()
    assert re.search(rf"time to 45.72 m \[s\]\s+{re.escape(log_time)}\s+{re.escape(model_time)}",
                     out)
    assert f"RMS speed error         {rms} m/s" in out
