"""The examples in the docstrings and the Python blocks of the README and docs/ run as written."""

import doctest
import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import slungload_codegen

ROOT = Path(__file__).resolve().parent.parent
# every module of the package (the generated folder and the optional MuJoCo engine's examples, marked
# +SKIP where they need the engine, included)
MODULES = sorted(m.name for m in pkgutil.walk_packages(slungload_codegen.__path__, "slungload_codegen.")
                 if not m.name.startswith("slungload_codegen.generated"))
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_every_module_is_doctested():
    assert "slungload_codegen.sim.loop" in MODULES and "slungload_codegen.kernels.loader" in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.IGNORE_EXCEPTION_DETAIL, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_python_blocks_of_the_pages_run(page):
    """Each page's ```python blocks run in order, in one namespace per page."""
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), re.S)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(page.relative_to(ROOT)), "exec"), namespace)  # noqa: S102


def test_the_readme_has_a_python_tour_that_runs():
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert blocks
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["res"].status.ok
