"""Post-processing of `fracture` runs and ensembles: readers, the ensemble comparison, plots
and the Markdown table writer (docs/python.md)."""
from .compare import OBSERVABLES, compare
from .ensemble import Ensemble, member_cost, read_ensemble
from .errors import ReadError
from .run import Run, Table, read_run, read_summary, read_table
from .tables import markdown_table

__all__ = ["OBSERVABLES", "Ensemble", "ReadError", "Run", "Table", "compare", "markdown_table",
           "member_cost", "read_ensemble", "read_run", "read_summary", "read_table"]
