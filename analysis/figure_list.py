"""Which figures a fit has and in which formats they are written (no matplotlib here: the
command checks ``--figure-formats`` before it fits, and ``analysis.figures`` draws the list)."""

from __future__ import annotations

__all__ = ["figure_jobs", "plan_figures", "check_formats", "FORMATS", "DEFAULT_FORMATS"]

#: Every format a fit's figure can be written in, and what ``--figures`` writes unless asked:
#: PNG (SVG doubled the time of drawing).
FORMATS = ("png", "svg")
DEFAULT_FORMATS = ("png",)


def check_formats(formats) -> tuple[str, ...]:
    """``formats`` as a tuple of :data:`FORMATS` (None: :data:`DEFAULT_FORMATS`); else one line."""
    from robowing.kinematics.config import InputError

    formats = DEFAULT_FORMATS if formats is None else tuple(formats)
    if not formats or any(f not in FORMATS for f in formats) or len(set(formats)) != len(formats):
        raise InputError(f"figure formats = {','.join(formats)!r}: must be one or more of {', '.join(FORMATS)}")
    return formats


def figure_jobs(result) -> list[tuple[str, str | None]]:
    """(kind, axis) of every figure of a fit, in the order they are listed and written."""
    from robowing.analysis.fits import ROTATION_AXES, family_runs

    jobs = []
    for axis in ROTATION_AXES:
        if family_runs(result.runs, axis, "frequency", result.refs) or family_runs(result.runs, axis, "omega", result.refs):
            jobs += [("timecourse", axis), ("fit", axis)]
    return jobs + [("fcf", None), ("ablation", None)]


def plan_figures(result, directory, formats) -> tuple:
    """The output directory (created), the figures' jobs in the order their files are listed,
    the order to draw them in (the costliest first: time courses, then fits, so that parallel
    workers finish together) and ``formats`` checked (:func:`check_formats`)."""
    from robowing.experiments.output_files import make_output_dir

    d = make_output_dir(directory, "--figures")
    formats = check_formats(formats)
    jobs = figure_jobs(result)
    order = sorted(range(len(jobs)), key=lambda i: ("timecourse", "fit", "fcf", "ablation").index(jobs[i][0]))
    return d, jobs, order, formats
