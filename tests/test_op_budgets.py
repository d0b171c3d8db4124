"""Operation budgets: a derive change may not make a kernel more than 5% bigger unnoticed."""

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = {k["name"]: k for k in json.loads((ROOT / "generated" / "manifest.json").read_text())["kernels"]}
BUDGETS = json.loads((Path(__file__).parent / "op_budgets.json").read_text())["budgets"]

# CasADi 3.8 SX -> C (cse on) on the same math, as measured when the speed work was specified
PEER_OPS = {"R_affine": 910, "vector_field": 100}


def test_every_expression_kernel_has_a_budget():
    expression_kernels = {n for n, k in MANIFEST.items() if not k["composite"]}
    assert expression_kernels == set(BUDGETS), "add or remove budgets in tests/op_budgets.json"


@pytest.mark.parametrize("name", sorted(BUDGETS))
def test_kernel_within_its_budget(name):
    ops, budget = MANIFEST[name]["ops"], BUDGETS[name]
    assert ops <= 1.05 * budget, f"{name}: {ops} ops, budget {budget} (+5%): update tests/op_budgets.json deliberately"


@pytest.mark.parametrize("name", sorted(PEER_OPS))
def test_fewer_operations_than_casadi(name):
    assert MANIFEST[name]["ops"] < PEER_OPS[name]
