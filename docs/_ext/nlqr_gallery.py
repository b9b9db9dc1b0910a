"""sphinx-gallery image scraper for nlqr's figures (a module, so that Sphinx can pickle it)."""

from __future__ import annotations

import shutil
from pathlib import Path


class WrittenFigures:
    """The PNG files an example wrote under ``root`` since the previous code block.

    nlqr's figures are written to files by :mod:`nlqr.plotting` (never shown through
    pyplot), so the gallery shows the files each block wrote.
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.seen: set[Path] = set()

    def __repr__(self) -> str:  # stable, so that Sphinx's environment cache stays valid
        return "WrittenFigures()"

    def __call__(self, block, block_vars, gallery_conf):  # noqa: ANN001 - sphinx-gallery's API
        from sphinx_gallery.scrapers import figure_rst

        new = sorted(p for p in self.root.rglob("*.png") if p not in self.seen)
        self.seen.update(new)
        targets = []
        for path, target in zip(new, block_vars["image_path_iterator"], strict=False):
            shutil.copyfile(path, target)
            targets.append(target)
        return figure_rst(targets, gallery_conf["src_dir"])
