"""Writing a matplotlib figure as PNG and SVG, atomically and reproducibly (one place for it)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg

from robowing.experiments.output_files import atomic_output

__all__ = ["FORMATS", "save_figure"]

#: Every format a figure can be written in (``robowing fit --figures`` writes PNG unless
#: ``--figure-formats`` asks for more).
FORMATS = ("png", "svg")


def save_figure(fig, directory: Path, stem: str, *, dpi: int = 150, tight: bool = False, formats=FORMATS) -> list[Path]:
    """Write ``fig`` as ``<directory>/<stem>.<ext>`` for each of ``formats`` (default PNG and
    SVG); returns the paths.

    Each file goes to a temporary name first and is renamed into place
    (``experiments.output_files.atomic_output``, with the permissions the user's umask gives),
    so a crash or a full disk never leaves half a figure; the date/software metadata is left out so reruns give the same files.
    """
    FigureCanvasAgg(fig)
    out = []
    for ext in formats:
        final = Path(directory) / f"{stem}.{ext}"
        meta = {"Date": None} if ext == "svg" else {"Software": None}
        # zlib level 3, not PIL's 6: the same pixels in half the encoding time (~40 of ~80 ms a
        # fit figure), the files within a few per cent (the fits' 1 % smaller, the time
        # courses' 2–4 % and the ablation's 16 % larger).
        extra = {"pil_kwargs": {"compress_level": 3}} if ext == "png" else {}
        with atomic_output(final, "--figures") as tmp:  # a full disk: one line, no half figure
            fig.savefig(tmp, format=ext, dpi=dpi, metadata=meta, bbox_inches="tight" if tight else None, **extra)
        out.append(final)
    return out
