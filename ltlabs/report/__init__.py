"""Reports of an execution: summary table and JSON, plots like the paper's figures, animation.

``write_report(mission, plan, trace, out_dir) -> dict`` writes everything ``ltlabs run`` leaves
in its output directory; each plot has its own function so it can be drawn alone.

Names are imported on first use: the summary and the output directory's checks need neither
matplotlib nor the animation module, which ``ltlabs run --no-animation`` never loads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ltlabs._lazy import lazy_attributes

if TYPE_CHECKING:
    from ltlabs.report.animation import frame_indices, write_animation
    from ltlabs.report.automata import product_html
    from ltlabs.report.plots import (
        plot_beta,
        plot_c_tilde,
        plot_tau,
        plot_V,
        plot_workspace,
    )
    from ltlabs.report.scene import ellipse_xy
    from ltlabs.report.summary import format_table, round_summaries, run_status, summary_dict
    from ltlabs.report.viewer import view_html, write_view
    from ltlabs.report.writer import OUTPUT_NAMES, prepare_out_dir, read_own_summary, write_report

#: name → the module that defines it.
_NAMES = {
    "OUTPUT_NAMES": "ltlabs.report.writer",
    "ellipse_xy": "ltlabs.report.scene",
    "format_table": "ltlabs.report.summary",
    "frame_indices": "ltlabs.report.animation",
    "plot_V": "ltlabs.report.plots",
    "plot_beta": "ltlabs.report.plots",
    "plot_c_tilde": "ltlabs.report.plots",
    "plot_tau": "ltlabs.report.plots",
    "plot_workspace": "ltlabs.report.plots",
    "product_html": "ltlabs.report.automata",
    "prepare_out_dir": "ltlabs.report.writer",
    "read_own_summary": "ltlabs.report.writer",
    "round_summaries": "ltlabs.report.summary",
    "run_status": "ltlabs.report.summary",
    "summary_dict": "ltlabs.report.summary",
    "view_html": "ltlabs.report.viewer",
    "write_animation": "ltlabs.report.animation",
    "write_report": "ltlabs.report.writer",
    "write_view": "ltlabs.report.viewer",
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
    "product_html",
    "read_own_summary",
    "round_summaries",
    "run_status",
    "summary_dict",
    "view_html",
    "write_animation",
    "write_report",
    "write_view",
]


__getattr__, __dir__ = lazy_attributes(__name__, _NAMES)
