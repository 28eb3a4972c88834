"""The identified arm's compiled rigid-body model (pa10_drake/model/rigid_body.py) against
Drake's own MultibodyPlant quantities of the same perturbed plant, over random states, and
against finite differences of its own kinematics."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from pa10_drake.common.pa10 import ArmJoints, ParsePa10
from pa10_drake.model import rigid_body
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig

N = 7
# Joint position limits [rad] (models/pa10.urdf); random states stay 0.1 rad inside them.
Q_LIMIT = np.array([3.0892, 1.5882, 3.0369, 2.3911, 4.4506, 2.8798, 4.4506])
MODELS = {
    "default": IdentifiedModelConfig(),
    "exact": IdentifiedModelConfig(exact=True),
    # random masses and COMs, heavier rotors: every inertial parameter away from the URDF's
    "random": IdentifiedModelConfig(random_mass_std=0.1, random_com_std=0.01, seed=3,
                                    rotor_inertia_scale=1.3),
}


def _Drake(model: IdentifiedModel, q, v):
    """Drake's quantities of the model's own plant and context at (q, v), [v; ω] rows."""
    plant, ctx = model.plant, model.context
    plant.SetPositionsAndVelocities(ctx, model.instance, np.concatenate([q, v]))
    tip, world = plant.GetFrameByName("tool_tip"), plant.world_frame()
    rows = [3, 4, 5, 0, 1, 2]
    kV = JacobianWrtVariable.kV
    X = tip.CalcPoseInWorld(ctx)
    return {
        "A": plant.CalcMassMatrix(ctx),
        "C": plant.CalcBiasTerm(ctx),
        "g": -plant.CalcGravityGeneralizedForces(ctx),
        "J": plant.CalcJacobianSpatialVelocity(ctx, kV, tip, np.zeros(3), world, world)[rows],
        "Jdot_v": plant.CalcBiasSpatialAcceleration(ctx, kV, tip, np.zeros(3), world,
                                                    world).get_coeffs()[rows],
        "p_WE": X.translation(),
        "R_WE": X.rotation().matrix(),
    }


def _States(seed, count):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-(Q_LIMIT - 0.1), Q_LIMIT - 0.1), rng.uniform(-2.0, 2.0, N)


@pytest.mark.parametrize("name", list(MODELS))
def test_compiled_model_equals_drake_over_random_states(name):
    """M, C(q, v) v, g, J, J̇v and the tool pose to 1e-10 (relative to each quantity's scale)
    at 30 random states, speeds up to 2 rad/s."""
    model = IdentifiedModel(MODELS[name])
    chain = model.chain[0]
    worst = {}
    for q, v in _States(seed=len(name), count=30):
        compiled = rigid_body.Evaluate(chain, q, v)
        for field, expected in _Drake(model, q, v).items():
            got = getattr(compiled, field)
            scale = max(1.0, float(np.abs(expected).max()))
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10 * scale, err_msg=field)
            worst[field] = max(worst.get(field, 0.0), float(np.abs(got - expected).max()))
    # the comparison is not 0 ≈ 0: the velocity terms are there
    assert np.abs(compiled.C).max() > 1.0 and np.abs(compiled.Jdot_v).max() > 0.1, worst


def test_compiled_model_pieces_agree_with_evaluate():
    """The cheaper entry points answer the same as `Evaluate` (the link estimate's ĝ and J,
    the joint controllers' (M, C, g)), and the reflected rotor inertia is on M's diagonal."""
    model = IdentifiedModel(IdentifiedModelConfig())
    chain = model.chain[0]
    for q, v in _States(seed=7, count=5):
        full = rigid_body.Evaluate(chain, q, v)
        g, J = rigid_body.GravityAndJacobian(chain, q)
        np.testing.assert_array_equal(g, full.g)
        np.testing.assert_array_equal(J, full.J)
        A, C, g2 = rigid_body.JointDynamics(chain, q, v)
        np.testing.assert_array_equal(A, full.A)
        np.testing.assert_array_equal(C, full.C)
        np.testing.assert_array_equal(g2, full.g)
    # ρ = I_rotor · gear ratio²: 0.0003 · 50² = 0.75 kg·m² on joints 1, 2 (models/pa10.urdf)
    np.testing.assert_allclose(chain.reflected_inertia[:2], 0.75, rtol=1e-12)


def test_compiled_jacobian_and_bias_match_finite_differences():
    """J e_i = ∂p_E/∂q_i (linear rows), and J̇ v = d/ds (J(q + s v) v) at s = 0: central
    differences of the compiled model's own kinematics, an independent check of its
    derivatives."""
    chain = IdentifiedModel(IdentifiedModelConfig()).chain[0]
    eps = 1e-6
    for q, v in _States(seed=11, count=4):
        m = rigid_body.Evaluate(chain, q, v)
        for i in range(N):
            dq = np.zeros(N)
            dq[i] = eps
            p_plus = rigid_body.Evaluate(chain, q + dq, v).p_WE
            p_minus = rigid_body.Evaluate(chain, q - dq, v).p_WE
            np.testing.assert_allclose(m.J[:3, i], (p_plus - p_minus) / (2 * eps), atol=1e-8)
        Jv_plus = rigid_body.Evaluate(chain, q + eps * v, v).J @ v
        Jv_minus = rigid_body.Evaluate(chain, q - eps * v, v).J @ v
        np.testing.assert_allclose(m.Jdot_v, (Jv_plus - Jv_minus) / (2 * eps), atol=1e-6)


def test_chain_refuses_joints_that_are_not_a_serial_chain():
    plant = MultibodyPlant(time_step=0.0)
    instance = ParsePa10(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    joints = ArmJoints(plant, instance)
    tip = plant.GetFrameByName("tool_tip")
    with pytest.raises(ValueError, match=r"joints\[1\]: joint3 is not the plant's position 1"):
        rigid_body.ChainFromPlant(plant, context, [joints[0], joints[2]], tip)
