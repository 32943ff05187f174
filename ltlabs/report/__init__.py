"""Reports of an execution: summary table and JSON, plots like the paper's figures, animation.

``write_report(mission, plan, trace, out_dir) -> dict`` writes everything ``ltlabs run`` leaves
in its output directory; each plot has its own function so it can be drawn alone.
"""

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
