"""The generated C as a product of its own: C99 + libm, strict warnings, sanitizers, C++ (issue: C API)."""

import ctypes
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.layout import STATUS

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "generated"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
CC = shutil.which("cc") or shutil.which("gcc")
C_SOURCES = [GEN / n for n in json.loads((GEN / "manifest.json").read_text())["c_sources"]]  # runtime + kernels' parts
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")  # the C backend tests need one anyway


def build(tmp_path, sources, flags, name):
    exe = tmp_path / name
    cmd = [CC, *flags, f"-I{GEN}", "-o", str(exe), *map(str, sources), *map(str, C_SOURCES), "-lm"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return exe


def parse(stdout):
    return dict(line.split(maxsplit=1) for line in stdout.splitlines())


def test_generated_c_needs_only_c99_and_libm():
    from derive.emit import C_PARTS

    assert {p.name for p in C_SOURCES} == {"slungload_runtime.c", *(f"slungload_kernels_{i + 1}.c" for i in range(C_PARTS))}
    assert sorted(p.name for p in GEN.glob("*.c")) == sorted(p.name for p in C_SOURCES)  # the manifest names them all
    src = "".join(p.read_text() for p in C_SOURCES)
    includes = set(re.findall(r"#include\s+(\S+)", src))
    assert includes == {'"slungload_kernels.h"', "<math.h>", "<stddef.h>"}  # stddef: NULL only
    assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", src)
    # no state at file scope: every file-scope declaration is a function
    assert not re.search(r"^(static\s+)?(const\s+)?(double|int|long)\s+\w+\s*(=|;|\[)", src, re.M)
    header = (GEN / "slungload_kernels.h").read_text()
    assert 'extern "C"' in header and "#include" not in header


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_example_matches_the_python_api(tmp_path, method):
    exe = build(tmp_path, [ROOT / "examples" / "c" / "paper_scenario.c"], STRICT, "paper_scenario")
    out = parse(subprocess.run([str(exe), method], capture_output=True, text=True, check=True).stdout)
    ctrl = slc.PaperController(slc.Params())
    res = slc.simulate(ctrl, slc.paper_initial_state(), t_final=10.0, dt=0.01, method=method)
    err = np.linalg.norm(res.z[-1, :3] - ctrl.trajectory.position(res.t[-1]))
    assert out["status"] == "completed" and int(out["samples"]) == len(res.t)
    assert abs(float(out["final_position_error"]) - err) <= 1e-9 * err
    for i in range(2):
        assert abs(float(out[f"min_tension_{i + 1}"]) - res.tensions[:, i].min()) <= 1e-9


def test_the_header_carries_the_runtime_defaults(tmp_path):
    """SLUNGLOAD_DEFAULT_PARAMS and SLUNGLOAD_DEFAULT_GAINS, read by a C compiler, are Params() and
    Gains() bit for bit (the emitter reads them from slungload_codegen/params.py)."""
    src = tmp_path / "defaults.c"
    src.write_text('#include <stdio.h>\n#include "slungload_kernels.h"\nint main(void) {\n'
                   "  const double P[SLUNGLOAD_P_SIZE] = SLUNGLOAD_DEFAULT_PARAMS;\n"
                   "  const double G[SLUNGLOAD_GAINS_SIZE] = SLUNGLOAD_DEFAULT_GAINS;\n  int i;\n"
                   '  for (i = 0; i < SLUNGLOAD_P_SIZE; ++i) printf("%.17g ", P[i]);\n  printf("\\n");\n'
                   '  for (i = 0; i < SLUNGLOAD_GAINS_SIZE; ++i) printf("%.17g ", G[i]);\n  return 0;\n}\n')
    exe = tmp_path / "defaults"
    out = subprocess.run([CC, *STRICT, f"-I{GEN}", "-o", str(exe), str(src)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    P_line, G_line = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    assert np.array_equal(np.array(P_line.split(), float), slc.Params().array())
    assert np.array_equal(np.array(G_line.split(), float), slc.Gains().array())


def test_the_controller_alone_links_only_what_u_cl_reaches(tmp_path):
    """make example-controller: examples/c/controller.c with --gc-sections keeps exactly u_cl's link
    closure (the manifest's `uses` of closed_loop_input, its domain check and the finiteness
    helper), and its u_cl at the header's defaults is the Python API's, bit for bit; a state with a
    cable pointing down is refused with NaN."""
    nm = shutil.which("nm")
    exe = tmp_path / "controller"
    cmd = [CC, *STRICT, "-ffunction-sections", "-fdata-sections", f"-I{GEN}", "-o", str(exe),
           str(ROOT / "examples" / "c" / "controller.c"), *map(str, C_SOURCES), "-Wl,--gc-sections", "-lm"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    kc = slc.load_kernels("c")
    manifest = {k["name"]: k for k in kc.manifest["kernels"]}
    if nm:
        symbols = subprocess.run([nm, str(exe)], capture_output=True, text=True, check=True).stdout
        kept = {line.split()[-1] for line in symbols.splitlines() if " T slungload_" in line}
        closure = {"slungload_closed_loop_input", "slungload_check_domain", "slungload_all_finite"}
        closure |= {f"slungload_{u}" for u in manifest["closed_loop_input"]["uses"]}
        assert kept == closure
    ctrl = slc.PaperController(slc.Params())
    P, G = slc.Params().array(), slc.Gains().array()
    rng = np.random.default_rng(3)
    x0 = kc.state_transform(slc.paper_initial_state(), P)
    rows, expected = [], []
    for _ in range(8):
        x = x0.copy()
        x[0:3] += rng.normal(0, 0.3, 3)
        x[3:6] += rng.normal(0, 0.3, 3)
        x[12] += rng.uniform(-0.2, 0.2)
        x[14] += rng.uniform(-0.5, 0.5)
        z = kc.state_transform_inverse(x, P)
        jets = ctrl.jets(rng.uniform(0, 10))
        rows.append(np.concatenate([z, jets]))
        expected.append(kc.closed_loop_input(z, jets, P, G))
    down = rows[0].copy()
    down[5] = down[2] - 0.5 * 0.999  # cable 1 (length 0.5) points down from the load: outside Z~
    down[3:5] = down[0:2] + [0.5 * np.sqrt(1 - 0.999**2), 0.0]
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in rows + [down]) + "\n"
    lines = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True).stdout.splitlines()
    assert len(lines) == len(rows) + 1
    for line, u in zip(lines, expected):
        status, *values = line.split()
        assert status == "0" and np.array_equal(np.array(values, float), u)
    status, *values = lines[-1].split()
    assert int(status) == STATUS["OUTSIDE_DOMAIN"]
    # input it cannot read is an error, not a clean end (issue 33: it exited 0): a word, a line cut short
    for bad, where in (("abc\n", "z[0]"), (text.split("\n")[0].rsplit(" ", 3)[0] + "\n", "jets[12]")):
        done = subprocess.run([str(exe)], input=bad, capture_output=True, text=True)
        assert done.returncode == 2 and f"could not read {where}" in done.stderr, (done.returncode, done.stderr)
    assert subprocess.run([str(exe)], input="", capture_output=True).returncode == 0  # no input: nothing to do
    assert np.isnan(np.array(values, float)).all()


def test_header_compiles_as_cpp(tmp_path):
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.skip("no C++ compiler")
    src = tmp_path / "use.cpp"
    src.write_text('#include "slungload_kernels.h"\nint main() { double z[18] = {0}, P[8] = {0};\n'
                   "  return slungload_check_state(z, P) == SLUNGLOAD_OK; }\n")
    out = subprocess.run([cxx, "-std=c++11", "-Wall", "-Werror", f"-I{GEN}", "-fsyntax-only", str(src)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


FUZZ = r"""
#include <math.h>
#include <stdio.h>
#include <float.h>
#include "slungload_kernels.h"

static unsigned long long state = 88172645463325252ULL;
static double next(void) {
    static const double special[] = {0.0, -0.0, 1.0, -1.0, 1e-310, -1e-310, 1e300, -1e300, DBL_MAX, -DBL_MAX,
                                     DBL_MIN, 0.5, 3.0};
    unsigned long long r;
    state ^= state << 13; state ^= state >> 7; state ^= state << 17;
    r = state % 20;
    if (r == 0) return NAN;
    if (r == 1) return INFINITY;
    if (r == 2) return -INFINITY;
    if (r < 9) return special[(state >> 8) % 13];
    return ((double)(state >> 11) / 9007199254740992.0 - 0.5) * 4.0;
}
static void fill(double *a, int n) { int i; for (i = 0; i < n; ++i) a[i] = next(); }

int main(void) {
    double in[12][64], out[12][256]; /* up to 12 arrays in and out: the rejecting rates take 9 */
    long k, n_valid;
    double z[18 * 6], u[6 * 6], T[2 * 6], jets[15 * 11];
    for (k = 0; k < ITERATIONS; ++k) {
        int j;
        for (j = 0; j < 8; ++j) fill(in[j], 64);
CALLS
        fill(jets, 15 * 11);
        slungload_check_state(in[0], in[1]);
        slungload_project(in[0], in[1], out[0]);
        slungload_simulate(5, 0.01, (int)(k % 2), in[0], jets, 15, in[1], in[2], z, u, T, &n_valid, NULL);
        if (n_valid < 0 || n_valid > 6) return 1;
    }
    printf("fuzz ok\n");
    return 0;
}
"""


def fuzz_source(iterations):
    manifest = json.loads((GEN / "manifest.json").read_text())
    calls = []
    for k in manifest["kernels"]:
        n_in = len(k["inputs"])
        args = [f"in[{i}]" for i in range(n_in)] + [f"out[{i}]" for i in range(len(k["outputs"]))]
        calls.append(f"        slungload_{k['name']}({', '.join(args)});")
        strides = ", ".join(f"in[{i}], {k['inputs'][i]['size'] if i == 0 else 0}" for i in range(n_in))
        if max(a["size"] for a in k["inputs"][:1]) * 2 <= 64 and all(
            np.prod(o["shape"], dtype=int) * 2 <= 256 for o in k["outputs"]
        ):
            outs = ", ".join(f"out[{i}]" for i in range(len(k["outputs"])))
            calls.append(f"        slungload_{k['name']}_batch(2, {strides}, {outs});")
    return FUZZ.replace("CALLS", "\n".join(calls)).replace("ITERATIONS", str(iterations))


@pytest.mark.slow  # builds and runs under ASan/UBSan (~10 s); make test-all (and CI) run it
def test_sanitizers_on_the_paper_scenario_and_fuzzed_inputs(tmp_path):
    flags = ["-std=c99", "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
             "-fno-omit-frame-pointer"]
    probe = subprocess.run([CC, *flags, "-x", "c", "-", "-o", str(tmp_path / "probe")], input="int main(void){return 0;}",
                           capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"this compiler cannot build with sanitizers: {probe.stderr[:200]}")
    exe = build(tmp_path, [ROOT / "examples" / "c" / "paper_scenario.c"], flags, "paper_asan")
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0 and "runtime error" not in run.stderr, run.stderr
    (tmp_path / "fuzz.c").write_text(fuzz_source(3000))
    exe = build(tmp_path, [tmp_path / "fuzz.c"], flags, "fuzz_asan")
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0 and "fuzz ok" in run.stdout and "runtime error" not in run.stderr, run.stderr[-2000:]


def test_the_ctypes_structs_have_the_c_compilers_layout(tmp_path):
    """The ctypes mirrors are built from the header (kernels/capi.py); the C compiler says where each
    field really is.  A field added, dropped, reordered or resized on either side fails here."""
    from slungload_codegen.kernels import clib

    lines = []
    for name, struct in clib.STRUCTS.items():
        lines.append(f'printf("{name} sizeof %zu\\n", sizeof({name}));')
        for field, _ in struct._fields_:
            lines.append(f'printf("{name}.{field} %zu %zu\\n", offsetof({name}, {field}), '
                         f'sizeof((({name} *)0)->{field}));')
    src = tmp_path / "layout.c"
    src.write_text('#include <stddef.h>\n#include <stdio.h>\n#include "slungload_kernels.h"\n'
                   "int main(void) {\n" + "\n".join(lines) + "\nreturn 0;\n}\n")
    exe = tmp_path / "layout"
    out = subprocess.run([CC, "-std=c99", f"-I{GEN}", "-o", str(exe), str(src)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    got = parse(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)
    assert set(clib.STRUCTS) == {"slungload_stop", "slungload_plant", "slungload_cables", "slungload_cable_event"}
    for name, struct in clib.STRUCTS.items():
        assert int(got[name].split()[1]) == ctypes.sizeof(struct), name
        for field, ctype in struct._fields_:
            offset, size = map(int, got[f"{name}.{field}"].split())
            assert (getattr(struct, field).offset, ctypes.sizeof(ctype)) == (offset, size), f"{name}.{field}"


def test_every_runtime_function_called_through_ctypes_is_declared_by_the_header():
    """clib calls the hand-written C only by the names the header declares, with its signatures."""
    from slungload_codegen.kernels import capi, clib

    declared = capi.prototypes(clib._HEADER, clib.STRUCTS)
    source = Path(clib.__file__).read_text()
    called = set(re.findall(r"lib\.(slungload_\w+)", source))
    assert called and called <= set(declared), called - set(declared)
    lib = slc.load_kernels("c").lib
    for name, (restype, argtypes) in declared.items():
        fn = getattr(lib, name)
        assert fn.restype == restype and list(fn.argtypes or []) == argtypes, name
    assert len(declared["slungload_simulate_plant"][1]) == 15 and declared["slungload_project"][0] is None


def test_the_header_reader_refuses_a_type_it_does_not_know():
    from slungload_codegen.kernels import capi

    with pytest.raises(ValueError, match="does not know: 'float'"):
        capi.structs("typedef struct {\n    float x;\n} s;\n")
