"""What the benchmark sections share: the start-up measurement of a world's
kernels and the per-seed kernel timing."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile


def startup(module: str) -> dict:
    """Seconds to import ``module`` and run its ``warm_kernels()`` in a new process:
    with an empty numba cache (first call, compiling) and with the cache it left."""
    code = (f"import time; t = time.perf_counter(); from {module} import warm_kernels; "
            "warm_kernels(); print(time.perf_counter() - t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        first = float(subprocess.check_output([sys.executable, "-c", code], env=env, text=True))
        cached = float(subprocess.check_output([sys.executable, "-c", code], env=env, text=True))
    return {"first_call_compile_s": first, "cached_startup_s": cached}


def kernel_seconds(build_world, kernel, cfg, seeds) -> list[float]:
    """Seconds of ``kernel(*world.kernel_args())`` alone for each seed's freshly built
    world (the world is built before the clock starts)."""
    import time

    out = []
    for seed in seeds:
        w = build_world(cfg, seed)
        t = time.perf_counter()
        kernel(*w.kernel_args())
        out.append(time.perf_counter() - t)
    return out
