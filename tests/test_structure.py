"""The house rules of the pipeline: templates lay out, runtime files compute, the IR owns the layout.

* every hand-written runtime C file compiles on its own with strict flags, and is copied verbatim
  (with a banner naming it) into the generated source;
* no template branches on a kernel's name;
* no hand-written product code indexes gains, P, jets or x with a bare number;
* the layout constants agree across the header, the NumPy module, the manifest and the runtime;
* C, NumPy and Python decide the edges of Z̃ alike.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen import layout
from slungload_codegen.artifacts import generated_dir, numpy_module

ROOT = Path(__file__).resolve().parent.parent
RUNTIME_C = sorted((ROOT / "runtime" / "c").glob("*.c"))
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wshadow", "-Wconversion", "-Wstrict-prototypes"]


@pytest.mark.parametrize("source", RUNTIME_C, ids=lambda p: p.name)
def test_each_runtime_c_file_compiles_on_its_own_with_strict_flags(source, tmp_path):
    cc = shutil.which("cc") or shutil.which("gcc")
    out = subprocess.run([cc, *STRICT, "-I", str(generated_dir()), "-c", str(source), "-o", str(tmp_path / "x.o")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_the_mujoco_engine_steps_compile_with_strict_flags(tmp_path):
    """sim/mujoco_steps.c against the wheel's headers (theirs as system headers: MuJoCo's own are not
    pedantic C99)."""
    import mujoco

    from slungload_codegen.sim.mujoco_c import SOURCE

    include = Path(mujoco.__file__).resolve().parent / "include"
    cc = shutil.which("cc") or shutil.which("gcc")
    out = subprocess.run([cc, *STRICT, "-isystem", str(include), "-c", str(SOURCE), "-o", str(tmp_path / "x.o")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_runtime_files_are_copied_verbatim_with_a_banner():
    parts = {p.name: p.read_text() for p in generated_dir().glob("slungload_*.c")}
    for source in RUNTIME_C:
        rel = source.relative_to(ROOT).as_posix()
        # lanes.c goes before the kernels of every part (its helpers are static); the rest, once, in the runtime
        where = [n for n in parts if n.startswith("slungload_kernels_")] if rel.endswith("lanes.c") else ["slungload_runtime.c"]
        for name in where:
            assert f"Copied verbatim from {rel}" in parts[name], (rel, name)
            assert source.read_text().replace("§", "sec. ") in parts[name], (rel, name)
    h = (generated_dir() / "slungload_kernels.h").read_text()
    assert (ROOT / "runtime/c/slungload_runtime.h").read_text() in h
    for generated, runtime_file in (("slungload_kernels.py", "numpy"), ("slungload_casadi.py", "casadi")):
        py = (generated_dir() / generated).read_text()
        runtime = (ROOT / f"runtime/{runtime_file}/slungload_runtime.py").read_text()
        body = runtime[runtime.index("\n", runtime.index("# --- end of the standalone preamble")) + 1:].lstrip("\n")
        assert f"Copied verbatim from runtime/{runtime_file}/slungload_runtime.py" in py and body in py


def test_no_template_branches_on_a_kernel_name():
    for template in (ROOT / "templates").rglob("*.jinja"):
        text = template.read_text()
        assert not re.search(r"spec\.name\s*(==|!=|in)", text), template
        assert not re.search(r"\bname\s*==\s*['\"]", text), template


# a bare number (or number range) indexing one of the published arrays: gains[14], P[3 + i],
# P[..., 3], jets + 3, x[12], res.x[:, 14], G[0] ...
BARE = re.compile(r"\b(gains|G|P|Pt|Pa|params|jets|x)\s*(\[(\.\.\.,\s*|:,\s*)?\d+\s*(:\s*\d*)?\s*[\],+]|\+\s*\d+\b)")
PRODUCT = sorted(ROOT.glob("slungload_codegen/*.py")) + RUNTIME_C + [ROOT / "runtime/c/slungload_runtime.h",
                                                                     ROOT / "runtime/numpy/slungload_runtime.py",
                                                                     ROOT / "runtime/casadi/slungload_runtime.py",
                                                                     ROOT / "examples/c/paper_scenario.c"]


def test_no_bare_index_into_gains_params_jets_or_x_in_hand_written_code():
    found = []
    for path in PRODUCT:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#")[0] if path.suffix == ".py" else line
            if BARE.search(code) and ">>>" not in line:
                found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "use the layout names (slungload_codegen.layout, SLUNGLOAD_* offsets):\n" + "\n".join(found)


def test_the_bare_index_check_can_fail():
    assert BARE.search("k_r = gains[14];") and BARE.search("x[..., 12]") and BARE.search("jets + 3")
    assert not BARE.search("gains[SLUNGLOAD_GAINS_K_R]") and not BARE.search("x[..., X.theta]")


def test_layout_constants_agree_across_header_numpy_manifest_and_runtime():
    header = (generated_dir() / "slungload_kernels.h").read_text()
    defines = dict(re.findall(r"#define (SLUNGLOAD_\w+) (\S+)", header))
    module = numpy_module()
    for name, table in slc.kernels.load_kernels("numpy").manifest["layout"].items():
        lay = getattr(layout, name.upper())
        assert lay.size == table["size"] == int(defines[f"SLUNGLOAD_{name.upper()}_SIZE"])
        for block, start, size in table["blocks"]:
            assert int(defines[f"SLUNGLOAD_{name.upper()}_{block.upper()}"]) == start
            assert getattr(module, f"{name.upper()}_{block.upper()}") == start
            assert getattr(lay, block) == (start if size == 1 else slice(start, start + size))
    for code, value in layout.STATUS.items():
        assert int(defines[f"SLUNGLOAD_{code}"]) == value == getattr(module, code)
    for code, value in layout.SIM_OUTCOMES.items():
        assert int(defines[f"SLUNGLOAD_SIM_{code}"]) == value
    for name, value in layout.TOLERANCES.items():
        assert float(defines[f"SLUNGLOAD_{name}"]) == value == getattr(module, name)
    assert slc.PARAM_NAMES == layout.P.names and slc.GAIN_NAMES == layout.GAINS.names


def _edge_states():
    """States just inside and just outside each edge of Z̃ (margins far above rounding)."""
    P = slc.Params().array()
    tol = slc.validate.DEGENERACY_TOL

    def pair(n1, n2):
        z = np.zeros(18)
        z[3:6] = P[3] * n1 / np.linalg.norm(n1)
        z[6:9] = P[4] * n2 / np.linalg.norm(n2)
        return z

    def spread(theta, tilt=0.2, yaw=0.3):  # cables at angle theta, their bisector tilted
        c = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
        d = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        d -= c * (c @ d)
        d /= np.linalg.norm(d)
        return pair(np.cos(theta / 2) * c + np.sin(theta / 2) * d, np.cos(theta / 2) * c - np.sin(theta / 2) * d)

    out = []
    for factor in (0.5, 2.0):
        out.append(spread(factor * tol))  # theta about the degeneracy tolerance
    for margin in (-1e-6, 1e-6):
        out.append(spread(np.pi / 4 + margin))  # theta about pi/4
        out.append(spread(0.3, tilt=np.pi / 2 - 0.15 + margin))  # a cable about horizontal
    out.append(spread(0.3))  # well inside
    return P, out


def test_c_numpy_and_python_decide_the_edges_of_the_domain_alike():
    P, states = _edge_states()
    lib = slc.load_kernels("c").lib
    module = numpy_module()
    decisions = []
    for z in states:
        c = lib.slungload_check_domain(np.ascontiguousarray(z).ctypes.data, P.ctypes.data) == 0
        c_state = slc.load_kernels("c").state_ok(z, P)
        numpy = bool(module.domain_ok(z))
        python = slc.validate.state_violation(z, P) is None
        assert c == c_state == numpy == python, (z, c, c_state, numpy, python)
        decisions.append(c)
    assert any(decisions) and not all(decisions)  # the states do straddle the edges
