"""Matplotlib figures of the reports (Agg backend, PNG, written atomically)."""

from vass.figures.alignment import (
    FIGURE_NAMES,
    HEADING_FIGURE,
    plot_errors,
    plot_heading,
    plot_histograms,
    plot_offset_search,
    plot_xy,
    write_alignment_figures,
)

__all__ = ["FIGURE_NAMES", "HEADING_FIGURE", "plot_errors", "plot_heading", "plot_histograms",
           "plot_offset_search", "plot_xy", "write_alignment_figures"]
