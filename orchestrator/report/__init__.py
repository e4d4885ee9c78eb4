"""What a run leaves behind: the CSV (with a units row), the thesis's five plots, and a summary.

Everything here finds its signals through the run's signal roles (orchestrator.connections.SIGNAL_ROLES:
which output is the depth, the pitch, the speed, each plane angle and order, the controller's pass
duration, overrun flag and T-states), so it works the same for FMUs with other names. What the FMUs do
not provide is reported as "n/a"; a run that never settles says so.

The CSV holds every recorded variable in SI, named 'role.variable'; with thesis units on, each Real whose
unit has a thesis unit (m -> ft, rad -> deg, m/s -> ft/s, rad/s -> deg/s) gets a second column beside it,
named 'role.variable[ft]' and so on, and at the end one column per signal role in thesis units, named by
the role ('depth[ft]', 'bow_plane[deg]', 'cycles[T-states]'): the same columns whatever the FMUs, "n/a"
where they provide no such signal. Files are written to a temporary name and renamed: a failed run leaves
no half-written file.

We say "bow plane" throughout (CONVENTIONS: δb, bow / fairwater planes): the thesis's "fairwater plane".

The modules, by concern: signals (a run's signals through the roles, its commands per sample; plane limit,
sail height), run_csv (the run CSV, csv_cell), plots (the thesis's five plots, a run's overview made from
them, the overview figure of several runs), plot_process (the PNGs drawn beside the run, in two processes),
measures (RMS, reversals, time above a level), summary (Summary, summarize, compare). The names below are the
package's interface.
"""

from orchestrator.report.measures import LIMIT_MARGIN, REVERSAL_HYSTERESIS, reversals, rms, rms_rate, time_above
from orchestrator.report.plot_process import PlotProcess
from orchestrator.report.plots import (THESIS_PLOTS, PlotSpec, overview_figure, thesis_figures, write_comparison,
                                       write_overview, write_plots)
from orchestrator.report.run_csv import csv_cell, csv_text, write_csv, write_csv_to
from orchestrator.report.signals import (NA, ROLE_COLUMNS, ordered_depth, plane_limit, plane_or_order, sail_height,
                                         signal)
from orchestrator.report.summary import COMPARE_ROWS, NOT_SETTLED, Summary, _fmt, compare_lines, summarize

__all__ = ["COMPARE_ROWS", "LIMIT_MARGIN", "NA", "NOT_SETTLED", "PlotProcess", "REVERSAL_HYSTERESIS", "ROLE_COLUMNS",
           "THESIS_PLOTS", "PlotSpec", "Summary", "_fmt", "compare_lines", "csv_cell", "csv_text",
           "ordered_depth", "overview_figure", "plane_limit", "plane_or_order", "reversals", "rms", "rms_rate", "sail_height",
           "signal", "summarize", "thesis_figures", "time_above", "write_comparison", "write_csv",
           "write_csv_to", "write_overview", "write_plots"]
