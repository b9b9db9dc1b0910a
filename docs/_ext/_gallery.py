"""Helpers shared by the gallery examples (not itself an example)."""

from __future__ import annotations

import os
from pathlib import Path

REDUCED = bool(os.environ.get("CI"))
"""True when the build runs in CI: the examples run at reduced size."""


def out_dir(name: str) -> Path:
    """The directory an example writes its figures to (the gallery shows every PNG there)."""
    path = Path(os.environ.get("NLQR_GALLERY_OUT", "gallery-out")) / name
    path.mkdir(parents=True, exist_ok=True)
    return path
