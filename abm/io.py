"""Files with provenance: atomic writes (a temp file in the target's directory,
then a rename) and Parquet tables carrying what produced them.

A reader never sees a half-written file, and an interrupted write leaves
the previous file (or none) in place. Used by both worlds, the GA, the
exporters and the analysis.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import subprocess
import tempfile
from collections.abc import Iterable, Iterator
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = [
    "PROVENANCE_PACKAGES",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "git_commit",
    "package_versions",
    "provenance",
    "read_metadata",
    "write_parquet",
]

#: Packages whose versions every provenance record names.
PROVENANCE_PACKAGES = ("heteroswarm", "numpy", "numba", "scipy", "pandas", "pyarrow", "deap",
                       "joblib")
#: Key of the JSON metadata in Parquet files written by :func:`write_parquet`.
METADATA_KEY = b"heteroswarm"


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temp path beside ``path``; rename it onto ``path`` on success.

    On an exception the temp file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp makes the file 0600; give it the mode a plain open() would
        tmp_path.chmod(0o666 & ~_umask())
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


# ------------------------------------------------------------ provenance --
def package_versions(packages: Iterable[str] = PROVENANCE_PACKAGES) -> dict[str, str | None]:
    """Installed version of each package (None if it is not installed)."""
    out: dict[str, str | None] = {}
    for pkg in packages:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def git_commit() -> str | None:
    """The checkout's commit (with ``-dirty`` if it has changes), or None outside git."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def provenance(config, seed: int, **extra: Any) -> dict[str, Any]:
    """What produced a result: the config (any world's: it has ``config_hash()``,
    ``to_toml()`` and ``source``), the root seed, versions and the git commit."""
    return {
        "seed": seed,
        "config_hash": config.config_hash(),
        "config_toml": config.to_toml(),
        "source": config.source,
        "python": platform.python_version(),
        "versions": package_versions(),
        "git_commit": git_commit(),
        **extra,
    }


# --------------------------------------------------------------- Parquet --
def write_parquet(df, path: str | Path, meta: dict | None = None) -> None:
    """Write a DataFrame to Parquet atomically, with ``meta`` as JSON metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    if meta is not None:
        md = dict(table.schema.metadata or {})
        md[METADATA_KEY] = json.dumps(meta).encode()
        table = table.replace_schema_metadata(md)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_metadata(path: str | Path) -> dict:
    """The heteroswarm metadata stored in a Parquet file by :func:`write_parquet`."""
    import pyarrow.parquet as pq

    md = pq.read_schema(path).metadata or {}
    return json.loads(md.get(METADATA_KEY, b"{}"))
