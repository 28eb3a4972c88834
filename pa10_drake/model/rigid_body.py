"""The identified arm as a compiled rigid-body model: a serial chain of revolute joints whose
link inertias, joint frames and tool frame are read from the identified plant (Drake) once,
at construction, and whose dynamics are then one compiled call (numba) per state.

Everything is in world coordinates W. Link k (k = 1…n) turns about the unit axis z_k through
the point o_k; it carries its mass m_k at its centre of mass c_k with the rotational inertia
I_k about c_k (the links welded to it, e.g. the F/T sensor and the tool, folded in). Its
pose X_WL_k = X_WL_{k−1} X_PF_k R(a_k, q_k) X_MC_k (parent → joint frame F, the joint's
rotation about its axis a, joint frame M → link), with R(a, θ) = I + sin θ [a]× + (1 − cos θ)
[a]×² (Rodrigues). The laws:

    M_kj = z_k · (H_j − o_k × P_j) + δ_kj ρ_k             (CRBA, k ≤ j; ρ: reflected rotor)
    P_j  = z_j × (Σ_{i≥j} m_i c_i − M_j o_j)              composite momentum for q̇_j = 1
    H_j  = I_O,j z_j + (Σ_{i≥j} m_i c_i) × (o_j × z_j)      its angular momentum about O
    ω_k  = ω_{k−1} + z_k q̇_k,   ω̇_k = ω̇_{k−1} + ω_{k−1} × z_k q̇_k        (q̈ = 0)
    a_o,k = a_o,k−1 + ω̇_{k−1} × r + ω_{k−1} × (ω_{k−1} × r),  r = o_k − o_{k−1}
    C(q, q̇) q̇ = [z_k · Σ_{j≥k} (I_j ω̇_j + ω_j × I_j ω_j + (c_j − o_k) × m_j a_c,j)]   (RNEA)
    g(q)      = [−z_k · Σ_{j≥k} (c_j − o_k) × m_j g⃗]                                  (gravity)
    J_E       = [z_k × (p_E − o_k); z_k]  (k ≤ n, rows [v; ω]),  J̇_E q̇ = [a_E; ω̇_n]

so that M q̈ + C q̇ + g = τ, Drake's sign convention (g = −`CalcGravityGeneralizedForces`).
`tests/test_rigid_body.py` checks every quantity against Drake's own MultibodyPlant at random
states (and the kinematics against finite differences).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import RevoluteJoint

from pa10_drake.common.compiled import Compiled, Inline
from pa10_drake.common.records import NewRecord

# The chain's record: one structured array, read by the compiled laws by field name.
CHAIN_FIELDS = (
    ("R_W0", (3, 3)), ("p_W0", (3,)),  # the first joint's parent body in world (fixed)
    ("R_PF", "n33"), ("p_PF", "n3"),  # joint frame F in the parent link
    ("axis", "n3"),  # joint axis a, in F
    ("R_MC", "n33"), ("p_MC", "n3"),  # link frame in the joint's frame M
    ("mass", "n"), ("com", "n3"), ("inertia", "n33"),  # m, c and I about c, in the link
    ("reflected_inertia", "n"),  # ρ = I_rotor · gear ratio² [kg·m²], on the diagonal of M
    ("R_LE", (3, 3)), ("p_LE", (3,)),  # tool frame E in the last link
    ("gravity", (3,)),  # g⃗ in world [m/s²]
)


def ChainDtype(n: int) -> np.dtype:
    """The record type of an n-joint chain (`CHAIN_FIELDS`)."""
    shapes = {"n": (n,), "n3": (n, 3), "n33": (n, 3, 3)}
    return np.dtype([(name, "f8", shapes.get(shape, shape)) for name, shape in CHAIN_FIELDS])


def ChainFromPlant(plant, context, joints, tip_frame) -> np.ndarray:
    """The chain of `joints` (revolute, each the child of the one before, in the order of the
    plant's positions) as a 1-element record array, read from `context` (so a model whose
    inertias were set in its context is read as set): joint frames and axes, each link's
    inertia with every body welded to it, reflected rotor inertias, the tool frame.

    Raises:
        ValueError: the joints are not such a chain.
    """
    n = len(joints)
    chain = NewRecord(ChainDtype(n))
    c = chain[0]
    links = []
    for k, joint in enumerate(joints):
        if not isinstance(joint, RevoluteJoint):
            raise ValueError(f"joints[{k}]: {joint.name()} is not a revolute joint")
        if joint.position_start() != k or joint.velocity_start() != k:
            raise ValueError(f"joints[{k}]: {joint.name()} is not the plant's position {k}")
        parent = joint.parent_body()
        if k > 0 and parent.index() != links[-1].index():
            raise ValueError(f"joints[{k}]: {joint.name()} does not follow {links[-1].name()}")
        if k == 0:
            X_W0 = plant.CalcRelativeTransform(context, plant.world_frame(), parent.body_frame())
            c["R_W0"], c["p_W0"] = X_W0.rotation().matrix(), X_W0.translation()
        X_PF = plant.CalcRelativeTransform(context, parent.body_frame(), joint.frame_on_parent())
        X_MC = plant.CalcRelativeTransform(context, joint.frame_on_child(),
                                           joint.child_body().body_frame())
        c["R_PF"][k], c["p_PF"][k] = X_PF.rotation().matrix(), X_PF.translation()
        c["R_MC"][k], c["p_MC"][k] = X_MC.rotation().matrix(), X_MC.translation()
        c["axis"][k] = joint.revolute_axis()
        links.append(joint.child_body())
    for k, link in enumerate(links):
        c["mass"][k], c["com"][k], c["inertia"][k] = _WeldedInertia(plant, context, link)
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        k = [j.index() for j in joints].index(actuator.joint().index())
        c["reflected_inertia"][k] += actuator.calc_reflected_inertia(context)
    X_LE = plant.CalcRelativeTransform(context, links[-1].body_frame(), tip_frame)
    c["R_LE"], c["p_LE"] = X_LE.rotation().matrix(), X_LE.translation()
    c["gravity"] = plant.gravity_field().gravity_vector()
    return chain


def _WeldedInertia(plant, context, link) -> tuple[float, np.ndarray, np.ndarray]:
    """(m, c, I about c) in the link's frame of the link and every body welded to it."""
    mass, moment, inertia_Lo = 0.0, np.zeros(3), np.zeros((3, 3))
    for body in plant.GetBodiesWeldedTo(link):
        X_LB: RigidTransform = plant.CalcRelativeTransform(context, link.body_frame(),
                                                           body.body_frame())
        # M_B about the link's origin, in the link's frame
        M = body.CalcSpatialInertiaInBodyFrame(context).ReExpress(X_LB.rotation()).Shift(
            -X_LB.translation())
        mass += M.get_mass()
        moment += M.get_mass() * M.get_com()
        inertia_Lo += M.CalcRotationalInertia().CopyToFullMatrix3()
    com = moment / mass
    # I about c from I about the origin: I_c = I_o − m (|c|² 1 − c cᵀ)
    return mass, com, inertia_Lo - mass * (com @ com * np.eye(3) - np.outer(com, com))


# ----------------------------------------------------------------------------------------
# 3-vectors and 3×3 matrices as tuples (values, no allocation: a tick evaluates hundreds)


@Inline
def Vec(a):
    """The 3-vector a (an array row) as a tuple."""
    return (a[0], a[1], a[2])


@Inline
def Mat(A):
    """The 3×3 matrix A (an array) as a tuple of its rows."""
    return (Vec(A[0]), Vec(A[1]), Vec(A[2]))


@Inline
def Add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@Inline
def Sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@Inline
def Scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@Inline
def Dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@Inline
def Cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@Inline
def MatVec(A, b):
    return (Dot(A[0], b), Dot(A[1], b), Dot(A[2], b))


@Inline
def Transpose(A):
    return ((A[0][0], A[1][0], A[2][0]), (A[0][1], A[1][1], A[2][1]),
            (A[0][2], A[1][2], A[2][2]))


@Inline
def MatMat(A, B):
    Bt = Transpose(B)
    return (MatVec(Bt, A[0]), MatVec(Bt, A[1]), MatVec(Bt, A[2]))


@Inline
def MatAdd(A, B):
    return (Add(A[0], B[0]), Add(A[1], B[1]), Add(A[2], B[2]))


@Inline
def SteinerTerm(m, c):
    """m (|c|² 1 − c cᵀ): the parallel-axis term of a point mass m at c."""
    x, y, z = c
    return ((m * (y * y + z * z), -m * x * y, -m * x * z),
            (-m * x * y, m * (x * x + z * z), -m * y * z),
            (-m * x * z, -m * y * z, m * (x * x + y * y)))


@Inline
def AxisRotation(a, angle):
    """R(a, θ) = I + sin θ [a]× + (1 − cos θ) [a]×² for a unit axis a (Rodrigues)."""
    s, c = np.sin(angle), np.cos(angle)
    t = 1.0 - c
    x, y, z = a
    return ((t * x * x + c, t * x * y - s * z, t * x * z + s * y),
            (t * x * y + s * z, t * y * y + c, t * y * z - s * x),
            (t * x * z - s * y, t * y * z + s * x, t * z * z + c))


# ----------------------------------------------------------------------------------------
# The chain's quantities


class Kinematics(NamedTuple):
    """The chain's world-frame kinematics at one configuration (module docstring)."""

    z: np.ndarray  # joint axes z_k (n×3)
    o: np.ndarray  # joint origins o_k (n×3)
    c: np.ndarray  # centres of mass c_k (n×3)
    inertia: np.ndarray  # rotational inertias I_k about c_k, in world (n×3×3)
    R_WE: np.ndarray  # tool frame orientation (3×3)
    p_WE: np.ndarray  # tool frame origin (3)


@Compiled
def ChainKinematics(chain, q) -> Kinematics:
    """Axes, origins, centres of mass and world inertias of every link at q."""
    n = q.shape[0]
    z, o, c, inertia = (np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)),
                        np.empty((n, 3, 3)))
    R, p = Mat(chain.R_W0), Vec(chain.p_W0)
    for k in range(n):
        # Joint frame F_k in world: X_WF = X_WL_{k−1} X_PF_k
        R_WF, p_WF = MatMat(R, Mat(chain.R_PF[k])), Add(p, MatVec(R, Vec(chain.p_PF[k])))
        # The joint's rotation, then the link: X_WL_k = X_WF R(a_k, q_k) X_MC_k
        R_WM = MatMat(R_WF, AxisRotation(Vec(chain.axis[k]), q[k]))
        R, p = MatMat(R_WM, Mat(chain.R_MC[k])), Add(p_WF, MatVec(R_WM, Vec(chain.p_MC[k])))
        # Axis z_k = R_WF a_k through o_k = p_WF
        z[k], o[k] = MatVec(R_WF, Vec(chain.axis[k])), p_WF
        # Centre of mass c_k = p + R c_L;  inertia I_k = R I_L Rᵀ
        c[k] = Add(p, MatVec(R, Vec(chain.com[k])))
        I_k = MatMat(MatMat(R, Mat(chain.inertia[k])), Transpose(R))
        inertia[k, 0], inertia[k, 1], inertia[k, 2] = I_k
    R_WE, p_WE = np.empty((3, 3)), np.empty(3)
    R_WE[0], R_WE[1], R_WE[2] = MatMat(R, Mat(chain.R_LE))
    p_WE[:] = Add(p, MatVec(R, Vec(chain.p_LE)))
    return Kinematics(z, o, c, inertia, R_WE, p_WE)


@Compiled
def MassMatrix(chain, kin):
    """M(q) by the composite-rigid-body algorithm (module docstring), + diag(ρ)."""
    n = kin.z.shape[0]
    M = np.diag(chain.reflected_inertia.copy())
    mass, moment = 0.0, (0.0, 0.0, 0.0)
    inertia_O = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for j in range(n - 1, -1, -1):
        # Composite of links j…n: mass M_j, first moment Σ m_i c_i, inertia I_O about O
        m, c = chain.mass[j], Vec(kin.c[j])
        mass, moment = mass + m, Add(moment, Scale(m, c))
        inertia_O = MatAdd(inertia_O, MatAdd(Mat(kin.inertia[j]), SteinerTerm(m, c)))
        # Its momentum for q̇_j = 1: P_j = z_j × (Σ m_i c_i − M_j o_j), H_j about O
        z, o = Vec(kin.z[j]), Vec(kin.o[j])
        P = Cross(z, Sub(moment, Scale(mass, o)))
        H = Add(MatVec(inertia_O, z), Cross(moment, Cross(o, z)))
        # M_kj = z_k · (H_j − o_k × P_j), k ≤ j
        for k in range(j + 1):
            M[k, j] += Dot(Vec(kin.z[k]), Sub(H, Cross(Vec(kin.o[k]), P)))
            M[j, k] = M[k, j]
    return M


@Compiled
def VelocityBias(chain, kin, v):
    """(C(q, q̇) q̇, J̇_E q̇ = [a_E; ω̇_n]): the joint torques and the tool's acceleration at
    q̈ = 0, by one forward and one backward Newton–Euler pass (module docstring)."""
    n = v.shape[0]
    zero = (0.0, 0.0, 0.0)
    omega, omegadot, a_o, o_prev = zero, zero, zero, Vec(kin.o[0])
    f, moment_O = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        # Joint origin o_k, a point of link k−1: a_o += ω̇ × r + ω × (ω × r)
        o = Vec(kin.o[k])
        r, o_prev = Sub(o, o_prev), o
        a_o = Add(a_o, Add(Cross(omegadot, r), Cross(omega, Cross(omega, r))))
        # ω̇_k = ω̇_{k−1} + ω_{k−1} × z_k q̇_k;  ω_k = ω_{k−1} + z_k q̇_k
        zv = Scale(v[k], Vec(kin.z[k]))
        omegadot, omega = Add(omegadot, Cross(omega, zv)), Add(omega, zv)
        # Centre of mass: a_c = a_o + ω̇ × (c − o) + ω × (ω × (c − o))
        c = Vec(kin.c[k])
        rc = Sub(c, o)
        a_c = Add(a_o, Add(Cross(omegadot, rc), Cross(omega, Cross(omega, rc))))
        # Newton–Euler: f = m a_c;  moment about O: I ω̇ + ω × I ω + c × f
        I_k = Mat(kin.inertia[k])
        f_k = Scale(chain.mass[k], a_c)
        f[k] = f_k
        moment_O[k] = Add(Add(MatVec(I_k, omegadot), Cross(omega, MatVec(I_k, omega))),
                          Cross(c, f_k))
    # The tool frame's bias acceleration [a_E; ω̇_n]
    rE = Sub(Vec(kin.p_WE), o_prev)
    a_E = Add(a_o, Add(Cross(omegadot, rE), Cross(omega, Cross(omega, rE))))
    Jdot_v = np.empty(6)
    Jdot_v[:3], Jdot_v[3:] = a_E, omegadot
    return _JointTorques(kin, f, moment_O), Jdot_v


@Compiled
def GravityTorque(chain, kin):
    """g(q) = [−z_k · Σ_{j≥k} (c_j − o_k) × m_j g⃗]: the torque that holds the chain."""
    n = kin.z.shape[0]
    f, moment_O = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        # The force the joints supply against gravity, −m g⃗ at c_k, and its moment about O
        f_k = Scale(-chain.mass[k], Vec(chain.gravity))
        f[k], moment_O[k] = f_k, Cross(Vec(kin.c[k]), f_k)
    return _JointTorques(kin, f, moment_O)


@Compiled
def _JointTorques(kin, f, moment_O):
    """τ_k = z_k · Σ_{j≥k} (n_O,j − o_k × f_j): per-link forces f and moments about O summed
    from the tip down, projected on each joint's axis."""
    n = kin.z.shape[0]
    tau = np.empty(n)
    F, N_O = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for k in range(n - 1, -1, -1):
        F, N_O = Add(F, Vec(f[k])), Add(N_O, Vec(moment_O[k]))
        tau[k] = Dot(Vec(kin.z[k]), Sub(N_O, Cross(Vec(kin.o[k]), F)))
    return tau


@Compiled
def TipJacobian(kin):
    """J_E = [z_k × (p_E − o_k); z_k] (6×n, rows [v; ω], world)."""
    n = kin.z.shape[0]
    J = np.empty((6, n))
    p_WE = Vec(kin.p_WE)
    for k in range(n):
        z = Vec(kin.z[k])
        J[0, k], J[1, k], J[2, k] = Cross(z, Sub(p_WE, Vec(kin.o[k])))
        J[3, k], J[4, k], J[5, k] = z
    return J


class ModelQuantities(NamedTuple):
    """Everything a controller tick needs from the model at one state."""

    A: np.ndarray  # mass matrix (n×n)
    C: np.ndarray  # Coriolis/centrifugal torque C(q, v) v (n)
    g: np.ndarray  # gravity torque (n), so that A q̈ + C + g = τ
    J: np.ndarray  # tool-tip Jacobian [J_v; J_ω] (6×n), world
    Jdot_v: np.ndarray  # J̇ v [a_bias; α_bias] (6), world
    p_WE: np.ndarray  # tool-tip position (3)
    R_WE: np.ndarray  # tool-tip orientation (3×3)


@Compiled
def Evaluate(chain, q, v) -> ModelQuantities:
    """Every model quantity at (q, v), from one kinematics pass."""
    kin = ChainKinematics(chain, q)
    C, Jdot_v = VelocityBias(chain, kin, v)
    return ModelQuantities(MassMatrix(chain, kin), C, GravityTorque(chain, kin),
                           TipJacobian(kin), Jdot_v, kin.p_WE, kin.R_WE)


@Compiled
def GravityAndJacobian(chain, q):
    """(g(q), J_E(q)): what the link-side estimate needs at a trial q."""
    kin = ChainKinematics(chain, q)
    return GravityTorque(chain, kin), TipJacobian(kin)


@Compiled
def JointDynamics(chain, q, v):
    """(M, C(q, v) v, g): what a joint-space controller needs."""
    kin = ChainKinematics(chain, q)
    C, _ = VelocityBias(chain, kin, v)
    return MassMatrix(chain, kin), C, GravityTorque(chain, kin)
