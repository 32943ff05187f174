"""Reports of an execution: summary table and JSON, plots like the paper's figures, animation.

``write_report(mission, plan, trace, out_dir) -> dict`` writes everything ``ltlabs run`` leaves
in its output directory; each plot has its own function so it can be drawn alone.

Names are imported on first use: the summary and the output directory's checks need neither
matplotlib nor the animation module, which ``ltlabs run --no-animation`` never loads.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ltlabs.report.animation import frame_indices, write_animation
    from ltlabs.report.plots import (
        ellipse_xy,
        plot_beta,
        plot_c_tilde,
        plot_tau,
        plot_V,
        plot_workspace,
    )
    from ltlabs.report.summary import format_table, round_summaries, run_status, summary_dict
    from ltlabs.report.writer import OUTPUT_NAMES, prepare_out_dir, read_own_summary, write_report

#: name → the module that defines it.
_NAMES = {
    "OUTPUT_NAMES": "ltlabs.report.writer",
    "ellipse_xy": "ltlabs.report.plots",
    "format_table": "ltlabs.report.summary",
    "frame_indices": "ltlabs.report.animation",
    "plot_V": "ltlabs.report.plots",
    "plot_beta": "ltlabs.report.plots",
    "plot_c_tilde": "ltlabs.report.plots",
    "plot_tau": "ltlabs.report.plots",
    "plot_workspace": "ltlabs.report.plots",
    "prepare_out_dir": "ltlabs.report.writer",
    "read_own_summary": "ltlabs.report.writer",
    "round_summaries": "ltlabs.report.summary",
    "run_status": "ltlabs.report.summary",
    "summary_dict": "ltlabs.report.summary",
    "write_animation": "ltlabs.report.animation",
    "write_report": "ltlabs.report.writer",
}

__all__ = [
    "OUTPUT_NAMES",
    "ellipse_xy",
    "format_table",
    "frame_indices",
    "plot_V",
    "plot_beta",
    "plot_c_tilde",
    "plot_tau",
    "plot_workspace",
    "prepare_out_dir",
    "read_own_summary",
    "round_summaries",
    "run_status",
    "summary_dict",
    "write_animation",
    "write_report",
]


def __getattr__(name: str) -> Any:
    if name not in _NAMES:
        raise AttributeError(f"module 'ltlabs.report' has no attribute {name!r}")
    value = getattr(importlib.import_module(_NAMES[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_NAMES})
