"""The serial chain between a base link and a tip link: forward kinematics and the Jacobian.

The chain is ``T(q) = L_1(q_1) L_2(q_2) ... L_n(q_n) T_tip``: each movable joint's local
transform ``L_i`` is its fixed URDF origin (with the fixed joints before it folded in) times
the joint motion, a rotation about the axis (``I + sin q K + (1 - cos q) K^2``, revolute and
continuous) or a translation along it (prismatic). Both are one affine function of
``(sin q, 1 - cos q, q)``, so every joint of every configuration is built by one matrix
product; the chain product is then ``n`` batched 4x4 products.
"""
from __future__ import annotations

import math
import os

import numpy as np

from pndmp_core.validation import check_array, check_random_state

from ._rotations import matrix_to_quaternion
from ._urdf import CHAIN_TYPES, URDFError, parse_urdf

__all__ = ["KinematicChain"]


#: eps_abc as (bc, a): (z r^T).ravel() @ _LEVI_CIVITA = z x r
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = _LEVI_CIVITA[0, 1, 2] = 1.0
_LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[1, 0, 2] = -1.0
_LEVI_CIVITA = _LEVI_CIVITA.reshape(9, 3)


def _turn_z_to(axis):
    """A rotation (4, 4, homogeneous) that takes e_z to the unit vector ``axis``."""
    Q = np.eye(4)
    a = np.asarray(axis, float)
    v = np.cross([0.0, 0.0, 1.0], a)
    s, c = np.linalg.norm(v), a[2]
    if s < 1e-12:
        if c < 0:
            Q[:3, :3] = np.diag([1.0, -1.0, -1.0])     # half turn about x
        return Q
    k = v / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    Q[:3, :3] = np.eye(3) + s * K + (1.0 - c) * K @ K
    return Q


class KinematicChain:
    """Kinematics of the serial chain from ``base_link`` to ``tip_link`` of a URDF.

    Build it with :meth:`from_urdf` (the ``robot_description`` text) or
    :meth:`from_urdf_file`. Joint vectors ``q`` are in the order of :attr:`joint_names`
    (rad for revolute and continuous joints, m for prismatic ones); poses are the tip frame's
    in the base frame: positions in m, orientations as unit quaternions (x, y, z, w), the ROS
    order.

    Attributes
    ----------
    robot_name : str
    base_link, tip_link : str
    joint_names : tuple of str
        Movable joints of the chain, base to tip by default.
    joint_types : tuple of str
        ``"revolute"``, ``"continuous"`` or ``"prismatic"``, per joint.
    lower, upper : ndarray of shape (n_joints,)
        Position limits (``-inf``/``inf`` for continuous joints).
    velocity_limits, effort_limits : ndarray of shape (n_joints,)
        ``inf`` where the URDF gives none.
    joints : tuple of Joint
        Every URDF joint from base to tip, fixed ones included.

    The constructor takes the parsed tree (``_urdf.parse_urdf``) and the same arguments as
    :meth:`from_urdf`, which is the way to build one.
    """

    def __init__(self, tree, base_link, tip_link, joint_names=None):
        chain = tree.chain(base_link, tip_link)
        self.robot_name = tree.name
        self.base_link, self.tip_link = base_link, tip_link
        self.joints = tuple(chain)
        movable = [j for j in chain if j.movable]
        for j in movable:
            if j.type not in CHAIN_TYPES:
                raise URDFError(
                    f"joint '{j.name}' between base_link '{base_link}' and tip_link "
                    f"'{tip_link}' is {j.type}; a chain's joints must be one of "
                    f"{', '.join(CHAIN_TYPES)}.")
            if j.mimic is not None:
                raise URDFError(
                    f"joint '{j.name}' between base_link '{base_link}' and tip_link "
                    f"'{tip_link}' mimics '{j.mimic[0]}'; mimic joints are not supported in a "
                    "chain (choose a tip above it).")
        chain_names = tuple(j.name for j in movable)
        n = len(movable)
        # Fold fixed joints into the next movable joint's origin, the trailing ones into T_tip,
        # and turn each joint frame so that its axis is its z axis (frame i is the URDF's turned
        # by Q_i, with Q_i e_z = axis_i): every joint then moves about or along its own z.
        origins, pending, turn = [], np.eye(4), np.eye(4)
        for j in chain:
            pending = pending @ j.origin
            if j.movable:
                Q = _turn_z_to(j.axis)
                origins.append(turn.T @ pending @ Q)
                pending, turn = np.eye(4), Q
        self._tip = turn.T @ pending
        # L_i(q) = O_i Rz(q) = O_i + sin q O_i K + (1 - cos q) O_i K^2 (revolute) or
        # O_i + q O_i[:, 2] e_3^T (prismatic): one linear map of w = (sin q, 1 - cos q, q).
        K = np.zeros((4, 4))
        K[0, 1], K[1, 0] = -1.0, 1.0
        M = np.zeros((n, 16, 3, n))
        revolute = np.zeros(n)
        for i, (j, O) in enumerate(zip(movable, origins)):
            if j.type == "prismatic":
                D = np.zeros((4, 4))
                D[:, 3] = O[:, 2]
                M[i, :, 2, i] = D.ravel()
            else:
                revolute[i] = 1.0
                M[i, :, 0, i] = (O @ K).ravel()
                M[i, :, 1, i] = (O @ K @ K).ravel()
        self._origins = np.array(origins).reshape(n, 4, 4)
        self._L0 = self._origins.reshape(n * 16)
        self._MT = np.ascontiguousarray(M.reshape(n * 16, 3 * n).T)   # (3n, 16n)
        # the same map per joint, for stacks: (n, 16) coefficients of sin q, 1 - cos q, q
        idx = np.arange(n)
        self._B, self._C, self._D = (np.ascontiguousarray(M[idx, :, k, idx]) for k in range(3))
        self._any_prismatic = bool(np.any(revolute == 0))
        self._revolute, self._prismatic = revolute, 1.0 - revolute
        self._n = n
        lower = np.array([j.lower for j in movable], float).reshape(n)
        upper = np.array([j.upper for j in movable], float).reshape(n)
        velocity = np.array([j.velocity for j in movable], float).reshape(n)
        effort = np.array([j.effort for j in movable], float).reshape(n)
        types = tuple(j.type for j in movable)
        # The user's joint order: q_user = q_chain[user_from_chain]
        if joint_names is None:
            self._chain_from_user = None
            self.joint_names = chain_names
        else:
            names = tuple(joint_names) if not isinstance(joint_names, str) else (joint_names,)
            if sorted(names) != sorted(chain_names):
                raise URDFError(
                    f"joint_names must name each movable joint between '{base_link}' and "
                    f"'{tip_link}' once, in any order: {', '.join(chain_names)}; got "
                    f"{', '.join(names) or 'none'}.")
            order = np.array([chain_names.index(name) for name in names], int)
            self._chain_from_user = np.argsort(order)   # q_chain = q_user[chain_from_user]
            self.joint_names = names
            lower, upper, velocity, effort = lower[order], upper[order], velocity[order], \
                effort[order]
            types = tuple(types[k] for k in order)
            self._user_from_chain = order
        self.joint_types = types
        self.lower, self.upper = lower, upper
        self.velocity_limits, self.effort_limits = velocity, effort

    # --- construction -----------------------------------------------------------------------
    @classmethod
    def from_urdf(cls, urdf, base_link=None, tip_link=None, *, joint_names=None):
        """Build the chain from URDF text (``robot_description``).

        Parameters
        ----------
        urdf : str or bytes
            The URDF document itself (not a file name).
        base_link : str, optional
            Frame the poses are expressed in; default the URDF's root link.
        tip_link : str, optional
            Frame whose pose is computed; default the URDF's one leaf link (an error lists the
            leaves when there are several).
        joint_names : sequence of str, optional
            The order of joint vectors: the chain's movable joints in any order. Default: the
            chain's order from the base.

        Returns
        -------
        KinematicChain

        Raises
        ------
        URDFError
            Unreadable URDF, unknown link, ``base_link`` not above ``tip_link``, a floating or
            planar or mimic joint in the chain, or ``joint_names`` not the chain's joints.
        """
        tree = parse_urdf(urdf)
        if base_link is None:
            base_link = tree.root
        if tip_link is None:
            leaves = tree.leaves()
            if len(leaves) != 1:
                raise URDFError(
                    f"tip_link must be given when the URDF has several leaf links: one of "
                    f"{', '.join(repr(x) for x in leaves)} (or any other link).")
            tip_link = leaves[0]
        return cls(tree, base_link, tip_link, joint_names)

    @classmethod
    def from_urdf_file(cls, path, base_link=None, tip_link=None, *, joint_names=None):
        """:meth:`from_urdf` on the text of the file at ``path``."""
        path = os.fspath(path)
        with open(path, encoding="utf-8") as fh:
            return cls.from_urdf(fh.read(), base_link, tip_link, joint_names=joint_names)

    def __repr__(self):
        return (f"KinematicChain(robot={self.robot_name!r}, base_link={self.base_link!r}, "
                f"tip_link={self.tip_link!r}, n_joints={self._n})")

    @property
    def n_joints(self):
        """Number of movable joints (the length of a joint vector)."""
        return self._n

    # --- validation -------------------------------------------------------------------------
    def _check_q(self, q, name="q"):
        q = np.asarray(q, dtype=float)
        if q.ndim not in (1, 2) or q.shape[-1] != self._n:
            raise ValueError(
                f"{name} must have shape ({self._n},) or (n, {self._n}) (one value per joint "
                f"of {', '.join(self.joint_names) or 'none'}), got shape {q.shape}.")
        if not np.isfinite(q).all():
            raise ValueError(f"{name} must contain only finite values.")
        return q

    def _to_chain(self, q):
        return q if self._chain_from_user is None else q[..., self._chain_from_user]

    def _to_user(self, q_chain, axis=-1):
        if self._chain_from_user is None:
            return q_chain
        return np.take(q_chain, self._user_from_chain, axis=axis)

    # --- kernels (chain order, no validation) -----------------------------------------------
    def _locals(self, q):
        """Local transforms (..., n, 4, 4) of the joints at ``q`` (chain order)."""
        if q.ndim == 1:     # one matrix-vector product (BLAS, single-threaded at this size)
            w = np.concatenate((np.sin(q), 1.0 - np.cos(q), q))
            return (w.dot(self._MT) + self._L0).reshape(self._n, 4, 4)
        # stacks: elementwise (a BLAS product here would be multi-threaded, and slow on a
        # busy machine)
        qe = q[..., None]
        L = np.sin(qe) * self._B
        L += (1.0 - np.cos(qe)) * self._C
        if self._any_prismatic:
            L += qe * self._D
        L += self._origins.reshape(self._n, 16)
        return L.reshape(q.shape + (4, 4))

    def _tip_pose(self, q):
        """Tip pose (..., 4, 4) at ``q`` (chain order, no validation)."""
        if self._n == 0:
            return np.broadcast_to(self._tip, q.shape[:-1] + (4, 4)).copy()
        L = self._locals(q)
        if q.ndim == 1:
            T = L[0]
            for i in range(1, self._n):
                T = T.dot(L[i])
            return T.dot(self._tip)
        T = L[:, 0]
        for i in range(1, self._n):
            T = T @ L[:, i]
        return T @ self._tip

    def _frames(self, q):
        """Joint frames (..., n, 4, 4) after each joint, z = axis, and the tip (..., 4, 4)."""
        L = self._locals(q)
        if q.ndim == 1:
            T = L[0]
            frames = [T]
            for i in range(1, self._n):
                T = T.dot(L[i])
                frames.append(T)
            return np.array(frames), T.dot(self._tip)
        frames = np.empty_like(L)
        T = frames[:, 0] = L[:, 0]
        for i in range(1, self._n):
            T = frames[:, i] = T @ L[:, i]
        return frames, T @ self._tip

    def _jacobian(self, frames, tip):
        """Geometric Jacobian (..., 6, n) at the tip origin, base frame, [linear; angular]."""
        if frames.ndim == 3:
            return self._jacobian_one(frames, tip)
        z = frames[..., :3, 2]                                   # joint axes (..., n, 3)
        r = tip[..., None, :3, 3] - frames[..., :3, 3]           # joint to tip (..., n, 3)
        J = np.empty(frames.shape[:-3] + (6, self._n))
        rev, pri = self._revolute, self._prismatic
        J[..., 0, :] = (z[..., 1] * r[..., 2] - z[..., 2] * r[..., 1]) * rev + z[..., 0] * pri
        J[..., 1, :] = (z[..., 2] * r[..., 0] - z[..., 0] * r[..., 2]) * rev + z[..., 1] * pri
        J[..., 2, :] = (z[..., 0] * r[..., 1] - z[..., 1] * r[..., 0]) * rev + z[..., 2] * pri
        J[..., 3:, :] = z.swapaxes(-1, -2) * rev
        return J

    def _jacobian_one(self, frames, tip):
        """:meth:`_jacobian` of one configuration (frames (n, 4, 4), tip (4, 4)).

        The cross products ``z_i x r_i`` of all joints as one product: the outer products
        ``z_i r_i^T`` (n, 9) contracted with the Levi-Civita symbol (9, 3).
        """
        z = frames[:, :3, 2]
        r = tip[:3, 3] - frames[:, :3, 3]
        lin = (z[:, :, None] * r[:, None, :]).reshape(self._n, 9).dot(_LEVI_CIVITA)
        if self._any_prismatic:
            rev, pri = self._revolute[:, None], self._prismatic[:, None]
            lin, z = lin * rev + z * pri, z * rev
        return np.concatenate((lin, z), axis=1).T

    # --- public -----------------------------------------------------------------------------
    def forward_matrix(self, q):
        """Homogeneous pose of the tip in the base frame.

        Parameters
        ----------
        q : array-like of shape (n_joints,) or (n, n_joints)
            Joint positions (rad, or m for prismatic joints), in :attr:`joint_names` order.

        Returns
        -------
        ndarray of shape (4, 4) or (n, 4, 4)
            Rotation in the upper-left 3x3 block, position (m) in the last column.
        """
        q = self._check_q(q)
        return self._tip_pose(self._to_chain(q))

    def forward(self, q):
        """Position and orientation of the tip in the base frame (forward kinematics).

        Parameters
        ----------
        q : array-like of shape (n_joints,) or (n, n_joints)
            Joint positions (rad, or m for prismatic joints), in :attr:`joint_names` order;
            a 2-D array is ``n`` configurations, computed together.

        Returns
        -------
        position : ndarray of shape (3,) or (n, 3)
            m.
        orientation : ndarray of shape (4,) or (n, 4)
            Unit quaternions (x, y, z, w), ``w >= 0``.
        """
        T = self._tip_pose(self._to_chain(self._check_q(q)))
        return T[..., :3, 3].copy(), matrix_to_quaternion(T[..., :3, :3])

    def jacobian(self, q):
        """Geometric Jacobian of the tip: ``[v; w] = J(q) dq/dt``.

        Parameters
        ----------
        q : array-like of shape (n_joints,) or (n, n_joints)

        Returns
        -------
        ndarray of shape (6, n_joints) or (n, 6, n_joints)
            Rows 0-2: linear velocity of the tip origin (m/s per joint unit/s), rows 3-5:
            angular velocity (rad/s per joint unit/s), both in the base frame (pinocchio's
            ``LOCAL_WORLD_ALIGNED``); columns in :attr:`joint_names` order.
        """
        q = self._to_chain(self._check_q(q))
        if self._n == 0:
            return np.zeros(q.shape[:-1] + (6, 0))
        frames, tip = self._frames(q)
        return self._to_user(self._jacobian(frames, tip))

    def within_limits(self, q, tol=0.0):
        """Whether each configuration is within the joint limits (``tol`` of slack).

        Parameters
        ----------
        q : array-like of shape (n_joints,) or (n, n_joints)
        tol : float, default=0.0
            Allowed excess, rad or m.

        Returns
        -------
        bool or ndarray of shape (n,)
        """
        q = self._check_q(q)
        ok = np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)
        return bool(ok) if ok.ndim == 0 else ok

    def joint_vector(self, names, positions):
        """The chain's joint vector from a joint state (``sensor_msgs/JointState`` fields).

        Parameters
        ----------
        names : sequence of str
            Joint names of the state, any order; joints outside the chain are ignored.
        positions : sequence of float
            Their positions, same length.

        Returns
        -------
        ndarray of shape (n_joints,)
            In :attr:`joint_names` order.

        Raises
        ------
        ValueError
            Lengths differ, or a chain joint is missing (the message names the missing ones).
        """
        names = list(names)
        positions = check_array(positions, "positions", ndim=1, min_rows=0)
        if len(names) != positions.shape[0]:
            raise ValueError(f"names and positions must have the same length, got "
                             f"{len(names)} names and {positions.shape[0]} positions.")
        index = {name: k for k, name in enumerate(names)}
        missing = [name for name in self.joint_names if name not in index]
        if missing:
            raise ValueError(f"the joint state must name every joint of the chain "
                             f"({', '.join(self.joint_names)}); missing: {', '.join(missing)}.")
        return positions[[index[name] for name in self.joint_names]]

    def clip(self, q):
        """``q`` clipped into the joint limits (a copy), same shape."""
        return np.clip(self._check_q(q), self.lower, self.upper)

    def random_configurations(self, n, random_state=None, margin=0.0):
        """Joint vectors drawn uniformly within the limits.

        Parameters
        ----------
        n : int
        random_state : None, int or numpy Generator
        margin : float, default=0.0
            Distance kept from every limit, rad (or m); continuous joints are drawn in
            [-pi + margin, pi - margin].

        Returns
        -------
        ndarray of shape (n, n_joints)
        """
        rng = check_random_state(random_state)
        lo = np.where(np.isfinite(self.lower), self.lower, -math.pi) + margin
        hi = np.where(np.isfinite(self.upper), self.upper, math.pi) - margin
        if np.any(hi < lo):
            k = int(np.argmax(hi < lo))
            raise ValueError(f"margin must be at most half of every joint's range, got {margin} "
                             f"for '{self.joint_names[k]}' of range "
                             f"[{self.lower[k]}, {self.upper[k]}].")
        return rng.uniform(lo, hi, size=(int(n), self._n))

    def inverse_path(self, positions, orientations, initial, **kwargs):
        """Inverse kinematics along a path of poses: see :func:`solve_path`."""
        from ._ik import solve_path

        return solve_path(self, positions, orientations, initial, **kwargs)
