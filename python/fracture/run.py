"""Reading one run directory written by `fracture run`.

A run directory holds `summary.json` and `series.csv` (every kind of scene), and for
oedometer runs `fractures.csv` and, since the fragment table was added, `fragments.csv`.
Each CSV file may be gzip-compressed instead (`series.csv.gz`, as the members kept by
workflow/scripts/kept_results.py are): a missing `NAME.csv` is read from `NAME.csv.gz`.
CSV files have a header of `name [unit]` columns and rows of plain floats
(output/include/fracture/output/csv_series.hpp); they are read into numpy arrays by column name,
the units kept aside.
"""
import csv
import gzip
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ReadError

_HEADER = re.compile(r"^(?P<name>[^\[\]]+?) \[(?P<unit>[^\[\]]*)\]$")


@dataclass
class Table:
    """Columns of one CSV file: `columns[name]` a float array, `units[name]` its unit ("1" for
    a count or a ratio), `names` in file order. `table["time"]` is `table.columns["time"]`."""
    path: Path
    names: list
    units: dict
    columns: dict

    def __getitem__(self, name):
        try:
            return self.columns[name]
        except KeyError:
            raise KeyError(f"{self.path}: no column {name!r} (columns: {', '.join(self.names)})") \
                from None

    def __contains__(self, name):
        return name in self.columns

    def __len__(self):
        """Number of rows."""
        return len(next(iter(self.columns.values()))) if self.columns else 0


def read_table(path):
    """Reads a `name [unit]` CSV file into a Table; ReadError naming the file, and the line or
    column, when it is missing, empty, has a header cell without a unit, a repeated name, a row
    of another length or a value that is not a number."""
    path = Path(path)
    packed = path.with_name(path.name + ".gz")
    if not path.exists() and packed.exists():
        path = packed
    try:
        if path is packed:
            with gzip.open(path, "rt", newline="") as f:
                rows = list(csv.reader(f))
        else:
            with open(path, newline="") as f:
                rows = list(csv.reader(f))
    except FileNotFoundError:
        raise ReadError(path, "missing") from None
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise ReadError(path, f"cannot be read ({e})") from None
    if not rows or not rows[0]:
        raise ReadError(path, "empty: no header line")
    names, units = [], {}
    for k, cell in enumerate(rows[0], start=1):
        m = _HEADER.match(cell.strip())
        if not m:
            raise ReadError(path, f"bad header: column {k} is {cell!r}, not 'name [unit]'")
        name = m.group("name")
        if name in units:
            raise ReadError(path, f"bad header: column {name!r} appears twice")
        names.append(name)
        units[name] = m.group("unit")
    body = [r for r in rows[1:] if r]  # a trailing blank line is not a row
    values = np.empty((len(body), len(names)))
    for i, row in enumerate(body):
        if len(row) != len(names):
            raise ReadError(path, f"line {i + 2}: {len(row)} values, the header has "
                                  f"{len(names)} columns")
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                raise ReadError(path, f"line {i + 2}, column {names[j]!r}: {cell!r} is not a "
                                      "number") from None
    return Table(path, names, units, {n: values[:, j].copy() for j, n in enumerate(names)})


def read_json(path):
    path = Path(path)
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        raise ReadError(path, "missing") from None
    except json.JSONDecodeError as e:
        raise ReadError(path, f"not valid JSON (line {e.lineno}: {e.msg})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ReadError(path, f"cannot be read ({e})") from None


@dataclass
class Run:
    """One run directory.

    summary: summary.json as a dict; series: series.csv; fractures: fractures.csv (None when
    the run kind writes none); fragments: fragments.csv (None when absent, as in runs made
    before the fragment table existed).
    """
    path: Path
    summary: dict
    series: Table
    fractures: Table = None
    fragments: Table = None

    @property
    def name(self):
        return self.path.name

    @property
    def completed(self):
        return bool(self.summary.get("completed", False))

    @property
    def invariants_held(self):
        """False only when the summary has invariants and one broke; runs written before the
        invariants existed count as held."""
        inv = self.summary.get("invariants")
        return True if inv is None else bool(inv.get("held", False))

    @property
    def broken_invariants(self):
        checks = (self.summary.get("invariants") or {}).get("checks", {})
        return sorted(k for k, c in checks.items() if not c.get("held", False))

    @property
    def overlap_rows_beyond(self):
        """How long the overlaps stay: the share of the series rows whose `max_overlap` is
        beyond the run's overlap bound (summary invariants), or None for a run without the
        column or the bound."""
        bound = (self.summary.get("invariants") or {}).get("checks", {}).get("overlap", {}).get(
            "bound")
        if bound is None or "max_overlap" not in self.series:
            return None
        return float(np.mean(np.asarray(self.series["max_overlap"]) > bound))

    def final(self, key):
        """summary["final"][key] as a float; ReadError naming summary.json when absent."""
        try:
            return float(self.summary["final"][key])
        except (KeyError, TypeError, ValueError):
            raise ReadError(self.path / "summary.json", f"no number final.{key}") from None

    @property
    def first_fracture_time(self):
        """Time of the first fracture in s, or None when nothing broke."""
        t = self.summary.get("first_fracture_time")
        return None if t is None else float(t)

    @property
    def end_time(self):
        """Last series time, s (the end of the loading for a completed run)."""
        t = self.series["time"]
        return float(t[-1]) if len(t) else math.nan


def read_summary(path):
    """DIR/summary.json as a dict, for any directory `fracture` writes one into (a run, a mesh,
    generated shapes); ReadError naming the file when it is missing, unreadable or not a JSON
    object."""
    file = Path(path) / "summary.json"
    summary = read_json(file)
    if not isinstance(summary, dict):
        raise ReadError(file, "not a JSON object")
    return summary


def is_run_dir(path):
    return (Path(path) / "summary.json").is_file()


def read_run(path):
    """Reads a run directory; ReadError naming the file when summary.json or series.csv is
    missing or unreadable, or when the directory is not a run directory."""
    path = Path(path)
    if not path.is_dir():
        raise ReadError(path, "not a directory" if path.exists() else "missing")
    if not is_run_dir(path):
        raise ReadError(path, "not a run directory (no summary.json)")
    summary = read_summary(path)
    series = read_table(path / "series.csv")
    if "time" not in series:
        raise ReadError(path / "series.csv", "no 'time [s]' column")
    optional = {}
    for name in ("fractures", "fragments"):
        f = path / f"{name}.csv"
        present = f.exists() or f.with_name(f.name + ".gz").exists()
        optional[name] = read_table(f) if present else None
    return Run(path, summary, series, **optional)
