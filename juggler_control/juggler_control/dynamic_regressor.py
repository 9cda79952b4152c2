"""The arm's dynamics as linear in its parameters: tau = Y(q, qd, qdd) theta. No ROS imports.

Rigid-body dynamics are linear in each link's ten *standard parameters* (Atkeson, An & Hollerbach
1986), written in the link's own frame F_i:

    phi_i = [m, m cx, m cy, m cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]

with the inertia taken about the *joint frame's origin* (not the com): I_o = I_c + m (|c|^2 1 - c
c^T). Newton-Euler about the joint origin is then linear in phi_i:

    f_i = m a_o + omega_dot x h + omega x (omega x h)                     (h = R m c, world)
    n_i = I_o omega_dot + omega x (I_o omega) + h x a_o                   (about o_i, world)

so :func:`rnea` (vectorised over samples) evaluated with unit parameter vectors gives the columns of
the regressor Y: no symbolic algebra, any :class:`~juggler_description.serial_chain.SerialChain`.
Friction adds per active joint a viscous column qd_i and a Coulomb column sign(qd_i).

The Slotine-Li regressor Y(q, qd, v, a) theta = M a + C(q, qd) v + g (with the Christoffel C, so
M_dot - 2C is skew) follows from the same RNEA by polarisation: the Christoffel form is symmetric,
C(q, x) y = C(q, y) x, so C(q, qd) v = (c(qd + v) - c(qd) - c(v)) / 2 with c(x) = C(q, x) x.
"""

from __future__ import annotations

import numpy as np

from juggler_control.impact_model import GRAVITY
from juggler_description.serial_chain import RigidBody, SerialChain

Array = np.ndarray

#: Names of the ten standard parameters of one link, in order (units: kg, kg m, kg m^2).
LINK_PARAMETER_NAMES = ('m', 'mcx', 'mcy', 'mcz', 'Ixx', 'Iyy', 'Izz', 'Ixy', 'Ixz', 'Iyz')
PARAMETERS_PER_LINK = len(LINK_PARAMETER_NAMES)


def link_parameters(body: RigidBody) -> Array:
    """phi = [m, m c, I_o (xx yy zz xy xz yz)] of a body given by mass, com and inertia about the
    com."""
    m, c = float(body.mass), np.asarray(body.com, dtype=float)
    i_o = np.asarray(body.inertia, dtype=float) + m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    return np.array([m, *(m * c), i_o[0, 0], i_o[1, 1], i_o[2, 2], i_o[0, 1], i_o[0, 2], i_o[1, 2]])


def inertia_matrix(phi: Array) -> Array:
    """The symmetric 3x3 inertia I_o from the last six entries of phi."""
    ixx, iyy, izz, ixy, ixz, iyz = phi[4:10]
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def body_from_parameters(phi: Array) -> RigidBody:
    """The RigidBody (mass, com, inertia about the com) with standard parameters phi (needs m >
    0)."""
    m = float(phi[0])
    if not m > 0.0:
        raise ValueError(f'a body needs a positive mass, got m = {m}')
    c = np.asarray(phi[1:4], dtype=float) / m
    i_c = inertia_matrix(phi) - m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    return RigidBody(m, c, i_c)


def chain_parameters(chain: SerialChain) -> Array:
    """All links' standard parameters stacked: (10 n_links,)."""
    return np.concatenate([link_parameters(j.link) for j in chain.joints])


def parameter_names(chain: SerialChain) -> list[str]:
    """'joint2.mcx' etc. for every entry of :func:`chain_parameters`."""
    return [f'{j.name}.{p}' for j in chain.joints for p in LINK_PARAMETER_NAMES]


def _batched_rotation(axis: Array, angles: Array) -> Array:
    """Rodrigues for a fixed unit axis and N angles: (N, 3, 3)."""
    k = np.asarray(axis, dtype=float)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def _cross(a: Array, b: Array) -> Array:
    """Row-wise a x b of (N, 3) arrays (np.cross costs ~10x this in axis bookkeeping)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _matvec(r: Array, v: Array) -> Array:
    return np.einsum('nij,nj->ni', r, v)


def _rows(x: Array, n_active: int, name: str) -> Array:
    x = np.atleast_2d(np.asarray(x, dtype=float))
    if x.shape[1] != n_active:
        raise ValueError(f'{name} needs {n_active} columns (active joints), got shape {x.shape}')
    return x


class ChainKinematics:
    """Per-sample world rotations, origins and axes of every joint frame (N samples, batched)."""

    def __init__(self, chain: SerialChain, q: Array) -> None:
        q = _rows(q, chain.dof, 'q')
        n = q.shape[0]
        full = np.tile(chain.full_angles(np.zeros(chain.dof)), (n, 1))
        full[:, list(chain.active)] = q
        r, p = np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3))
        self.rotations, self.origins, self.axes = [], [], []
        for i, joint in enumerate(chain.joints):
            p = p + r @ np.asarray(joint.offset, dtype=float)
            r = r @ _batched_rotation(joint.axis, full[:, i])
            self.rotations.append(r)
            self.origins.append(p)
            self.axes.append(r @ np.asarray(joint.axis, dtype=float))
        self.chain = chain
        self.samples = n


def rnea(
    kin: ChainKinematics, theta: Array, qd: Array, qdd: Array, gravity: float = GRAVITY
) -> Array:
    """tau (N, dof) = M qdd + C qd + g for standard parameters theta (10 n_links,), batched.

    Linear in theta (any real vector, not only physical ones), which is what :func:`regressor` uses.
    Gravity is an upward acceleration of the base; ``gravity=0`` drops g(q).
    """
    chain = kin.chain
    qd, qdd = _rows(qd, chain.dof, 'qd'), _rows(qdd, chain.dof, 'qdd')
    n = kin.samples
    rates, accs = np.zeros((n, len(chain.joints))), np.zeros((n, len(chain.joints)))
    rates[:, list(chain.active)] = qd
    accs[:, list(chain.active)] = qdd
    phi = np.asarray(theta, dtype=float).reshape(len(chain.joints), PARAMETERS_PER_LINK)
    omega, omega_dot = np.zeros((n, 3)), np.zeros((n, 3))
    acc = np.zeros((n, 3))
    acc[:, 2] = gravity
    prev = np.zeros((n, 3))
    forces, moments = [], []
    for i in range(len(chain.joints)):
        o, z, r = kin.origins[i], kin.axes[i], kin.rotations[i]
        d = o - prev
        acc = acc + _cross(omega_dot, d) + _cross(omega, _cross(omega, d))
        omega_dot = omega_dot + z * accs[:, i:i + 1] + _cross(omega, z * rates[:, i:i + 1])
        omega = omega + z * rates[:, i:i + 1]
        h = r @ phi[i, 1:4]
        inertia = r @ inertia_matrix(phi[i]) @ np.transpose(r, (0, 2, 1))
        forces.append(phi[i, 0] * acc + _cross(omega_dot, h) + _cross(omega, _cross(omega, h)))
        moments.append(_matvec(inertia, omega_dot) + _cross(omega, _matvec(inertia, omega))
                       + _cross(h, acc))
        prev = o
    tau = np.zeros((n, len(chain.joints)))
    f_out, n_out, o_out = np.zeros((n, 3)), np.zeros((n, 3)), kin.origins[-1]
    for i in reversed(range(len(chain.joints))):
        n_out = moments[i] + n_out + _cross(o_out - kin.origins[i], f_out)
        f_out = forces[i] + f_out
        o_out = kin.origins[i]
        tau[:, i] = np.einsum('ni,ni->n', kin.axes[i], n_out)
    return tau[:, list(chain.active)]


def _link_motion(kin: ChainKinematics, qd: Array, qdd: Array, gravity: float | Array
                 ) -> tuple[list[Array], list[Array], list[Array]]:
    """Forward Newton-Euler pass, independent of the parameters: omega, omega_dot and the origin's
    acceleration (gravity, a scalar or one per sample, as an upward base acceleration) of every
    link, each (N, 3)."""
    chain = kin.chain
    n = kin.samples
    rates, accs = np.zeros((n, len(chain.joints))), np.zeros((n, len(chain.joints)))
    rates[:, list(chain.active)] = _rows(qd, chain.dof, 'qd')
    accs[:, list(chain.active)] = _rows(qdd, chain.dof, 'qdd')
    omega, omega_dot, acc, prev = (
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
    )
    acc[:, 2] = gravity
    omegas, omega_dots, accels = [], [], []
    for i in range(len(chain.joints)):
        d = kin.origins[i] - prev
        acc = acc + _cross(omega_dot, d) + _cross(omega, _cross(omega, d))
        z = kin.axes[i]
        omega_dot = omega_dot + z * accs[:, i:i + 1] + _cross(omega, z * rates[:, i:i + 1])
        omega = omega + z * rates[:, i:i + 1]
        omegas.append(omega)
        omega_dots.append(omega_dot)
        accels.append(acc)
        prev = kin.origins[i]
    return omegas, omega_dots, accels


#: Index pairs (k, l) of Ixx, Iyy, Izz, Ixy, Ixz, Iyz.
_INERTIA_INDEX = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def rigid_body_regressor(
    chain: SerialChain,
    q: Array,
    qd: Array,
    qdd: Array,
    gravity: float | Array = GRAVITY,
    kin: ChainKinematics | None = None,
) -> Array:
    """Y (N, dof, 10 n_links) with tau[k] = Y[k] theta (no friction).

    Column by column this is :func:`rnea` with a unit parameter vector (a test checks it); written
    out per link so that the parameter-free forward pass runs once: link i's force f and moment n
    about o_i (linear in its phi_i) reach joint j <= i as tau_j = z_j . (n + (o_i - o_j) x f).
    """
    kin = ChainKinematics(chain, q) if kin is None else kin
    omegas, omega_dots, accels = _link_motion(kin, qd, qdd, gravity)
    n, links = kin.samples, len(chain.joints)
    active = list(chain.active)
    y = np.zeros((n, len(active), PARAMETERS_PER_LINK * links))
    for i in range(links):
        r, w, wd, a = kin.rotations[i], omegas[i], omega_dots[i], accels[i]
        force = np.zeros((n, 3, PARAMETERS_PER_LINK))
        moment = np.zeros((n, 3, PARAMETERS_PER_LINK))
        force[:, :, 0] = a
        for k in range(3):
            h = r[:, :, k]
            force[:, :, 1 + k] = _cross(wd, h) + _cross(w, _cross(w, h))
            moment[:, :, 1 + k] = _cross(h, a)
        # Unit inertia E_kl = e_k e_l^T + e_l e_k^T (halved for k = l) in world: with r_k the link's
        # axes, E v = r_k (r_l . v) + r_l (r_k . v); no 3x3 products per sample.
        axes = [r[:, :, k] for k in range(3)]
        dots_wd = [np.einsum('ni,ni->n', ax, wd)[:, None] for ax in axes]
        dots_w = [np.einsum('ni,ni->n', ax, w)[:, None] for ax in axes]
        for col, (k, l) in enumerate(_INERTIA_INDEX):
            if k == l:
                i_wd, i_w = axes[k] * dots_wd[k], axes[k] * dots_w[k]
            else:
                i_wd = axes[k] * dots_wd[l] + axes[l] * dots_wd[k]
                i_w = axes[k] * dots_w[l] + axes[l] * dots_w[k]
            moment[:, :, 4 + col] = i_wd + _cross(w, i_w)
        cols = slice(PARAMETERS_PER_LINK * i, PARAMETERS_PER_LINK * (i + 1))
        for col, j in enumerate(active):
            if j > i:
                break
            z = kin.axes[j]
            lever = _cross(z, kin.origins[i] - kin.origins[j])
            y[:, col, cols] = np.einsum("ni,nik->nk", z, moment) + np.einsum(
                "ni,nik->nk", lever, force
            )
    return y


def friction_regressor(qd: Array) -> Array:
    """(N, dof, 2 dof): viscous columns qd_i, then Coulomb columns sign(qd_i), each on its own
    joint."""
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    n, dof = qd.shape
    y = np.zeros((n, dof, 2 * dof))
    idx = np.arange(dof)
    y[:, idx, idx] = qd
    y[:, idx, dof + idx] = np.sign(qd)
    return y


def regressor(
    chain: SerialChain, q: Array, qd: Array, qdd: Array, gravity: float = GRAVITY
) -> Array:
    """[rigid body | friction]: (N, dof, 10 n_links + 2 dof), parameters theta then [D; Fc]."""
    return np.concatenate(
        [rigid_body_regressor(chain, q, qd, qdd, gravity), friction_regressor(qd)], axis=-1
    )


def slotine_li_regressor(chain: SerialChain, q: Array, qd: Array, v: Array, a: Array,
                         gravity: float = GRAVITY) -> Array:
    """Y with Y theta = M(q) a + C(q, qd) v + g(q) (Christoffel C) + D v + Fc sign(v): (N, dof, p).

    One batched regressor call on four stacked copies of the samples: (0, a) with gravity, then
    (qd + v, 0), (qd, 0) and (v, 0) without, combined by the polarisation in the module docstring.
    """
    q, qd, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, v, a))
    n = q.shape[0]
    zero = np.zeros_like(qd)
    g = np.zeros(4 * n)
    g[:n] = gravity
    y = rigid_body_regressor(chain, np.tile(q, (4, 1)), np.concatenate([zero, qd + v, qd, v]),
                             np.concatenate([a, zero, zero, zero]), g)
    y0, y_sum, y_qd, y_v = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
    return np.concatenate([y0 + 0.5 * (y_sum - y_qd - y_v), friction_regressor(v)], axis=-1)


__all__ = [
    'LINK_PARAMETER_NAMES',
    'PARAMETERS_PER_LINK',
    'ChainKinematics',
    'body_from_parameters',
    'chain_parameters',
    'friction_regressor',
    'inertia_matrix',
    'link_parameters',
    'parameter_names',
    'regressor',
    'rigid_body_regressor',
    'rnea',
    'slotine_li_regressor',
]
