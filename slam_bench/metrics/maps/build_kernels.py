"""Compile the map metrics' kernels ahead of time (numba.pycc) into this package, so that a
process evaluating a map never imports numba (kernels.py says why and when it is used).

    python -m slam_bench.metrics.maps.build_kernels [--if-stale]

scripts/setup-env.sh runs it with --if-stale (nothing to do when the installed module was built
from the current sources). It needs a C compiler; where the build fails, the map metrics run
on numba's JIT as before, so the failure is reported and setup goes on. numba marks pycc as
pending deprecation: should a numba release drop it, the same holds.
"""

from __future__ import annotations

import argparse
import importlib.machinery
import sys
import tempfile
from pathlib import Path

from slam_bench.metrics.maps.kernels import AOT_MODULE, aot_current, source_digest

__all__ = ["build", "main"]

PACKAGE_DIR = Path(__file__).resolve().parent
MODULE_NAME = AOT_MODULE.rpartition(".")[2]


def built_files() -> list[Path]:
    """The AOT module's files in the package (any ABI suffix)."""
    return [
        p
        for suffix in importlib.machinery.EXTENSION_SUFFIXES
        for p in PACKAGE_DIR.glob(MODULE_NAME + suffix)
    ]


def build() -> Path:
    """Compile map_kernels' SIGNATURES, plus source_digest() -> the current digest, into
    PACKAGE_DIR; returns the module's path."""
    import warnings

    from numba import njit
    from numba.core.errors import NumbaPendingDeprecationWarning

    from slam_bench.metrics.maps import map_kernels

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        import numba.pycc.compiler as pycc_compiler
        from numba.pycc import CC

        base_flags = pycc_compiler.Flags

        def flags_releasing_the_gil() -> object:
            """pycc's compile flags with release_gil, which CC.export cannot set: the map
            metrics run corners and enclosed areas in two threads, as the JIT's nogil allows."""
            flags = base_flags()
            setattr(flags, "release_gil", True)  # noqa: B010 (an Option, not a typed field)
            return flags

        digest = source_digest()

        @njit
        def digest_of_sources() -> int:
            return digest

        cc = CC(MODULE_NAME)
        with tempfile.TemporaryDirectory(prefix="slam_bench-kernels-") as tmp:
            cc.output_dir = tmp  # then moved into place: never a half-written module
            cc.verbose = False
            cc.target_cpu = "host"  # as the JIT compiles; the digest holds the CPU's features
            for name, signature in map_kernels.SIGNATURES.items():
                cc.export(name, signature)(getattr(map_kernels, name).py_func)
            cc.export("source_digest", "i8()")(digest_of_sources.py_func)
            setattr(pycc_compiler, "Flags", flags_releasing_the_gil)  # noqa: B010
            try:
                cc.compile()
            finally:
                setattr(pycc_compiler, "Flags", base_flags)  # noqa: B010
            (out,) = Path(tmp).glob(MODULE_NAME + "*")
            for old in built_files():
                old.unlink()
            target = PACKAGE_DIR / out.name
            out.replace(target)
    return target


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="build_kernels", description=__doc__.splitlines()[0])
    p.add_argument(
        "--if-stale", action="store_true", help="do nothing when the installed module is current"
    )
    args = p.parse_args(argv)
    if args.if_stale and aot_current():
        return 0
    try:
        target = build()
    except Exception as exc:  # a missing compiler, a numba without pycc: JIT remains
        print(
            f"build_kernels: the map kernels were not compiled ahead of time ({exc}); "
            "the map metrics use numba's JIT",
            file=sys.stderr,
        )
        return 1
    print(f"build_kernels: {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
