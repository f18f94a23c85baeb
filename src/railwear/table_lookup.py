"""Reading a packed contact table (:mod:`railwear.table_layout`) at a lateral shift: the row
below and the fraction to the next, and the cubic Hermite value and slope of a column between
them (values and d/dy are stored per row, so the interpolant is C1). numba kernels shared by the
wheelset kernel and the elastic normal contact; kept free of other railwear imports.
"""

from __future__ import annotations

from numba import njit

from railwear.table_layout import H_ROWS, H_START, H_STEP, H_STRIDE, HEADER, ROW_VALUES


@njit(cache=True)
def table_cell(table, shift):
    """(start index of the row below, fraction [0, 1] towards the next row, off the table) of
    the lateral shift [m] in a packed contact table; a shift beyond the table is clamped to
    its end row."""
    n_rows = int(table[H_ROWS])
    s = (shift - table[H_START]) / table[H_STEP]
    off_table = False
    if s < 0.0:
        s = 0.0
        off_table = True
    elif s > n_rows - 1:
        s = n_rows - 1.0
        off_table = True
    cell = int(s)
    if cell > n_rows - 2:
        cell = n_rows - 2
    return HEADER + cell * int(table[H_STRIDE]), s - cell, off_table


@njit(cache=True)
def table_column(table, base0, base1, frac, step, col):
    """Cubic Hermite value of column ``col`` between two rows (values and d/dy stored)."""
    h00, h10, h01, h11 = hermite_basis(frac)
    return table_column_basis(table, base0, base1, step, col, h00, h10, h01, h11)


@njit(cache=True, inline="always")
def hermite_basis(frac):
    """The four cubic Hermite basis values at ``frac`` (of f0, d0, f1, d1), for a caller that
    reads many columns between the same two rows (:func:`table_column_basis`)."""
    t2 = frac * frac
    t3 = t2 * frac
    return 2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + frac, 3.0 * t2 - 2.0 * t3, t3 - t2


@njit(cache=True, inline="always")
def table_column_basis(table, base0, base1, step, col, h00, h10, h01, h11):
    """:func:`table_column` with the basis of :func:`hermite_basis` given (the same numbers)."""
    m0 = table[base0 + ROW_VALUES + col] * step
    m1 = table[base1 + ROW_VALUES + col] * step
    return h00 * table[base0 + col] + h10 * m0 + h01 * table[base1 + col] + h11 * m1


@njit(cache=True)
def table_column_slope(table, base0, base1, frac, step, col):
    """d/dy of :func:`table_column`."""
    f0 = table[base0 + col]
    f1 = table[base1 + col]
    m0 = table[base0 + ROW_VALUES + col] * step
    m1 = table[base1 + ROW_VALUES + col] * step
    t2 = frac * frac
    return ((6.0 * t2 - 6.0 * frac) * (f0 - f1) + (3.0 * t2 - 4.0 * frac + 1.0) * m0 + (3.0 * t2 - 2.0 * frac) * m1) / step
