"""Wall-juggling law of Nakashima, Kobayashi & Hayakawa (eqs. 7, 11-29), plus a height loop. No ROS.

World = Sigma_B (z up), wall parallel to (y, z) at x = l, racket-normal angles (theta_Rx, theta_Ry)
as defined in ``wall_arm_kinematics`` (n = (-tan theta_Ry, tan theta_Rx, 1) / norm). A hit is the
ball centre crossing the hitting plane z = p_h (eq. 11 makes the racket meet it there).

What was fixed against the OCR (each re-derived in the docstrings and checked in the tests):

- eq. (7): E = diag(1, 1, -e), not diag(0, 0, -e) (Assumption 2 keeps the tangential velocity).
- eq. (16) drops the constant term: v'_bx v'_bz ~ P_bar + B [dtheta; dk]. With it, (22) is no
  fixed-point condition: the fixed point is x_bd exactly when the linearisation point is the
  *equilibrium orientation* theta_eq solving P(theta_eq) = P_eq := g (1 + e_w)(l - x_bd) / (2 e_w)
  for the incoming velocity (eq. 15 with x[i+1] = x[i] = x_bd). The paper's theta_Ry_bar = -15 deg
  is the Newton start for theta_eq. Then (23) is a gain choice: it puts the closed-loop multiplier
  of (20) at a = -e_w + 2 e_w b1 k_x / g = (1 + e_w)(l / x_bd - 1), and |a| < 1 is exactly eq. (24).
- eq. (25)/(26): as printed, (26) with k_yp, k_ytheta > 0 destabilises (25) (trace > 2). With
  theta_Rx > 0 tilting the face toward +y (our definition), (25)'s input column is +[4 v0^2/g; 2]
  and the printed law (26) stabilises; re-derived from specular reflection in the (y, z) plane.
- eq. (27): v_bz[i]^2 = v_bz^2 + 2 g (z - p_h) (energy; the print lost the 2). It is a speed: the
  velocity at the hit is -v_hat_bz.
- eq. (28): v_bx[i] at the hit is -e_w v_bx(t) while the wall is still ahead (the text says
v_bx(t));
  the wall branch applies only if the ball reaches the wall before it falls to p_h (T_w < T).
- the wall is met by the ball centre at x = l - ball_radius (the paper's point ball: radius 0).

Height loop (the paper's future work): k_h is the second input of (16)-(17). Per hit, (theta_Ry,
k_h) solve [v'x v'z, v'z] = [P_eq - b1 k_x (x - x_bd), sqrt(2 g (h_apex - p_h))] by 2-D Newton on
eq. (14) with the Jacobian [B; dv'z/d(theta, k)]: the x loop keeps the paper's multiplier a while
the next apex is set to h_apex (deadbeat). With ``apex_height=None`` k_h stays k_h_bar (the paper's
law).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from juggler_control.impact_model import GRAVITY, impact_velocity
from juggler_description.wall_arm_kinematics import normal_from_angles
from juggler_interfaces.ballistics import apex_height

Array = np.ndarray


class Unreachable(ValueError):
    """No racket orientation / k_h sends the ball where the law asks (too slow, too far)."""


@dataclass(frozen=True)
class WallLawParams:
    """Paper values (sec. 5) as defaults; ``apex_height`` switches the height loop (ours) on."""

    x_bd: float = 0.65                      # target hit point (m)
    y_bd: float = -0.25
    p_h: float = 0.35                       # hitting plane height
    k_yp: float = 15.0 * math.pi / 180.0    # eq. (26) gains (rad / m, rad / rad)
    k_ytheta: float = 0.625
    k_h: float = 0.2  # k_h_bar of eq. (11), and the Newton start of the height loop
    theta_ry_bar: float = math.radians(-15.0)
    e: float = 0.84                         # ball-racket restitution
    e_w: float = 0.91                       # ball-wall restitution
    l: float = 0.9                          # wall distance
    ball_radius: float = 0.0  # the ball centre meets the wall at l - ball_radius
    wall_start_apex: float = 0.75  # start the wall phase once an apex exceeds this (sec. 5)
    apex_height: float | None = 0.80        # height loop target; None = constant k_h (the paper)
    k_h_min: float = 0.0                    # 0 < k_h < 1 (sec. 4.2)
    k_h_max: float = 0.95
    theta_limit: float = math.radians(45.0)
    gravity: float = GRAVITY

    @property
    def wall_x(self) -> float:
        return self.l - self.ball_radius


PAPER = WallLawParams(apex_height=None)


@dataclass(frozen=True)
class HitPrediction:
    """Eqs. (27)-(29): the coming hit as seen from the ball state now."""

    time: float            # T: from now to the hit
    position: Array        # (x_hat_b[i], y_hat_b[i], p_h)
    velocity: Array        # ball velocity just before the hit (z component -v_hat_bz)
    wall_ahead: bool       # the wall rebound is still to come

    @property
    def theta_b(self) -> float:
        """Incident angle theta_b[i] = atan(v_by / v_hat_bz) (sec. 4.4)."""
        return math.atan2(self.velocity[1], -self.velocity[2])


@dataclass(frozen=True)
class HitCommand:
    """What the racket does at the coming hit: orientation (eqs. 19, 26) and mirror gain k_h (eq.
    11)."""

    theta_rx: float
    theta_ry: float
    k_h: float
    x_hat: float           # where the racket waits in x (eq. 11, from eq. 28)


# --- rebound and flight ---------------------------------------------------------------------------

def racket_rebound(v_ball: Array, v_racket: Array, n: Array, e: float) -> Array:
    """Eq. (7): v' = R E R^T (v - V_R) + V_R, E = diag(1, 1, -e): v + (1 + e) n n.(V_R - v)."""
    return impact_velocity(v_ball, v_racket, n, e)


def wall_rebound(v_ball: Array, e_w: float) -> Array:
    """Eq. (7) at the wall (normal -x, at rest): v_x -> -e_w v_x, the rest unchanged."""
    return np.array([-e_w * v_ball[0], v_ball[1], v_ball[2]])


def racket_matrices(theta_ry: float, e: float) -> tuple[Array, Array]:
    """The two 2x2 matrices of eq. (12) in the (x, z) plane: v' = A v_b + B V_R."""
    s2, c2, sin2 = math.sin(theta_ry) ** 2, math.cos(theta_ry) ** 2, math.sin(2.0 * theta_ry)
    a = np.array(
        [
            [1.0 - (1.0 + e) * s2, 0.5 * (1.0 + e) * sin2],
            [0.5 * (1.0 + e) * sin2, 1.0 - (1.0 + e) * c2],
        ]
    )
    return a, np.eye(2) - a


def _outgoing(vx: float, vz: float, theta_ry: float, k_h: float, e: float
              ) -> tuple[float, float]:
    """Eq. (14) in plain floats: (v'_bx, v'_bz)."""
    sin2, c2 = math.sin(2.0 * theta_ry), math.cos(theta_ry) ** 2
    return ((1.0 - (1.0 + e) * math.sin(theta_ry) ** 2) * vx
            + 0.5 * (1.0 + e) * (1.0 + k_h) * sin2 * vz,
            0.5 * (1.0 + e) * sin2 * vx + (1.0 - (1.0 + e) * (1.0 + k_h) * c2) * vz)


def _outgoing_jacobian(vx: float, vz: float, theta_ry: float, k_h: float, e: float
                       ) -> tuple[tuple[float, float], tuple[float, float]]:
    """d(v'_bx, v'_bz) / d(theta_Ry, k_h) of eq. (14) in plain floats (rows v'x, v'z)."""
    sin2, cos2, c2 = math.sin(2.0 * theta_ry), math.cos(2.0 * theta_ry), math.cos(theta_ry) ** 2
    return ((-(1.0 + e) * sin2 * vx + (1.0 + e) * (1.0 + k_h) * cos2 * vz,
             0.5 * (1.0 + e) * sin2 * vz),
            ((1.0 + e) * cos2 * vx + (1.0 + e) * (1.0 + k_h) * sin2 * vz,
             -(1.0 + e) * c2 * vz))


def _product_gradient(vx: float, vz: float, theta_ry: float, k_h: float, e: float
                      ) -> tuple[float, float]:
    """B = [b1, b2] of eq. (17) in plain floats (the product rule on eq. (14))."""
    vo = _outgoing(vx, vz, theta_ry, k_h, e)
    jx, jz = _outgoing_jacobian(vx, vz, theta_ry, k_h, e)
    return vo[1] * jx[0] + vo[0] * jz[0], vo[1] * jx[1] + vo[0] * jz[1]


def outgoing_velocity(v_b: Array, theta_ry: float, k_h: float, e: float) -> Array:
    """Eq. (14): (v'_bx, v'_bz) after a hit with V_R = (0, -k_h v_bz) (eq. 13); v_b = (v_bx,
    v_bz)."""
    return np.array(_outgoing(float(v_b[0]), float(v_b[1]), theta_ry, k_h, e))


def outgoing_jacobian(v_b: Array, theta_ry: float, k_h: float, e: float) -> Array:
    """d(v'_bx, v'_bz) / d(theta_Ry, k_h) of eq. (14), analytic (rows v'x, v'z)."""
    return np.array(_outgoing_jacobian(float(v_b[0]), float(v_b[1]), theta_ry, k_h, e))


def product_gradient(v_b: Array, theta_ry: float, k_h: float, e: float) -> Array:
    """B = [b1, b2] of eq. (17): d(v'_bx v'_bz) / d(theta_Ry, k_h), by the product rule on eq.
    (14)."""
    return np.array(_product_gradient(float(v_b[0]), float(v_b[1]), theta_ry, k_h, e))


def hit_point_transition(x_b: float, v_out: Array, p: WallLawParams) -> float:
    """Eq. (15): x_b[i+1] = -e_w x_b[i] + (1 + e_w) l - 2 e_w v'x v'z / g.

    Re-derived: the ball leaves z = p_h with (v'x, v'z), meets the wall at T_w = (l - x)/v'x, where
    v_x -> -e_w v'x (v_z untouched, smooth wall), and is back at p_h after T = 2 v'z / g, so
    x[i+1] = l - e_w v'x (T - T_w). Valid when T_w < T (the wall is reached): x[i+1] < l.
    """
    return (
        -p.e_w * x_b
        + (1.0 + p.e_w) * p.wall_x
        - 2.0 * p.e_w * float(v_out[0]) * float(v_out[1]) / p.gravity
    )


# --- the x loop: eqs. (16)-(24)
# --------------------------------------------------------------------

def equilibrium_product(p: WallLawParams) -> float:
    """P_eq = v'x v'z that maps x_bd to itself under eq. (15)."""
    return p.gravity * (1.0 + p.e_w) * (p.wall_x - p.x_bd) / (2.0 * p.e_w)


def gain_kx(b1: float, p: WallLawParams) -> float:
    """Eq. (23): k_x = g / (2 e_w b1) ((1 + e_w) l / x_bd - 1)."""
    return p.gravity / (2.0 * p.e_w * b1) * ((1.0 + p.e_w) * p.wall_x / p.x_bd - 1.0)


def closed_loop_multiplier(p: WallLawParams) -> float:
    """a of eq. (20) under the gain (23): (1 + e_w)(l / x_bd - 1) (dx[i+1] = a dx[i])."""
    return (1.0 + p.e_w) * (p.wall_x / p.x_bd - 1.0)


def x_bd_range(p: WallLawParams) -> tuple[float, float]:
    """Eq. (24): (1 + e_w) l / (2 + e_w) < x_bd < (1 + e_w) l / e_w (|a| < 1)."""
    return (1.0 + p.e_w) * p.wall_x / (2.0 + p.e_w), (1.0 + p.e_w) * p.wall_x / p.e_w


def _clip(v: float, lo: float, hi: float) -> float:
    """np.clip of one float (without numpy's per-call cost)."""
    return min(max(v, lo), hi)


def _newton(residual: Callable[[list[float]], list[float]],
            jacobian: Callable[[list[float]], list[list[float]]], z0: list[float],
            lo: list[float], hi: list[float], tol: float = 1e-12) -> list[float]:
    """Newton's method in one or two unknowns, plain floats (it runs every control tick: numpy's
    per-call cost on 2x2 systems was most of the law's own CPU, issue 11), iterates clipped to
    the box [lo, hi]; raises Unreachable if it stalls or its Jacobian is singular."""
    z = [float(v) for v in z0]
    for _ in range(30):
        r = residual(z)
        if max(abs(v) for v in r) < tol:
            return z
        try:
            dz = _solve(jacobian(z), r)
        except ZeroDivisionError as err:
            raise Unreachable(f'singular hit Jacobian at {z}') from err
        z = [_clip(v - d, a, b) for v, d, a, b in zip(z, dz, lo, hi)]
    raise Unreachable(f'no (theta_Ry, k_h) meets the targets (residual {residual(z)})')


def _solve(j: list[list[float]], r: list[float]) -> list[float]:
    """j^-1 r for a 1x1 or 2x2 j: Gaussian elimination with partial pivoting (LAPACK's way);
    ZeroDivisionError when j is singular."""
    if len(r) == 1:
        return [r[0] / j[0][0]]
    (a, b), (c, d) = j
    r0, r1 = r
    if abs(c) > abs(a):                  # pivot: the larger first-column entry leads
        a, b, c, d, r0, r1 = c, d, a, b, r1, r0
    m = c / a
    x1 = (r1 - m * r0) / (d - m * b)
    return [(r0 - b * x1) / a, x1]


def wall_hit_angles(x_hat: float, v_b: Array, p: WallLawParams) -> tuple[float, float]:
    """(theta_Ry, k_h) for the coming hit at x_hat with incoming (v_bx, v_bz): eqs. (16)-(19), (23).

    theta_eq solves P(theta_eq) = P_eq (the fixed point, see the module docstring); the feedback is
    dP = b1 dtheta = -b1 k_x (x_hat - x_bd) with k_x of eq. (23). Paper (apex_height None): k_h =
    k_h_bar and theta_Ry = theta_eq - k_x (x_hat - x_bd), linear in x as in eq. (19). Height loop:
    (theta, k_h) meet P = P_eq + dP and v'z = sqrt(2 g (apex - p_h)) exactly.
    """
    lo, hi = -p.theta_limit, p.theta_limit
    p_eq = equilibrium_product(p)
    vx, vz = float(v_b[0]), float(v_b[1])
    if p.apex_height is None:
        def product(z: list[float]) -> list[float]:
            vo = _outgoing(vx, vz, z[0], p.k_h, p.e)
            return [vo[0] * vo[1] - p_eq]

        theta_eq = _newton(product,
                           lambda z: [[_product_gradient(vx, vz, z[0], p.k_h, p.e)[0]]],
                           [p.theta_ry_bar], [lo], [hi])[0]
        b1 = _product_gradient(vx, vz, theta_eq, p.k_h, p.e)[0]
        return _clip(theta_eq - gain_kx(b1, p) * (x_hat - p.x_bd), lo, hi), p.k_h
    vz_d = math.sqrt(2.0 * p.gravity * (p.apex_height - p.p_h))
    box_lo, box_hi = [lo, p.k_h_min], [hi, p.k_h_max]

    def residual(z: list[float], target_p: float) -> list[float]:
        vo = _outgoing(vx, vz, z[0], z[1], p.e)
        return [vo[0] * vo[1] - target_p, vo[1] - vz_d]

    def jacobian(z: list[float]) -> list[list[float]]:
        return [list(_product_gradient(vx, vz, z[0], z[1], p.e)),
                list(_outgoing_jacobian(vx, vz, z[0], z[1], p.e)[1])]

    z_eq = _newton(lambda z: residual(z, p_eq), jacobian, [p.theta_ry_bar, p.k_h], box_lo, box_hi)
    b1 = _product_gradient(vx, vz, z_eq[0], z_eq[1], p.e)[0]
    d_p = -b1 * gain_kx(b1, p) * (x_hat - p.x_bd)
    z = _newton(lambda z: residual(z, p_eq + d_p), jacobian, z_eq, box_lo, box_hi)
    return z[0], z[1]


# --- the y loop: eqs. (25)-(26)
# --------------------------------------------------------------------

def y_transition(v_b0: float, p: WallLawParams) -> tuple[Array, Array]:
    """Eq. (25), sign of the input column fixed for theta_Rx > 0 toward +y:
    [y; theta_b][i+1] = [[1, 2 v0^2/g], [0, 1]] [y; theta_b][i] + [4 v0^2/g; 2] theta_Rx[i].

    Re-derived: specular reflection about a face tilted by theta_Rx turns the ball's angle from
    theta_b to theta_b + 2 theta_Rx, and a flight at speed v0 with angle phi from the vertical lands
    v0^2 sin(2 phi) / g ~ 2 v0^2 phi / g further in y with the same angle.
    """
    c = 2.0 * v_b0**2 / p.gravity
    return np.array([[1.0, c], [0.0, 1.0]]), np.array([2.0 * c, 2.0])


def theta_rx_law(y_b: float, theta_b: float, p: WallLawParams) -> float:
    """Eq. (26): theta_Rx[i] = -k_yp (y_b[i] - y_bd) - k_ytheta theta_b[i]."""
    return _clip(-p.k_yp * (y_b - p.y_bd) - p.k_ytheta * theta_b, -p.theta_limit, p.theta_limit)


# --- prediction: eqs. (27)-(29)
# --------------------------------------------------------------------

def predict_hit(p_b: Array, v_b: Array, p: WallLawParams) -> HitPrediction:
    """Eqs. (27)-(29) from the ball position / velocity now.

    T = (v_z + sqrt(v_z^2 + 2 g (z - p_h))) / g (29), v_hat_bz = sqrt(v_z^2 + 2 g (z - p_h)) (27,
    with the 2). x: if the ball flies toward the wall and reaches it first (T_w = (l - x) / v_x <
    T), x_hat = l - e_w v_x (T - T_w) and v_bx[i] = -e_w v_x; otherwise x_hat = x + v_x T (28).
    y_hat = y + v_y T.
    """
    x, y, z = (float(c) for c in p_b)
    vx, vy, vz = (float(c) for c in v_b)
    disc = vz * vz + 2.0 * p.gravity * (z - p.p_h)
    if disc < 0.0:
        raise Unreachable(f'ball at z = {z:.3f} never reaches the hitting plane {p.p_h}')
    v_hit = math.sqrt(disc)
    t = (vz + v_hit) / p.gravity
    wall_ahead = vx > 0.0 and (p.wall_x - x) < vx * t
    if wall_ahead:
        x_hat, vx_hit = p.wall_x - p.e_w * vx * (t - (p.wall_x - x) / vx), -p.e_w * vx
    else:
        x_hat, vx_hit = x + vx * t, vx
    return HitPrediction(
        t, np.array([x_hat, y + vy * t, p.p_h]), np.array([vx_hit, vy, -v_hit]), wall_ahead
    )


# --- eq. (11) and the phase logic
# ------------------------------------------------------------------

def racket_position_reference(p_b: Array, v_b: Array, x_hat: float, k_h: float,
                              p: WallLawParams) -> tuple[Array, Array, Array]:
    """Eq. (11) and its time derivatives along the flight (x_hat constant between hits, eq. 13):
    p_Rd = (x_hat, y_b, p_h - k_h (z_b - p_h)), v = (0, v_by, -k_h v_bz), a = (0, 0, k_h g)."""
    pos = np.array([x_hat, float(p_b[1]), p.p_h - k_h * (float(p_b[2]) - p.p_h)])
    return (
        pos,
        np.array([0.0, float(v_b[1]), -k_h * float(v_b[2])]),
        np.array([0.0, 0.0, k_h * p.gravity]),
    )


def wall_phase_ready(apex: float, p: WallLawParams) -> bool:
    """Sec. 5: the wall juggling starts once the ball's apex exceeds wall_start_apex."""
    return apex > p.wall_start_apex


def paddle_hit_command(pred: HitPrediction, p: WallLawParams) -> HitCommand:
    """Before the wall phase: juggle in place at (x_bd, y_bd) (eq. 26 in x and in y) and raise the
    ball (height loop target wall_start_apex + 5 cm, or k_h_bar, whose (1 + e)(1 + k_h) > 2
    pumps)."""
    theta_bx = math.atan2(pred.velocity[0], -pred.velocity[2])
    # theta_Ry turns the face about -y: the x analogue of eq. (26) has the opposite sign.
    theta_ry = _clip(float(p.k_yp * (pred.position[0] - p.x_bd) + p.k_ytheta * theta_bx),
                     -p.theta_limit, p.theta_limit)
    theta_rx = theta_rx_law(pred.position[1], pred.theta_b, p)
    k_h = p.k_h
    if p.apex_height is not None:  # v'z of eq. (14) is affine in k_h: solve it
        vx, vz = pred.velocity[0], pred.velocity[2]
        vz_d = math.sqrt(2.0 * p.gravity * (p.wall_start_apex + 0.05 - p.p_h))
        c2 = math.cos(theta_ry) ** 2
        k_h = (0.5 * (1 + p.e) * math.sin(2 * theta_ry) * vx + vz - vz_d) / (
            (1 + p.e) * c2 * vz
        ) - 1.0
        k_h = _clip(float(k_h), p.k_h_min, p.k_h_max)
    return HitCommand(theta_rx, theta_ry, k_h, float(pred.position[0]))


def wall_hit_command(pred: HitPrediction, p: WallLawParams) -> HitCommand:
    """The wall phase: theta_Ry, k_h from eqs. (16)-(23) (+ height loop), theta_Rx from eq. (26)."""
    theta_ry, k_h = wall_hit_angles(float(pred.position[0]), pred.velocity[[0, 2]], p)
    return HitCommand(
        theta_rx_law(pred.position[1], pred.theta_b, p), theta_ry, k_h, float(pred.position[0])
    )


class WallLaw:
    """The law with its phase: paddle juggling until an apex exceeds 0.75 m, then wall juggling.

    Call :meth:`command` with the ball state at any time between hits (the prediction makes the
    answer the same all along a noise-free flight), :meth:`reference` for the racket pose reference.
    """

    def __init__(self, params: WallLawParams | None = None, wall_phase: bool = False) -> None:
        self.params = WallLawParams() if params is None else params
        self.wall_phase = wall_phase

    def command(self, p_b: Array, v_b: Array) -> HitCommand:
        p = self.params
        if not self.wall_phase and wall_phase_ready(apex_height(p_b[2], v_b[2], p.gravity), p):
            self.wall_phase = True
        pred = predict_hit(p_b, v_b, p)
        return wall_hit_command(pred, p) if self.wall_phase else paddle_hit_command(pred, p)

    def reference(self, p_b: Array, v_b: Array) -> tuple[Array, Array, Array, HitCommand]:
        """Racket pose reference [p_R; theta_Rx; theta_Ry] with rate and acceleration (the angles
        held
        constant: shaping their steps is the caller's), and the command it came from."""
        cmd = self.command(p_b, v_b)
        pos, vel, acc = racket_position_reference(p_b, v_b, cmd.x_hat, cmd.k_h, self.params)
        return (
            np.concatenate([pos, [cmd.theta_rx, cmd.theta_ry]]),
            np.concatenate([vel, [0.0, 0.0]]),
            np.concatenate([acc, [0.0, 0.0]]),
            cmd,
        )


def racket_normal(cmd: HitCommand) -> Array:
    """The face normal the command asks for."""
    return normal_from_angles(cmd.theta_rx, cmd.theta_ry)


__all__ = [
    'PAPER',
    'HitCommand',
    'HitPrediction',
    'Unreachable',
    'WallLaw',
    'WallLawParams',
    'closed_loop_multiplier',
    'equilibrium_product',
    'gain_kx',
    'hit_point_transition',
    'outgoing_jacobian',
    'outgoing_velocity',
    'paddle_hit_command',
    'predict_hit',
    'product_gradient',
    'racket_matrices',
    'racket_normal',
    'racket_position_reference',
    'racket_rebound',
    'theta_rx_law',
    'wall_hit_angles',
    'wall_hit_command',
    'wall_phase_ready',
    'wall_rebound',
    'x_bd_range',
    'y_transition',
]
