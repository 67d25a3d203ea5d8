"""Symbolic derivation of the pendulum models by Lagrange's equations (sympy).

Run once by :mod:`cosim.pendulum.codegen`, which turns the expressions into the committed
numeric kernels; nothing here runs during a simulation.

Every model is a set of point masses whose positions in tank axes (origin at the tank
centre, y left, z up) are functions of the swing angles ``q``. The tank centre moves in the
roll plane with prescribed inertial position ``(Y(t), Z(t))`` and roll angle ``phi(t)``
(ISO: positive right side down, i.e. counter-clockwise about +x seen from behind). The
inertial position of mass i is

    P_i = (Y, Z) + R(phi) r_i(q),   R(phi) = [[cos, -sin], [sin, cos]]

Gravity acts along -Z. ``T = sum 1/2 m_i |dP_i/dt|^2``, ``U = sum m_i g P_iz``,
``d/dt dL/dq' - dL/dq = 0`` gives ``M(q) q'' = f(q, q', Y'', Z'', phi, phi', phi'')``.
Damping is then added to the angular acceleration, ``q_i'' -= c_i q_i'`` (c in 1/s, as
DESIGN section 4 fixes the seed's eqs. 10-11).

Hardening (an amplitude-dependent frequency, default off): with ``G = (Gy, Gz)`` the
centre's specific force in tank axes (its acceleration plus g upward; (0, g) at rest) and
``W(q) = sum m_i G . r_i(q)`` the swinging masses' potential in it, the generalized force
``h = kh (W - W_min) / (|G| S) dW/dq`` is taken off ``f``. ``W_min`` is the least ``W`` over
all ``q`` (closed form per model), ``S`` a mass times length of the model (``m1 L`` for the SP),
so that ``(W - W_min) / (|G| S)`` is ``1 - cos(swing from rest)`` for the SP: for a steady
``G`` the model keeps an energy, ``W + kh (W - W_min)^2 / (2 |G| S)``, its rest position
(``h`` vanishes where ``dW/dq`` does) and its small-swing frequencies, and its frequency
rises with the swing: by ``omega^2 (1 + (3 kh - 1) A^2 / 8)`` for an SP swinging by ``A``
(the ``-1`` is the pendulum's own softening). The CFD's free sloshing stiffens so: its
frequency rises with amplitude (+10-14 % at 5 m/s^2 steps at 50 %, ``data/README.md``), more
than a pendulum's tilted gravity gives.

Loads of the liquid ON the tank (seed eqs. 12-14 in ISO signs), in rolled tank
(trailer-body) axes, moment about the tank centre:

    F_i = -m_i (a_i + g e_Z)  expressed in tank axes,  Fy = sum F_iy,  Fz = sum F_iz,
    Mx = sum (r_iy F_iz - r_iz F_iy) - I0 phi''   with r_i the position in tank axes

(the seed's eq. 14 has the opposite sign; Mx about the x axis is the same in either frame).
The fixed mass m0 at (0, z0) with roll inertia I0 is the liquid that does not slosh.

Inputs order (the kernels' ``u`` vector): ``[Y'', Z'', phi, phi', phi'']``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

INPUT_NAMES: tuple[str, ...] = ("ay_mps2", "az_mps2", "roll_rad", "roll_rate_radps", "roll_acc_radps2")
"""Names of the components of the input vector u (tank-centre kinematics)."""


@dataclass(frozen=True)
class ModelSpec:
    """A pendulum model as point masses in tank axes.

    Attributes:
        name: kernel name (``sp``, ``tp``, ``dmtp``, ``tpsp``).
        params: parameter symbol names in kernel order (``g_mps2`` always last).
        dofs: names of the swing angles.
        dampings: name of the linear damping parameter of each swing angle [1/s].
        masses: (mass parameter name, (y expr, z expr)) for each swinging mass.
        quadratic_dampings: name of the quadratic damping parameter of each swing angle [1/rad]:
            ``q'' -= (c + d |q'|) q'`` (a damping ratio growing with amplitude, see
            :mod:`cosim.pendulum.params`).
        breaking: (gain [1/rad], onset rate [rad/s]) parameter names of each swing angle's
            breaking damping: ``q'' -= kb max(0, |q'| - wb) q'`` on top (quadratic damping that
            sets in above the onset rate, see :mod:`cosim.pendulum.params`).
        hardening: (parameter name [1/rad^2], W_min, S) of the hardening force (module
            docstring), W_min and S as expressions of the parameters and of the symbols
            ``Gy``, ``Gz`` (the specific force in tank axes) and ``Gn`` (its magnitude); None:
            the model has none.
        memory: names of the memory damping's parameters: a gain [s] per swing angle, then the
            onset rate [rad/s] and the time constant [s]. Each swing angle's linear damping
            rises by ``gain x e`` with ``e`` its breaking intensity, a state the stepper keeps
            (:class:`cosim.pendulum.kernels.Stepper`, not the generated kernels: they read the
            damping as it stands).
    """

    name: str
    params: tuple[str, ...]
    dofs: tuple[str, ...]
    dampings: tuple[str, ...]
    masses: tuple[tuple[str, tuple[sp.Expr, sp.Expr]], ...]
    quadratic_dampings: tuple[str, ...] = ()
    breaking: tuple[tuple[str, str], ...] = ()
    hardening: tuple[str, sp.Expr, sp.Expr] | None = None
    memory: tuple[str, ...] = ()


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def model_specs() -> dict[str, ModelSpec]:
    """The four pendulum models of the seed, section 3 (with the eq. 3 sign fixed)."""
    th1, th2 = _sym("theta1"), _sym("theta2")
    L, H = _sym("L_m"), _sym("H_m")
    ap, bp, zc, r = _sym("ap_m"), _sym("bp_m"), _sym("zc_m"), _sym("r_m")
    L2, H2 = _sym("L2_m"), _sym("H2_m")
    fixed = ("m0_kg", "z0_m", "I0_kgm2")
    # single pendulum: hinge at (0, H), length L
    sp_pos = (L * sp.sin(th1), H - L * sp.cos(th1))
    # trammel: mass on the ellipse of semi-axes (ap, bp) centred at (0, zc)
    tp_pos = (ap * sp.sin(th1), zc - bp * sp.cos(th1))
    # DMTP: m2 hangs from the trammel mass by a rod r at angle theta1 + theta2 to tank axes
    dm2_pos = (tp_pos[0] + r * sp.sin(th1 + th2), tp_pos[1] - r * sp.cos(th1 + th2))
    # TPSP: parallel trammel (theta1) and single pendulum (theta2) hinged at (0, H2)
    sp2_pos = (L2 * sp.sin(th2), H2 - L2 * sp.cos(th2))
    one, two = ("d1_1prad",), ("d1_1prad", "d2_1prad")  # quadratic dampings
    brk1 = (("kb1_1prad", "wb1_radps"),)  # breaking dampings
    brk2 = brk1 + (("kb2_1prad", "wb2_radps"),)
    b1, b2 = tuple(n for pair in brk1 for n in pair), tuple(n for pair in brk2 for n in pair)
    m1, m2 = _sym("m1_kg"), _sym("m2_kg")
    Gy, Gz, G = _sym("Gy"), _sym("Gz"), _sym("Gn")
    # least potential in G (Gz > 0): A sin + B cos >= -sqrt(A^2 + B^2); each free angle hangs along G
    tram = Gz * zc - sp.sqrt((Gy * ap) ** 2 + (Gz * bp) ** 2)
    sp_min = Gz * H - G * L
    kh = "kh_1prad2"
    mem1, mem2 = ("km1_s", "wm_radps", "tm_s"), ("km1_s", "km2_s", "wm_radps", "tm_s")  # memory dampings
    return {
        "sp": ModelSpec("sp", fixed + ("m1_kg", "L_m", "H_m", "c1_1ps", *one, *b1, kh, *mem1, "g_mps2"),
                        ("theta1",), ("c1_1ps",), (("m1_kg", sp_pos),), one, brk1, (kh, m1 * sp_min, m1 * L), mem1),
        "tp": ModelSpec("tp", fixed + ("m1_kg", "ap_m", "bp_m", "zc_m", "c1_1ps", *one, *b1, kh, *mem1, "g_mps2"),
                        ("theta1",), ("c1_1ps",), (("m1_kg", tp_pos),), one, brk1, (kh, m1 * tram, m1 * bp), mem1),
        "dmtp": ModelSpec("dmtp",
                          fixed + ("m1_kg", "m2_kg", "ap_m", "bp_m", "zc_m", "r_m", "c1_1ps", "c2_1ps", *two, *b2,
                                   kh, *mem2, "g_mps2"),
                          ("theta1", "theta2"), ("c1_1ps", "c2_1ps"),
                          (("m1_kg", tp_pos), ("m2_kg", dm2_pos)), two, brk2,
                          (kh, (m1 + m2) * tram - m2 * r * G, (m1 + m2) * bp + m2 * r), mem2),
        "tpsp": ModelSpec("tpsp",
                          fixed + ("m1_kg", "m2_kg", "ap_m", "bp_m", "zc_m", "L2_m", "H2_m", "c1_1ps", "c2_1ps", *two,
                                   *b2, kh, *mem2, "g_mps2"),
                          ("theta1", "theta2"), ("c1_1ps", "c2_1ps"),
                          (("m1_kg", tp_pos), ("m2_kg", sp2_pos)), two, brk2,
                          (kh, m1 * tram + m2 * (Gz * H2 - G * L2), m1 * bp + m2 * L2), mem2),
    }


@dataclass(frozen=True)
class Derived:
    """Expressions of one model, in plain symbols ready for code generation.

    Symbols: parameters by name, ``theta<i>``, ``dtheta<i>`` (rates), ``ddtheta<i>``
    (accelerations), inputs ``ay, az, phi, dphi, ddphi``.

    Attributes:
        mass_matrix: M(q) (n x n, symmetric).
        rhs: f(q, q', u) (n), so that M q'' = f - hardening before damping.
        hardening: the hardening force h(q, u) (n; zeros when the model has none).
        loads: (Fy, Fz, Mx) as functions of q, q', q'', u, in tank axes, about the centre.
        energy: kinetic + potential energy with the tank held still at roll ``phi``
            (Y' = Z' = phi' = 0), potential referred to the tank centre height, without the
            hardening's.
        hardening_energy: the hardening's potential, ``kh (W - W_min)^2 / (2 |G| S)``, tank
            still at roll ``phi`` (0 when the model has none).
        mass_positions: positions of the swinging masses in tank axes, (y, z) each.
    """

    spec: ModelSpec
    mass_matrix: sp.Matrix
    rhs: sp.Matrix
    loads: tuple[sp.Expr, sp.Expr, sp.Expr]
    energy: sp.Expr
    mass_positions: tuple[tuple[sp.Expr, sp.Expr], ...]
    hardening: sp.Matrix
    hardening_energy: sp.Expr


@dataclass(frozen=True)
class _Motion:
    """The swinging masses of a model as functions of time, and the map back to plain symbols.

    Attributes:
        t: time; phi_t: the roll angle phi(t); q_t: the swing angles q_i(t), q: as plain
            symbols; dphi_t: phi'(t).
        bodies: (mass symbol, r_y(t), r_z(t), w_y(t), w_z(t)) per swinging mass: position in tank
            axes and w = r' + phi' J r, the velocity relative to the centre in tank axes.
        lagrangian: T - U.
        plain: time derivatives -> plain symbols (``dtheta1``, ``ay``, ...).
    """

    t: sp.Symbol
    phi_t: sp.Expr
    q_t: list[sp.Expr]
    q: list[sp.Symbol]
    dphi_t: sp.Expr
    bodies: list[tuple[sp.Symbol, sp.Expr, sp.Expr, sp.Expr, sp.Expr]]
    lagrangian: sp.Expr
    plain: dict[sp.Expr, sp.Expr]

    def to_plain(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` in plain symbols (derivatives, then the angles, then phi)."""
        expr = expr.subs(self.plain)
        expr = expr.subs({qt: q for qt, q in zip(self.q_t, self.q, strict=True)})
        return expr.subs({self.phi_t: _sym("phi")})


def _motion(spec: ModelSpec) -> _Motion:
    """The Lagrangian of ``spec``'s masses in the moving, rolling tank (module docstring)."""
    t = sp.Symbol("t", real=True)
    Yf, Zf, phif = (sp.Function(n, real=True)(t) for n in ("Y", "Z", "phi"))
    qf = [sp.Function(n, real=True)(t) for n in spec.dofs]
    qs = [_sym(n) for n in spec.dofs]
    g = _sym("g_mps2")
    c, s = sp.cos(phif), sp.sin(phif)

    to_time = {q: qt for q, qt in zip(qs, qf, strict=True)}
    dY, dZ = sp.diff(Yf, t), sp.diff(Zf, t)
    dphi_t = sp.diff(phif, t)
    bodies = []
    for mname, (ry, rz) in spec.masses:
        ry_t, rz_t = ry.subs(to_time), rz.subs(to_time)
        wy = sp.diff(ry_t, t) - dphi_t * rz_t
        wz = sp.diff(rz_t, t) + dphi_t * ry_t
        bodies.append((_sym(mname), ry_t, rz_t, wy, wz))

    # |V + R w|^2 = |V|^2 + 2 V.(R w) + |w|^2: keeps phi out of the pure-rotation terms
    T = sp.Integer(0)
    U = sp.Integer(0)
    for m, ry, rz, wy, wz in bodies:
        vdotrw = dY * (c * wy - s * wz) + dZ * (s * wy + c * wz)
        T += m * (dY**2 + dZ**2 + 2 * vdotrw + wy**2 + wz**2) / 2
        U += m * g * (Zf + s * ry + c * rz)

    # plain symbols for every time derivative, highest order first
    plain: dict[sp.Expr, sp.Expr] = {}
    for qt, name in zip(qf, spec.dofs, strict=True):
        plain[sp.diff(qt, t, 2)] = _sym("dd" + name)
        plain[sp.diff(qt, t)] = _sym("d" + name)
    plain[sp.diff(Yf, t, 2)] = _sym("ay")
    plain[sp.diff(Zf, t, 2)] = _sym("az")
    plain[sp.diff(phif, t, 2)] = _sym("ddphi")
    plain[sp.diff(phif, t)] = _sym("dphi")
    return _Motion(t, phif, qf, qs, dphi_t, bodies, T - U, plain)


def _equations(spec: ModelSpec, mo: _Motion) -> tuple[sp.Matrix, sp.Matrix]:
    """(M, f) of ``M q'' = f`` from Lagrange's equations."""
    eoms = []
    for qt in mo.q_t:
        dqt = sp.diff(qt, mo.t)
        eom = sp.diff(sp.diff(mo.lagrangian, dqt), mo.t) - sp.diff(mo.lagrangian, qt)
        eoms.append(sp.expand(mo.to_plain(eom)))
    ddq = [_sym("dd" + n) for n in spec.dofs]
    n = len(ddq)
    M = sp.zeros(n, n)
    for i, eom in enumerate(eoms):
        for j in range(n):
            M[i, j] = sp.trigsimp(sp.factor_terms(eom.coeff(ddq[j])))
    rhs = sp.zeros(n, 1)
    for i, eom in enumerate(eoms):
        rest = sp.expand(eom.subs({dd: 0 for dd in ddq}))  # the EOM is linear in q''
        # Y', Z' must cancel (Galilean invariance): a check on the derivation itself
        assert not rest.has(sp.Derivative), f"{spec.name}: unreduced derivative in EOM"
        rhs[i] = sp.factor_terms(-rest)
    return M, rhs


def _loads(mo: _Motion, G: tuple[sp.Expr, sp.Expr]) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(Fy, Fz, Mx) on the tank in tank axes, with ``G`` the specific force of the centre there."""
    t, dphi_t, phif = mo.t, mo.dphi_t, mo.phi_t
    Fy = sp.Integer(0)
    Fz = sp.Integer(0)
    Mx = -_sym("I0_kgm2") * _sym("ddphi")
    all_bodies = [(_sym("m0_kg"), sp.Integer(0), _sym("z0_m"))] + [(m, ry, rz) for m, ry, rz, _, _ in mo.bodies]
    for m, ry, rz in all_bodies:
        # relative acceleration in the rotating frame: r'' + 2 phi' J r' + phi'' J r - phi'^2 r
        dry, drz = sp.diff(ry, t), sp.diff(rz, t)
        ky = sp.diff(ry, t, 2) - 2 * dphi_t * drz - sp.diff(phif, t, 2) * rz - dphi_t**2 * ry
        kz = sp.diff(rz, t, 2) + 2 * dphi_t * dry + sp.diff(phif, t, 2) * ry - dphi_t**2 * rz
        fy = -m * (G[0] + mo.to_plain(ky))
        fz = -m * (G[1] + mo.to_plain(kz))
        Fy += fy
        Fz += fz
        Mx += mo.to_plain(ry) * fz - mo.to_plain(rz) * fy
    return Fy, Fz, Mx  # left unexpanded: per-mass structure keeps the generated code short


def derive(spec: ModelSpec) -> Derived:
    """Derive the equations of motion, loads and energy of ``spec`` by Lagrange."""
    mo = _motion(spec)
    M, rhs = _equations(spec, mo)
    ay, az, phi, g = _sym("ay"), _sym("az"), _sym("phi"), _sym("g_mps2")
    # the centre's specific force in rolled tank (trailer-body) axes: R(-phi) (A + g e_z)
    G = (ay * sp.cos(phi) + (az + g) * sp.sin(phi), -ay * sp.sin(phi) + (az + g) * sp.cos(phi))
    energy = sp.Integer(0)
    for m, ry, rz, _, _ in mo.bodies:
        vy, vz = mo.to_plain(sp.diff(ry, mo.t)), mo.to_plain(sp.diff(rz, mo.t))
        energy += m * (vy**2 + vz**2) / 2 + m * g * (sp.sin(phi) * mo.to_plain(ry) + sp.cos(phi) * mo.to_plain(rz))
    positions = tuple((mo.to_plain(ry), mo.to_plain(rz)) for _, ry, rz, _, _ in mo.bodies)
    h, Eh = _hardening(spec, mo.q, positions, G, (g * sp.sin(phi), g * sp.cos(phi)))
    return Derived(spec, M, rhs, _loads(mo, G), sp.expand(energy), positions, h, Eh)


def _hardening(spec: ModelSpec, qs: list[sp.Symbol], positions: tuple[tuple[sp.Expr, sp.Expr], ...],
               G: tuple[sp.Expr, sp.Expr], G_still: tuple[sp.Expr, sp.Expr]) -> tuple[sp.Matrix, sp.Expr]:
    """The hardening force h (n) in the effective gravity ``G`` and its potential with the tank
    still (gravity ``G_still`` in tank axes), see the module docstring."""
    if spec.hardening is None:
        return sp.zeros(len(qs), 1), sp.Integer(0)
    name, w_min, S = spec.hardening
    kh, Gy, Gz, Gn = _sym(name), _sym("Gy"), _sym("Gz"), _sym("Gn")
    masses = [_sym(m) for m, _ in spec.masses]
    W = sum((m * (Gy * y + Gz * z) for m, (y, z) in zip(masses, positions, strict=True)), sp.Integer(0))
    excess = (W - w_min) / (Gn * S)  # 1 - cos(swing) for the SP
    on_G = {Gy: G[0], Gz: G[1], Gn: sp.sqrt(G[0] ** 2 + G[1] ** 2)}
    h = sp.Matrix([kh * excess.subs(on_G) * sp.diff(W, q).subs(on_G) for q in qs])
    still = {Gy: G_still[0], Gz: G_still[1], Gn: _sym("g_mps2")}
    return h, (kh * excess * (W - w_min) / 2).subs(still)


def linearise_sp() -> tuple[sp.Expr, dict[str, sp.Expr]]:
    """First-order Taylor expansion of the undamped SP about rest (theta = phi = u = 0).

    Returns the linear acceleration ``theta'' = k_th theta + k_ay Y'' + k_phi phi + k_ddphi phi''``
    and its coefficients by name, derived from the nonlinear SP equation (not hand-written).
    """
    d = derive(model_specs()["sp"])
    th, dth = _sym("theta1"), _sym("dtheta1")
    ay, az, phi, dphi, ddphi = (_sym(n) for n in ("ay", "az", "phi", "dphi", "ddphi"))
    acc = d.rhs[0] / d.mass_matrix[0, 0]
    zero = {th: 0, dth: 0, ay: 0, az: 0, phi: 0, dphi: 0, ddphi: 0}
    coeffs = {}
    lin = sp.Integer(0)
    for name, var in (("theta", th), ("dtheta", dth), ("ay", ay), ("az", az),
                      ("phi", phi), ("dphi", dphi), ("ddphi", ddphi)):
        k = sp.simplify(sp.diff(acc, var).subs(zero))
        coeffs[name] = k
        lin += k * var
    assert sp.simplify(acc.subs(zero)) == 0
    return sp.simplify(lin), coeffs
