"""The one markdown-table writer of the package (distance comparisons, run and campaign tables)."""

from __future__ import annotations

from collections.abc import Sequence


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[object]],
                   padded: bool = True) -> str:
    """A GitHub-flavoured markdown table; the first column left-, the rest right-aligned.

    Parameters
    ----------
    header : sequence of str
        Column titles.
    rows : sequence of sequences
        Cells, converted with ``str``.
    padded : bool
        Pad the cells to the column widths (readable as plain text); ``False``
        writes the compact form ``| a | b |`` with a ``|---|---:|`` rule.

    Returns
    -------
    str
        The table, lines joined by ``\\n`` (no trailing newline).
    """
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    if not padded:
        rule = "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"
        lines = ["| " + " | ".join(row) + " |" for row in cells]
        return "\n".join([lines[0], rule, *lines[1:]])
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]

    def line(row: list[str]) -> str:
        parts = [row[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(row[1:], widths[1:],
                                                                         strict=True)]
        return "| " + " | ".join(parts) + " |"

    rule = "| " + " | ".join([":" + "-" * (widths[0] - 1)]
                             + ["-" * (w - 1) + ":" for w in widths[1:]]) + " |"
    return "\n".join([line(cells[0]), rule, *[line(r) for r in cells[1:]]])
