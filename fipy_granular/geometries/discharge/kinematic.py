"""The bulk flow of a discharging silo: the kinematic model, its exact solutions, Beverloo's rate.

The kinematic model (Nedderman and Tüzün, "A kinematic model for the flow
of granular materials", Powder Technol. 22, 243 (1979)) takes the
horizontal velocity proportional to the horizontal gradient of the vertical
one; with continuity this makes the vertical velocity obey a diffusion
equation in which the height plays time.  With ``v >= 0`` the *downward*
speed and ``z`` up from the outlet (docs/model.md, section 5.4):

    dv/dz = B d^2v/dx^2,        u = +B dv/dx   (u towards +x)

Nedderman and Tüzün write ``u = -B dv/dx`` for the vertical velocity counted
*upwards* (negative in the flow); with the downward speed the sign flips, and
continuity ``du/dx = dv/dz`` is what fixes it: grains move towards the
faster column above the outlet.  ``B`` is the model's one constant, a length
of a few grain sizes (Litwiniszyn's cage picture gives ``B = a^2 / 2 beta``
for cages of width ``2 a`` and height ``beta``, as Nedderman and Tüzün
recall).  Walls carry no normal flux (``dv/dx = 0``); the floor row is the
outlet's distribution, a top hat of width ``D`` whose integral is the rate Q.

Discretisation (:func:`kinematic_field`): a FiPy ``Grid1D`` across the silo
(the deposit's nx cells), ``TransientTerm() == DiffusionTerm(coeff=B)`` with
the height as time, marched by implicit Euler up the deposit's horizontal
faces (``dz = dy``).  Implicit Euler with no-flux walls keeps the sum of v
(the rate through every horizontal section) exactly in exact arithmetic;
the face fluxes are then made conservative to round-off
(:func:`conservative_fluxes`).

The rate (:func:`beverloo_rate`): Beverloo, Leniger and van de Velde, "The
flow of granular solids through orifices", Chem. Eng. Sci. 15, 260 (1961)
give the mass rate ``W = C rho_b sqrt(g) (D - k d)^{5/2}`` of a circular
orifice; a slot (the 2-D silo) gives per unit length
``W = C rho_b sqrt(g) (D - k d)^{3/2}`` (the form of Mankoc et al., "The
flow rate of granular materials through an orifice", Granular Matter 9, 407
(2007), for two dimensions), so the bulk volume per unit thickness is
``Q = C sqrt(g) (D - k d)^{3/2}``.
"""

import math

import numpy as np

from ...errors import ParameterError, check_positive, quote

__all__ = ["BEVERLOO_C", "BEVERLOO_K", "KINEMATIC_B", "beverloo_rate", "outlet_fluxes",
           "kinematic_field", "conservative_fluxes", "point_outlet_solution",
           "cosine_series_solution", "discrete_solution", "bottom_rows", "streamline_time",
           "KinematicField", "floored_field", "open_intervals", "ImplicitMarch"]

#: slot-orifice discharge coefficient C of the 2-D Beverloo law (bulk volume per unit
#: thickness, Q = C sqrt(g) (D - k d)^{3/2}): the value quoted for slots in the review of
#: hopper discharge rates by Nedderman et al. (Chem. Eng. Sci. 37, 1597 (1982)), recalled,
#: not read off a stored copy: calibrate it (docs/model.md, section 5.4)
BEVERLOO_C = 1.03
#: Beverloo's empty annulus k (grain sizes), the value of the same review (Beverloo,
#: Leniger and van de Velde 1961 fit about 1.4-1.5)
BEVERLOO_K = 1.4
#: the kinematic constant B (grain sizes): the middle of the 1.5 d - 3 d usually quoted
#: (Nedderman and Tüzün 1979 fit a constant of a few grain sizes; Choi, Kudrolli and Bazant,
#: J. Phys.: Condens. Matter 17, S2533 (2005), find that it grows with the height); not a
#: number read off either paper (docs/model.md, section 5.4)
KINEMATIC_B = 2.0


def beverloo_rate(width, grain_size, c=BEVERLOO_C, k=BEVERLOO_K, gravity=1.0):
    """The discharge rate of a slot, bulk volume per unit thickness and time (Beverloo).

    ``Q = C sqrt(g) (D - k d)^{3/2}``: the 2-D (slot) form of Beverloo,
    Leniger and van de Velde, Chem. Eng. Sci. 15, 260 (1961), divided by the
    bulk density.  Independent of the height of the fill.

    Parameters
    ----------
    width : float
        Outlet width D.
    grain_size : float
        d.
    c, k : float
        The discharge coefficient and the empty annulus (grain sizes).
    gravity : float
        g in the same units (``v^2 / d`` with the package's default rolling
        speed ``v = sqrt(g d)``, i.e. 1 in grain units).

    Returns
    -------
    float
        Q (length^2 / time).

    Raises
    ------
    ParameterError
        ``D <= k d`` (the law gives no flow: the outlet jams) or a
        non-positive parameter.
    """
    width, d = check_positive("outlet_width", width), check_positive("grain_size", grain_size)
    c, g = check_positive("beverloo_c", c), check_positive("gravity", gravity)
    k = float(k)
    if not width > k * d:
        raise ParameterError(f"outlet_width = {quote(width)}: must exceed k d = {k * d:g} "
                             "(Beverloo's law gives no flow below it)")
    return c * math.sqrt(g) * (width - k * d) ** 1.5


def outlet_fluxes(nx, dx, centre, width, rate):
    """The flux through each floor face: a top hat of width D at ``centre`` integrating to Q.

    Face i spans ``[i dx, (i + 1) dx]``; it carries ``Q / D`` times its
    overlap with ``[centre - D/2, centre + D/2]``, so the fluxes sum to Q
    (to round-off) whatever the outlet's position on the grid.

    Returns
    -------
    ndarray, shape (nx,)
        Downward volume fluxes (length^2 / time).
    """
    lo, hi = centre - 0.5 * width, centre + 0.5 * width
    left = np.arange(nx) * dx
    overlap = np.clip(np.minimum(left + dx, hi) - np.maximum(left, lo), 0.0, None)
    return rate / width * overlap


class KinematicField:
    """The stationary kinematic velocity on the deposit's mesh (:func:`kinematic_field`).

    Attributes
    ----------
    v_faces : ndarray, shape (ny + 1, nx)
        Downward speed on the horizontal faces (row 0: the floor, the outlet).
    W : ndarray, shape (ny + 1, nx)
        Downward volume flux through each horizontal face (``v dx``, made
        conservative); ``W[0]`` leaves through the outlet.
    U : ndarray, shape (ny, nx + 1)
        Volume flux through each vertical face towards +x (0 at the walls).
    v, u : ndarray, shape (ny, nx)
        Downward and horizontal velocity at the cell centres.
    rate, b, width, centre, dx, dy : float
    """

    def __init__(self, v_faces, W, U, rate, b, width, centre, dx, dy):
        self.v_faces, self.W, self.U = v_faces, W, U
        self.rate, self.b, self.width, self.centre = rate, b, width, centre
        self.dx, self.dy = dx, dy
        self.v = 0.5 * (v_faces[1:] + v_faces[:-1])
        self.u = 0.5 * (U[:, 1:] + U[:, :-1]) / dy
        self._u_faces, self._v_faces = U / dy, W / dx

    @property
    def speed(self):
        """``sqrt(u^2 + v^2)`` at the cell centres."""
        return np.hypot(self.u, self.v)

    def velocity(self, x, z):
        """``(u, v)`` at a point: each component interpolated bilinearly between the faces
        it lives on (u on the vertical faces, v on the horizontal ones)."""
        dx, dy = self.dx, self.dy
        return (_bilinear(self._u_faces, x / dx, z / dy - 0.5),
                _bilinear(self._v_faces, x / dx - 0.5, z / dy))

    def divergence(self):
        """Net outflow of every cell, (ny, nx): zero to round-off."""
        return (self.W[:-1] - self.W[1:]) + (self.U[:, 1:] - self.U[:, :-1])


def kinematic_field(nx, dx, ny, dy, b, centre, width, rate):
    """The kinematic model's velocity on an (ny, nx) grid, solved with FiPy.

    ``dv/dz = B d^2v/dx^2`` (Nedderman and Tüzün 1979) as
    ``TransientTerm() == DiffusionTerm(coeff=B)`` on a ``Grid1D`` of the nx
    columns (FiPy's exterior faces carry no flux: the walls), the height as
    time: from the floor's top hat (:func:`outlet_fluxes`, divided by dx)
    each horizontal face ``j`` is one implicit step ``dy`` from face
    ``j - 1``.  The step's coefficients do not change from row to row, so
    FiPy builds its matrix once and one LU factorisation solves every row
    (:class:`ImplicitMarch`: FiPy's own solve, bit for bit).  The fluxes
    are then made exactly conservative (:func:`conservative_fluxes`).

    Returns
    -------
    KinematicField
    """
    from fipy import Grid1D
    b = check_positive("kinematic_b", b)
    W0 = outlet_fluxes(nx, dx, centre, width, rate)
    march = ImplicitMarch(Grid1D(nx=nx, dx=dx), b, dy)
    v_faces = np.empty((ny + 1, nx))
    v_faces[0] = W0 / dx
    for j in range(1, ny + 1):
        v_faces[j] = march.step(v_faces[j - 1])
    W, U = conservative_fluxes(v_faces, dx, W0)
    return KinematicField(v_faces, W, U, rate, b, width, centre, dx, dy)


class ImplicitMarch:
    """One implicit Euler step of ``TransientTerm() == DiffusionTerm(coeff=B)`` on a FiPy
    mesh: FiPy's matrix built once and factorised once (docs/model.md, section 5.4).

    The kinematic model marches up the deposit's rows with one step ``dy``
    a row and coefficients that never change, so every row's linear system
    has the same matrix ``A`` (FiPy's, from the terms on ``mesh``) and the
    right-hand side ``(v_old V) / dy`` (V the cells' volumes, FiPy's
    ``TransientTerm`` arithmetic).  Each :meth:`step` does the arithmetic
    of FiPy's ``LinearLUSolver(tolerance=0, criterion="unscaled",
    iterations=1)`` - the system scaled by its largest diagonal, SuperLU
    with FiPy's options, one correction from the old values ``x = x_old -
    LU^-1 (A x_old - b)`` - with the factorisation done once instead of at
    every row: the same numbers, bit for bit (tests/test_discharge_speed.py),
    at 0.05 s instead of 2.5 s for 200 rows of 1000 columns.
    """

    def __init__(self, mesh, b, dt, _system=None):
        if _system is None:
            from fipy import CellVariable, DiffusionTerm, LinearLUSolver, TransientTerm
            var = CellVariable(mesh=mesh, value=1.0, hasOld=True)
            eq = TransientTerm() == DiffusionTerm(coeff=b)
            eq.cacheMatrix()
            var.updateOld()
            eq.sweep(var=var, dt=dt, solver=LinearLUSolver(tolerance=0.0, criterion="unscaled",
                                                           iterations=1))
            _system = (eq.matrix.matrix.tocsr(), np.array(mesh.cellVolumes, dtype=float),
                       float(dt))
        #: FiPy's matrix, the cells' volumes, the step
        self.matrix, self.volumes, self.dt = _system
        from scipy.sparse.linalg import splu
        maxdiag = max(np.abs(self.matrix.diagonal()))  # FiPy's LinearLUSolver, as it does
        self._inv = 1 / maxdiag
        self._scaled = self.matrix * self._inv
        self._lu = splu(self._scaled.asformat("csc"), diag_pivot_thresh=maxdiag, relax=1,
                        panel_size=10, permc_spec=3)

    def step(self, old):
        """The values one step ``dt`` on from ``old`` (an array of the mesh's cells)."""
        x = np.array(old, dtype=float)
        rhs = (x * self.volumes) / self.dt  # FiPy's TransientTerm right-hand side
        return x - self._lu.solve(self._scaled * x - rhs * self._inv)

    def run_of(self, n):
        """The march of the first ``n`` cells of this uniform ``Grid1D`` as a mesh of their
        own (both ends closed): FiPy's matrix cut to ``n`` rows, the last row's coupling to
        cell ``n`` dropped from its diagonal (one cell: the transient coefficient alone), the
        entries FiPy builds for such a mesh (checked bit for bit in
        tests/test_discharge_speed.py), factorised once."""
        a = self.matrix[:n, :n].tolil()
        if n == 1:
            a[0, 0] = self.volumes[0] / self.dt
        elif n < self.matrix.shape[0]:
            a[n - 1, n - 1] = self.matrix[n - 1, n - 1] + self.matrix[n - 1, n]
        return ImplicitMarch(None, None, None, (a.tocsr(), self.volumes[:n].copy(), self.dt))


def conservative_fluxes(v_faces, dx, W0):
    """Face fluxes whose discrete divergence vanishes in every cell (to round-off).

    The vertical fluxes are ``v dx`` on each horizontal face, rescaled so
    that every section carries exactly the outlet's total (implicit Euler
    with closed walls keeps it up to the solver's round-off); the
    horizontal ones follow from continuity, cell by cell from the left wall:
    ``U[j, i+1] = U[j, i] + W[j+1, i] - W[j, i]``, ``U[j, 0] = 0``.  In exact
    arithmetic this is ``U = B dy dv/dx`` on the row's upper face (the
    implicit step); the right wall's value, round-off, is set to zero.

    Returns
    -------
    (ndarray, ndarray)
        ``W`` (ny + 1, nx), downward; ``U`` (ny, nx + 1), towards +x.
    """
    ny1, nx = v_faces.shape
    W = v_faces * dx
    W[0] = W0
    total = W0.sum()
    sums = W.sum(axis=1)
    W[1:] *= (total / np.where(sums[1:] > 0, sums[1:], 1.0))[:, None]
    U = np.zeros((ny1 - 1, nx + 1))
    U[:, 1:nx] = np.cumsum(W[1:] - W[:-1], axis=1)[:, :nx - 1]
    return W, U


def point_outlet_solution(x, z, rate, b):
    """The kinematic model's exact field of a point outlet in an unbounded bed.

    ``v = Q / sqrt(4 pi B z) exp(-x^2 / (4 B z))`` (Nedderman and Tüzün
    1979): the heat kernel, ``x`` from the outlet, ``z > 0`` above it.
    """
    z = np.asarray(z, dtype=float)
    return rate / np.sqrt(4 * np.pi * b * z) * np.exp(-np.asarray(x) ** 2 / (4 * b * z))


def cosine_series_solution(x, z, length, centre, width, rate, b, modes=4000):
    """The exact field of a top-hat outlet between two walls: the cosine series.

    With ``dv/dx = 0`` at ``x = 0, L`` the eigenfunctions are
    ``cos(n pi x / L)``; the floor's top hat has coefficients
    ``a_n = (2 Q / (D k_n L)) (sin k_n (c + D/2) - sin k_n (c - D/2))``
    (``k_n = n pi / L``, ``a_0 = Q / L``), and each decays as
    ``exp(-B k_n^2 z)``: ``v = sum_n a_n cos(k_n x) exp(-B k_n^2 z)``.
    """
    x = np.asarray(x, dtype=float)
    n = np.arange(1, modes + 1)
    k = n * np.pi / length
    a = 2 * rate / (width * k * length) * (np.sin(k * (centre + width / 2))
                                            - np.sin(k * (centre - width / 2)))
    decay = np.exp(-b * k ** 2 * float(z))
    return rate / length + np.cos(np.multiply.outer(x, k)) @ (a * decay)


def discrete_solution(nx, dx, dy, rows, b, centre, width, rate):
    """The exact solution of the discrete scheme of :func:`kinematic_field`, by its modes.

    The no-flux Laplacian on nx cells has the eigenvectors
    ``cos(n pi (i + 1/2) / nx)`` with eigenvalues
    ``-(2 - 2 cos(n pi / nx)) / dx^2``; ``rows`` implicit steps of ``dy``
    multiply mode n by ``(1 + B dy lambda_n)^-rows``.  Returns v on the
    horizontal face ``rows`` (cell centres of the columns).
    """
    v0 = outlet_fluxes(nx, dx, centre, width, rate) / dx
    i = np.arange(nx) + 0.5
    n = np.arange(nx)
    basis = np.cos(np.pi * np.multiply.outer(n, i) / nx)  # (modes, cells)
    norm = np.where(n == 0, nx, nx / 2.0)
    coef = basis @ v0 / norm
    lam = (2 - 2 * np.cos(np.pi * n / nx)) / dx ** 2
    return (coef * (1 + b * dy * lam) ** (-float(rows))) @ basis


def bottom_rows(nx, dx, rows, dy, b, centre, width, rate):
    """The downward speed on the lowest ``rows + 1`` horizontal faces, by plain numpy.

    The same implicit steps as :func:`kinematic_field` (the tridiagonal
    system solved by the Thomas algorithm), without FiPy: what a config's
    estimate of the step needs (the fastest cells are next to the outlet).
    Returns an array (rows + 1, nx).
    """
    a = b * dy / dx ** 2
    diag = np.full(nx, 1 + 2 * a)
    diag[0] = diag[-1] = 1 + a
    if nx == 1:
        diag[0] = 1.0
    c = np.empty(nx)  # the modified upper diagonal of the forward sweep
    den = np.empty(nx)
    den[0] = diag[0]
    for i in range(1, nx):
        c[i - 1] = -a / den[i - 1]
        den[i] = diag[i] + a * c[i - 1]
    out = np.empty((rows + 1, nx))
    out[0] = outlet_fluxes(nx, dx, centre, width, rate) / dx
    for j in range(1, rows + 1):
        y = out[j - 1].copy()
        y[0] /= den[0]
        for i in range(1, nx):
            y[i] = (y[i] + a * y[i - 1]) / den[i]
        for i in range(nx - 2, -1, -1):
            y[i] -= c[i] * y[i + 1]
        out[j] = y
    return out


def _bilinear(grid, fx, fy):
    """``grid`` (rows, columns) at the fractional indices ``(fx, fy)`` (column, row), clamped."""
    rows, cols = grid.shape
    fx = min(max(fx, 0.0), cols - 1.0)
    fy = min(max(fy, 0.0), rows - 1.0)
    i, j = min(int(fx), cols - 2) if cols > 1 else 0, min(int(fy), rows - 2) if rows > 1 else 0
    ax, ay = fx - i, fy - j
    i1, j1 = min(i + 1, cols - 1), min(j + 1, rows - 1)
    return ((1 - ay) * ((1 - ax) * grid[j, i] + ax * grid[j, i1])
            + ay * ((1 - ax) * grid[j1, i] + ax * grid[j1, i1]))


def streamline_time(field, x, z, t_max=1e9, step=0.05):
    """The kinematic model's travel time from ``(x, z)`` down to the floor along a streamline.

    ``dx/dt = u``, ``dz/dt = -v`` of :meth:`KinematicField.velocity`,
    integrated by the classical Runge-Kutta method with steps that move a
    grain ``step`` of a cell; the time at which z reaches 0 (linear in the
    last step), or ``inf`` if it does not by ``t_max`` (a grain in a corner
    of the floor, where v vanishes).  Returns ``(t, x at the floor)``.
    """
    h0 = step * min(field.dx, field.dy)
    t = 0.0

    def rhs(px, pz):
        u, v = field.velocity(px, pz)
        return u, -v

    while t < t_max:
        u, w = rhs(x, z)
        speed = math.hypot(u, w)
        if speed <= 0.0:
            return math.inf, x
        dt = min(h0 / speed, t_max - t)
        k1 = (u, w)
        k2 = rhs(x + 0.5 * dt * k1[0], z + 0.5 * dt * k1[1])
        k3 = rhs(x + 0.5 * dt * k2[0], z + 0.5 * dt * k2[1])
        k4 = rhs(x + dt * k3[0], z + dt * k3[1])
        nx_ = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        nz = z + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if nz <= 0.0:
            frac = z / (z - nz)
            return t + frac * dt, x + frac * (nx_ - x)
        x, z, t = nx_, nz, t + dt
    return math.inf, x


def open_intervals(is_open):
    """``[(lo, hi)]``: the runs of True in a row of cells (hi exclusive)."""
    edges = np.diff(np.concatenate(([0], np.asarray(is_open, dtype=np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def floored_field(nx, dx, ny, dy, b, krow, centre, width, rate):
    """The kinematic model above a floor that is not flat, its walls as boundaries.

    Column i's floor is its horizontal face ``krow[i]`` (the rows beneath are
    solid: the fill's floor as a staircase of rows).  The outlet's top hat
    (:func:`outlet_fluxes`) leaves through the floor faces of the columns it
    spans, each at its own height.  Marching up the faces as
    :func:`kinematic_field` does, each row's open cells are diffused by one
    implicit step of ``dv/dz = B d^2v/dx^2`` on every run of open cells
    (FiPy's ``Grid1D`` of that run, its ends closed: the floor's flanks are
    walls; FiPy's matrix of the whole row built once and cut to each run's
    length, :meth:`ImplicitMarch.run_of`), a column joining the
    march at its floor face with its share of the outlet (0 outside the
    outlet).  Every section thus carries what the
    outlet's faces beneath it let out, and the fluxes are made divergence
    free per cell to round-off.

    Returns
    -------
    KinematicField
        With ``krow`` kept; ``W`` 0 through solid faces, ``U`` 0 next to them.
    """
    from fipy import Grid1D
    b = check_positive("kinematic_b", b)
    krow = np.asarray(krow, dtype=np.int64)
    W0 = outlet_fluxes(nx, dx, centre, width, rate)
    whole = ImplicitMarch(Grid1D(nx=nx, dx=dx), b, dy)
    cache = {nx: whole}  # run length -> its march (one factorisation each)
    v = np.zeros((ny + 1, nx))
    v[0] = np.where(krow == 0, W0 / dx, 0.0)
    for j in range(1, ny + 1):
        row_open = krow <= j - 1  # the cells of row j - 1 above the floor
        for lo, hi in open_intervals(row_open):
            n = hi - lo
            if n not in cache:
                cache[n] = whole.run_of(n)
            v[j, lo:hi] = cache[n].step(v[j - 1, lo:hi])
        starts = krow == j
        v[j, starts] = W0[starts] / dx
    W = v * dx
    # every section carries what the outlet faces at or beneath it let out, exactly
    for j in range(1, ny + 1):
        below = krow <= j
        want = W0[below].sum()
        inner = krow < j
        got = W[j, inner].sum()
        fixed = W[j, below & ~inner].sum()
        if got > 0:
            W[j, inner] *= (want - fixed) / got
        W[j, ~below] = 0.0
    W[0] = np.where(krow == 0, W0, 0.0)
    U = np.zeros((ny, nx + 1))
    for j in range(ny):
        for lo, hi in open_intervals(krow <= j):
            net = W[j + 1, lo:hi] - W[j, lo:hi]
            U[j, lo + 1:hi] = np.cumsum(net)[:-1]
    field = KinematicField(v, W, U, rate, b, width, centre, dx, dy)
    field.krow = krow
    return field
