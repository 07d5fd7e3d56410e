"""What each column of a discharge holds: the bounds the step's loops start from.

The deposit's grid is taller than what it holds (the fill's grid, the silo
emptying), and a column holds grains up to its own top.  ``lim`` (nx + 1
integers) keeps, exactly, ``lim[1 + i]``: column i's highest cell holding
a volume other than exactly 0, plus one, and ``lim[0]`` their largest
(docs/model.md, section 5.4).  Every cell at or above its column's bound
holds exactly 0, so a loop that starts there skips exactly nothing: the
sweeps visit the rows below ``lim[0]`` (and one more), the column
operations (:func:`~.kernels._pull_top`, :func:`~.kernels._push_top`)
start at the column's own bound, the heights sum the rows below
``lim[0]`` row by row (:func:`column_sums`).  The results are those of
loops over the whole grid, bit for bit (tests/test_discharge_speed.py).
"""

from ..._jit import njit

__all__ = ["occupied_rows", "bounds_after_sweep", "column_sums"]


@njit(cache=True)
def occupied_rows(m1, m2, lim):
    """The bounds of what the cells hold, exactly, from nothing known (docs/model.md, 5.4).

    ``lim`` (nx + 1 integers): ``lim[1 + i]`` the rows column i holds (its
    highest cell with a volume other than exactly 0, plus one), ``lim[0]``
    their largest.  Every cell at or above its column's bound holds exactly
    0, so the step's loops start there and what they skip is exactly
    nothing.  Read row by row; returns ``lim[0]``.
    """
    ny, nx = m1.shape
    for i in range(nx + 1):
        lim[i] = 0
    for j in range(ny):
        for i in range(nx):
            if m1[j, i] != 0.0 or m2[j, i] != 0.0:
                lim[1 + i] = j + 1
    return _global_bound(lim)


@njit(cache=True)
def _global_bound(lim):
    top = 0
    for i in range(1, lim.shape[0]):
        top = max(top, lim[i])
    lim[0] = top
    return top


@njit(cache=True)
def _lower_to_holding(m1, m2, lim, i, j):
    """Column i's bound from ``j`` (an upper bound) down to its highest holding cell + 1."""
    while j > 0 and m1[j - 1, i] == 0.0 and m2[j - 1, i] == 0.0:
        j -= 1
    lim[1 + i] = j


@njit(cache=True)
def bounds_after_sweep(m1, m2, lim, scratch):
    """The bounds of :func:`occupied_rows` after an advection step, exactly and cheaply.

    A step's two sweeps move a cell's grains at most one cell across and
    one up or down, so column i holds nothing above ``max(lim[i - 1 .. i +
    1]) + 1``; each bound is lowered from there to its highest holding
    cell.  ``scratch``: nx integers.
    """
    ny, nx = m1.shape
    for i in range(nx):
        b = lim[1 + i]
        if i > 0:
            b = max(b, lim[i])
        if i < nx - 1:
            b = max(b, lim[2 + i])
        scratch[i] = min(b + 1, ny)
    for i in range(nx):
        _lower_to_holding(m1, m2, lim, i, scratch[i])
    return _global_bound(lim)


@njit(cache=True)
def column_sums(m1, m2, nrow, s):
    """``s_i = sum_j (m_1 + m_2)_{ji}`` over the rows below ``nrow`` (those above hold
    nothing), row by row: each column summed from the floor up, in the order a column loop
    takes, so the sums are those of the whole column exactly."""
    nx = m1.shape[1]
    for i in range(nx):
        s[i] = 0.0
    for j in range(nrow):
        for i in range(nx):
            s[i] += m1[j, i] + m2[j, i]
