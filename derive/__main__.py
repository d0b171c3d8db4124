"""``python -m derive [--out DIR]``: rederive every kernel and (re)write generated/.

This is what ``make derive`` runs.  It prints each kernel's operation count
and the wall time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "generated",
                        help="output folder (default: generated/)")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    args = parser.parse_args(argv)

    t0 = time.perf_counter()
    from .emit import render, write  # imported here so --help is instant

    files = render()
    changed = write(args.out, files)
    if not args.quiet:
        import json

        manifest = json.loads(files["manifest.json"])
        width = max(len(k["name"]) for k in manifest["kernels"])
        print(f"{'kernel':<{width}}  ops")
        for k in manifest["kernels"]:
            print(f"{k['name']:<{width}}  {k['ops'] if not k['composite'] else '(composite)'}")
        print(f"wrote {args.out} ({len(changed)} file(s) changed) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
