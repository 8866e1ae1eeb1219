"""sphinx-gallery hooks: run each example in its short form and show the figures it saves.

The examples save their figures to ``--out`` and close them, so matplotlib's scraper
finds nothing; :func:`png_scraper` picks up the PNG files an example wrote instead.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from sphinx_gallery.scrapers import figure_rst

#: Where the executed examples write their output (inside the build directory).
OUT = Path(__file__).resolve().parents[1] / "_build" / "gallery-out"

#: Command-line arguments for the gallery run: each example's short form.
#: Examples not listed here are shown but not executed (see ``filename_pattern``).
ARGUMENTS = {
    "compare_distances": ["--n", "100", "--repeats", "1", "--out", "{out}/compare_distances.png"],
    "define_model": ["--quick", "--out", "{out}"],
    "lane_keeping": ["--quick", "--out", "{out}"],
    "plan_once": ["--quick", "--out", "{out}"],
    "tutorial": ["--quick", "--out", "{out}"],
    "wall_following": ["--quick", "--out", "{out}"],
}


def _out_dir(src_file: str) -> Path:
    return OUT / Path(src_file).stem


def argv(gallery_conf: dict, script_vars: dict) -> list[str]:
    """``sys.argv[1:]`` for one example: its quick form, output into the build directory."""
    out = _out_dir(script_vars["src_file"])
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    return [a.format(out=out) for a in ARGUMENTS.get(Path(script_vars["src_file"]).stem, [])]


def png_scraper(block, block_vars: dict, gallery_conf: dict) -> str:
    """Move the PNG files the example wrote into the gallery's image slots."""
    out = _out_dir(block_vars["src_file"])
    images = []
    for png, target in zip(sorted(out.rglob("*.png")), block_vars["image_path_iterator"],
                           strict=False):
        shutil.move(png, target)
        images.append(target)
    return figure_rst(images, gallery_conf["src_dir"])
