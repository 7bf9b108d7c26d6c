"""How numbers read on the report's pages: 2-3 significant digits (0.0017 %,
3.86 %, 14.3 %, never "0.00 %"), errors in percent, and tables that sit in a
horizontally scrolling box of their own, so a wide table never makes the page
itself scroll sideways.

Used by the landing page (:mod:`sph.study.report`), the rebuilt thesis tables
(:mod:`sph.study.tables`), the sentences and the notebooks' tables.
"""
from __future__ import annotations

import html
import math
import re
from typing import Any, Mapping

import numpy as np
import pandas as pd

#: Columns holding a relative error as a fraction (shown in percent): error_l2_final,
#: error_thesis_mean, thesis_error, difference_final, error_long, ...; not the fitted
#: constant C of error = C n^-order.
ERROR_COLUMN = re.compile(r"^(error(_|$)|thesis_error$|difference_final$)(?!constant)")
#: The box around every table: report.STYLE styles the class, the inline style serves the
#: nbconvert pages.
SCROLL_CLASS = "table-scroll"
SCROLL_STYLE = "overflow-x: auto; max-width: 100%;"


def significant(value: Any, digits: int = 3, missing: str = "") -> str:
    """``value`` with ``digits`` significant digits in positional notation, trailing
    zeros dropped: 0.0017 -> '0.0017', 3.8642 -> '3.86', 14.26 -> '14.3', 2500 -> '2500'.
    Below 1e-4 and from 1e6 on, scientific notation (1.7e-05). Integers stay whole;
    NaN and None are ``missing``."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return missing if value is None else str(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(number):
        return missing if math.isnan(number) else str(number)
    if number == 0:
        return "0"
    magnitude = math.floor(math.log10(abs(number)))
    if magnitude < -4 or magnitude >= 6:
        mantissa, exponent = f"{number:.{max(digits - 1, 0)}e}".split("e")
        return _strip_zeros(mantissa) + "e" + exponent
    decimals = max(0, digits - 1 - magnitude)
    return _strip_zeros(f"{number:.{decimals}f}")


def _strip_zeros(text: str) -> str:
    return text.rstrip("0").rstrip(".") if "." in text else text


def percent(fraction: Any, digits: int = 3, missing: str = "n/a") -> str:
    """A fraction in percent with ``digits`` significant digits: 1.7e-5 -> '0.0017 %',
    0.1426 -> '14.3 %'; ``missing`` for NaN or None."""
    try:
        number = float(fraction)
    except (TypeError, ValueError):
        return missing
    if not math.isfinite(number):
        return missing
    return f"{significant(100 * number, digits)} %"


def is_error_column(name: Any) -> bool:
    return bool(ERROR_COLUMN.match(str(name)))


def cell_text(column: Any, value: Any, digits: int = 3) -> str:
    """How ``value`` of ``column`` reads in a table: errors in percent, other numbers
    with ``digits`` significant digits, the rest as text; NaN is empty."""
    if isinstance(value, (float, np.floating)) and math.isnan(value):
        return ""
    if is_error_column(column) and isinstance(value, (int, float, np.number)) \
            and not isinstance(value, (bool, np.bool_)):
        return percent(value, digits, missing="")
    if isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_)):
        return significant(value, digits)
    return "" if value is None else str(value)


def format_table(table: pd.DataFrame, digits: int = 3) -> pd.DataFrame:
    """The table as text cells, column by column as :func:`cell_text` says; the
    index is formatted too (kept as the index)."""
    out = pd.DataFrame({column: [cell_text(column, v, digits) for v in table[column]]
                        for column in table.columns}, index=table.index)
    out.index = [cell_text(table.index.name, v, digits) for v in table.index]
    out.index.name = table.index.name
    return out


def key_values(values: dict, digits: int = 3) -> pd.DataFrame:
    """A name -> value mapping as a two-column text table, each value formatted as
    :func:`cell_text` formats a column of that name (the case page's summary)."""
    return pd.DataFrame({"quantity": list(values),
                         "value": [cell_text(name, value, digits) for name, value in values.items()]})


def scroll_box(table_html: str) -> str:
    """An HTML table inside a box that scrolls sideways when the table is wider
    than the page (the inline style also works on pages without our stylesheet)."""
    return f"<div class='{SCROLL_CLASS}' style='{SCROLL_STYLE}'>{table_html}</div>"


#: Text cells that are numbers all the same (the rebuilt thesis tables' "0.13 %", "20").
NUMBER_TEXT = re.compile(r"-?\d[\d.]*(e[+-]\d+)?( %)?")


def table_html(table: pd.DataFrame, index: bool = False, digits: int = 3,
               links: Mapping[str, str] | None = None, link_column: str = "case",
               classes: str = "", drop_empty: bool = False) -> str:
    """A DataFrame as an HTML table in its own scroll box. Cells as :func:`cell_text`
    writes them, numbers (and number-like text) right-aligned with class '', text with
    class 'text', status cells with 'status-<value>'; ``links`` maps values of
    ``link_column`` to hrefs. Headers and ``link_column`` may break after an underscore,
    so that a table of long names (error_thesis_final, kernel=gaussian_particles=900_...)
    fits the page; ``drop_empty`` leaves out columns without a single value."""
    links = links or {}
    if index:
        table = table.reset_index()
    if drop_empty:
        table = table[[c for c in table.columns if not _empty(table[c])]]
    head = "".join(f"<th class='text'>{_breakable(c)}</th>" for c in table.columns)
    rows = []
    for values in table.itertuples(index=False):
        cells = []
        for column, value in zip(table.columns, values):
            text = cell_text(column, value, digits)
            numeric = isinstance(value, (int, float, np.number)) \
                and not isinstance(value, (bool, np.bool_)) or bool(NUMBER_TEXT.fullmatch(text))
            css = "" if numeric else "text"
            if column == "status":
                css += f" status-{html.escape(str(value))}"
            text = _breakable(text) if column == link_column else html.escape(text)
            if numeric:  # "0.503 %" stays on one line in a narrow column
                text = text.replace(" %", "&nbsp;%")
            if column == link_column and str(value) in links:
                text = f"<a href='{html.escape(links[str(value)])}'>{text}</a>"
            cells.append(f"<td class='{css.strip()}'>{text}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    opening = f"<table class='{classes}'>" if classes else "<table>"
    return scroll_box(f"{opening}<thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")


def _breakable(value: Any) -> str:
    return html.escape("" if value is None else str(value)).replace("_", "_<wbr>")


def _empty(column: pd.Series) -> bool:
    return bool(column.isna().all() or column.astype(str).str.strip().isin(["", "nan"]).all())


def display_table(table: pd.DataFrame, index: bool = False, digits: int = 3):
    """For a notebook: the table formatted and boxed, as an IPython HTML object (the
    last expression of a cell, or ``display(...)``); columns without a value left out.
    Class 'dataframe' gives it the look nbconvert gives pandas tables."""
    from IPython.display import HTML

    return HTML(table_html(table, index=index, digits=digits, classes="dataframe",
                           drop_empty=True))
