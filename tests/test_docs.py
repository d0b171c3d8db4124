"""The examples in the docstrings and the README's Python block run as written."""

import doctest
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODULES = ["slungload_codegen", "slungload_codegen.params", "slungload_codegen.kernels",
           "slungload_codegen.validate", "slungload_codegen.trajectories", "slungload_codegen.control",
           "slungload_codegen.simulation", "slungload_codegen.linearize", "slungload_codegen.viewer", "slungload_codegen.control", "slungload_codegen.layout", "slungload_codegen.results", "slungload_codegen.plant", "slungload_codegen.sweeps"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.IGNORE_EXCEPTION_DETAIL, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_readme_python_blocks_run():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["res"].status.ok
