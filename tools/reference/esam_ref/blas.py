"""Choosing the BLAS library torch uses (Debian's torch calls whatever libblas.so.3 the loader finds).

The fixture is generated with the netlib reference BLAS (no CPU-specific kernels, so the same bytes on every
x86-64 machine); the benchmark uses OpenBLAS when it is installed. The choice needs LD_LIBRARY_PATH at process
start, so the script re-executes itself once. Call before importing torch.
"""
import os
import sys

_DIRS = {"reference": "/usr/lib/x86_64-linux-gnu/blas", "openblas": "/usr/lib/x86_64-linux-gnu/openblas-pthread"}


def use(kind: str) -> bool:
    """Re-executes the running script with the `kind` BLAS first on the library path; returns False (and
    changes nothing) when that library is not installed."""
    if os.environ.get("ESAM_REF_BLAS") == kind:
        return True
    lib_dir = _DIRS[kind]
    if not os.path.exists(os.path.join(lib_dir, "libblas.so.3")):
        return False
    env = dict(os.environ, ESAM_REF_BLAS=kind,
               LD_LIBRARY_PATH=lib_dir + (":" + os.environ["LD_LIBRARY_PATH"] if os.environ.get("LD_LIBRARY_PATH") else ""))
    sys.stdout.flush()
    os.execve(sys.executable, [sys.executable] + sys.argv, env)
    return True  # not reached


def in_use() -> str:
    """The BLAS/LAPACK shared libraries mapped into this process, resolved through Debian's alternatives."""
    libs = set()
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                path = line.split()[-1] if "/" in line else ""
                name = os.path.basename(path).lower()
                if any(k in name for k in ("blas", "mkl", "blis")):
                    libs.add(os.path.realpath(path))
    except OSError:
        pass
    return ", ".join(sorted(libs)) or "unknown"
