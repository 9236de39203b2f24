"""Output files: directories checked before any work, JSON written atomically."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from scenarios.spec.errors import InputError


def prepare_out_dir(path: str | Path) -> Path:
    """Create ``path`` if needed and prove it is writable, before any solve starts."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write there ({exc.strerror or exc}); "
                         f"give a writable directory") from None
    return out


def check_writable_file(path: str | Path) -> Path:
    """Prove a file path can be written (its directory exists or can be made)."""
    target = Path(path)
    prepare_out_dir(target.parent if str(target.parent) else Path("."))
    if target.is_dir():
        raise InputError(f"{target}: is a directory; give a file path")
    return target


def write_json(path: str | Path, payload: Any) -> Path:
    """Write JSON atomically (a reader never sees half a file)."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.")
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        json.dump(payload, handle, indent=2, allow_nan=False)
        handle.write("\n")
    os.replace(tmp, target)
    return target
