"""The simulated arm, geophone and soil plant against independent calculations."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from action_templates.bodies import GeophoneGeometry
from action_templates.control.factory import make_controller
from action_templates.control.geometry import orientation_error
from action_templates.control.state import CartesianTarget
from action_templates.description.robot import resolve_robot
from action_templates.experiment.insertion import InsertionSettings, bench_robot, run_insertion
from action_templates.experiment.suite import SuiteSettings, feed_forward_law, soil_truth
from action_templates.robot.kinematics import DOWN, Kinematics
from action_templates.robot.loop import _JointPath, _time_on_path
from action_templates.sim.arm import Arm, clip_torque
from action_templates.sim.camera import render_rgb
from action_templates.sim.world import World
from action_templates.soil.parameters import resolve_soil

ROBOT = resolve_robot(None)
TIP = Kinematics(ROBOT).nominal_tip
READY_POSTURE = Kinematics(ROBOT).ready


def _turned(x: float, y: float, z: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """Return a rover position and a rotation matrix turned by ``yaw`` (rad)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([x, y, z]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture
def world():
    with World(9.80665) as w:
        yield w


@pytest.mark.parametrize("base_yaw", [0.0, 1.2], ids=["base-straight", "base-turned"])
def test_jacobian_matches_finite_differences_of_forward_kinematics(world, base_yaw):
    arm = Arm(world.client, ROBOT)
    arm.place(*_turned(1.0, 2.0, 0.0, base_yaw))
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = READY_POSTURE + rng.uniform(-0.4, 0.4, 7)
        j = arm.jacobian(q, TIP)
        h = 1e-3  # PyBullet reports link poses in single precision: not smaller
        numeric = np.zeros((6, 7))
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = h
            arm.reset(q + dq)
            p_plus, r_plus = arm.point_pose(TIP)
            arm.reset(q - dq)
            p_minus, r_minus = arm.point_pose(TIP)
            numeric[:3, k] = (p_plus - p_minus) / (2 * h)
            # Angular: the rotation vector between the two orientations over 2h.
            numeric[3:, k] = orientation_error(r_plus, r_minus) / (2 * h)
        np.testing.assert_allclose(j, numeric, atol=2e-4)
        assert np.abs(j).max() > 0.1


@pytest.mark.parametrize("held", [False, True], ids=["empty", "payload"])
def test_the_arm_model_matches_pybullets_own_dynamics(world, held):
    """The compiled chain against PyBullet's Jacobian, mass matrix and inverse dynamics
    (queried directly), on a turned and shifted base, with and without a payload."""
    arm = Arm(world.client, ROBOT)
    arm.place(*_turned(0.4, -1.1, 0.05, 1.8))
    payload, com = (0.27, np.array([0.01, -0.02, 0.12])) if held else (0.0, np.zeros(3))
    arm.set_payload(payload, com)
    rng = np.random.default_rng(11)
    lower, upper = arm.joint_limits()
    client = world.client
    _, base_orientation = pybullet.getBasePositionAndOrientation(arm.body, physicsClientId=client)
    turn = np.array(pybullet.getMatrixFromQuaternion(base_orientation)).reshape(3, 3)
    for _ in range(5):
        q, dq = rng.uniform(0.9 * lower, 0.9 * upper), rng.normal(0.0, 1.0, 7)
        arm.reset(q, dq)
        position, orientation, jacobian, mass, bias, twist = arm.terms(q, dq, TIP)
        linear, angular = pybullet.calculateJacobian(
            arm.body, 6, TIP.tolist(), q.tolist(), [0.0] * 7, [0.0] * 7, physicsClientId=client
        )
        expected = np.vstack([turn @ np.array(linear), turn @ np.array(angular)])
        np.testing.assert_allclose(jacobian, expected, atol=1e-12)
        np.testing.assert_allclose(
            mass,
            pybullet.calculateMassMatrix(arm.body, q.tolist(), physicsClientId=client),
            atol=1e-12,
        )
        inverse = pybullet.calculateInverseDynamics(
            arm.body, q.tolist(), dq.tolist(), [0.0] * 7, physicsClientId=client
        )
        weight = np.zeros(7)
        if held:  # the payload's weight, through PyBullet's Jacobian at its centre of mass
            linear, _ = pybullet.calculateJacobian(
                arm.body,
                6,
                com.tolist(),
                q.tolist(),
                [0.0] * 7,
                [0.0] * 7,
                physicsClientId=client,
            )
            weight = (turn @ np.array(linear)).T @ np.array([0.0, 0.0, payload * 9.80665])
        np.testing.assert_allclose(bias, np.array(inverse) + weight, atol=1e-10)
        np.testing.assert_allclose(twist, jacobian @ dq, atol=1e-12)
        state = pybullet.getLinkState(
            arm.body, 6, computeForwardKinematics=True, physicsClientId=client
        )
        flange = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        np.testing.assert_allclose(position, np.array(state[4]) + flange @ TIP, atol=1e-6)
        assert abs(abs(float(np.dot(orientation, state[5]))) - 1.0) < 1e-6


def test_bias_torque_holds_the_arm_still(world):
    arm = Arm(world.client, ROBOT)
    arm.reset(READY_POSTURE)
    for _ in range(500):
        q, dq = arm.joint_state()
        arm.apply_torque(arm.bias_torque(q, dq))
        world.step()
    q, dq = arm.joint_state()
    assert np.abs(q - READY_POSTURE).max() < 1e-4
    # An analytic free fall: without the torques the arm sags.
    arm.reset(READY_POSTURE)
    for _ in range(100):
        arm.apply_torque(np.zeros(7))
        world.step()
    assert np.abs(arm.joint_state()[0] - READY_POSTURE).max() > 0.01


def test_torque_command_steps_the_arm_as_pybullets_torque_call_by_keywords():
    """The torque command passes PyBullet's call its unread targets and gains by position
    (zeros): the arm moves as under the documented ``forces=`` call, bit for bit."""
    torques = np.random.default_rng(3).normal(0.0, 20.0, (300, 7))
    trajectories = []
    for by_keywords in (False, True):
        with World(9.80665) as world:
            arm = Arm(world.client, ROBOT)
            arm.reset(READY_POSTURE)
            command = arm.torque_command()
            for torque in torques:
                if by_keywords:
                    clipped = np.clip(torque, -arm.torque_limits_nm, arm.torque_limits_nm)
                    pybullet.setJointMotorControlArray(
                        arm.body,
                        arm.joints,
                        pybullet.TORQUE_CONTROL,
                        forces=clipped.tolist(),
                        physicsClientId=world.client,
                    )
                else:
                    command(torque)
                world.step()
            trajectories.append(np.concatenate(arm.joint_state()))
    assert np.abs(trajectories[0][:7] - READY_POSTURE).max() > 0.01  # the torques moved it
    np.testing.assert_array_equal(trajectories[0], trajectories[1])


@pytest.fixture
def docked(clay):
    """The bench: the rover's arm holding a docked geophone with its tip on the surface."""
    robot = bench_robot(clay[0])
    start = np.array([0.55, 0.0, robot.height_at(0.55, 0.0)])
    q0 = robot.reach(start, DOWN, TIP)
    robot.scene.arm.reset(q0)
    robot.end_effector.hand_over("g1")
    yield robot, robot.scene.geophones["g1"], start, q0
    robot.close()


def test_docked_geophone_tip_is_the_tool_point(docked):
    robot, geophone, start, _ = docked
    np.testing.assert_allclose(geophone.tip(), start, atol=1e-6)
    np.testing.assert_allclose(robot.robot_state().position, start, atol=1e-6)
    assert geophone.mass_kg == pytest.approx(0.265)
    assert geophone.tilt_deg() < 1e-3


@pytest.mark.parametrize("axis", [0, 2])
def test_impedance_free_space_step_is_well_damped(docked, axis):
    robot, _, start, q0 = docked
    controller = make_controller("impedance", q0, None, float(start[2]))  # no soil acts yet
    goal = start.copy()
    goal[axis] += 0.01
    path = []

    def watch(t, state, output, target) -> None:
        path.append(state.position[axis] - start[axis])

    robot.motion.follow(controller, lambda t: CartesianTarget(goal, DOWN), 1.5, on_step=watch)
    path = np.array(path)
    overshoot = (path.max() - 0.01) / 0.01
    assert overshoot < 0.05
    assert path[-1] == pytest.approx(0.01, abs=1e-4)
    assert np.argmax(path > 0.009) < 400  # 90 % within 0.4 s: damped, not sluggish


@pytest.fixture(scope="module")
def clay():
    soil = resolve_soil("clay_particles")
    settings = SuiteSettings()
    truth = soil_truth(soil, settings)
    law, _ = feed_forward_law(soil, truth, settings)
    return truth, law


@pytest.mark.parametrize(
    ("depth_m", "stands"), [(0.09, True), (0.01, False)], ids=["firm", "shallow"]
)
def test_soil_plant_holds_a_deep_geophone_and_lets_a_shallow_one_tilt(clay, depth_m, stands):
    truth, law = clay
    settings = InsertionSettings(
        depth_m=depth_m, hold_s=0.3, release=True, release_impulse_nms=(0.002, 0.0)
    )
    result = run_insertion("impedance_ff", truth, law, settings)
    assert result.released
    if stands:
        assert result.final_tilt_deg < 1.0
    else:
        assert result.final_tilt_deg > 7.0


def test_a_released_geophone_without_a_kick_stands(clay):
    truth, law = clay
    settings = InsertionSettings(depth_m=0.03, hold_s=0.3, release=True)
    assert run_insertion("impedance_ff", truth, law, settings).final_tilt_deg < 0.1


@pytest.mark.parametrize("controller", ["state_space", "impedance", "impedance_ff"])
def test_short_insertion_per_controller(clay, controller):
    truth, law = clay
    settings = InsertionSettings(depth_m=0.03, hold_s=0.4)
    result = run_insertion(
        controller, truth, law if controller == "impedance_ff" else None, settings
    )
    m = result.metrics
    assert m.peak_force_n > 0.5
    expected_lag_mm = 1000 * truth.law.force(0.03) / 1000.0  # F / K for plain impedance
    if controller == "state_space":
        assert m.steady_state_error_mm < 0.1
    elif controller == "impedance":
        assert m.steady_state_error_mm == pytest.approx(expected_lag_mm, rel=0.35)
    else:
        assert m.steady_state_error_mm < 0.3 * expected_lag_mm
        assert m.mean_spring_force_n < 0.25 * m.mean_force_n


def _planted(truth, depth_m: float = 0.09):
    """A geophone standing upright in the soil, its spike pushed ``depth_m`` in already."""
    robot = bench_robot(truth)
    housing = np.array([0.55, 0.0, -depth_m - GeophoneGeometry().spike_tip_z])
    geophone = robot.scene.add_geophone("g", housing, np.array([0.0, 0.0, 0.0, 1.0]))
    plant = robot.scene.start_soil("g")
    plant.state.hole_depth_m = depth_m
    return robot, geophone, plant


def _tilt_under(robot, geophone, moment_nm: float, seconds: float) -> list[float]:
    """Apply a moment about y every step; return the tilt (degrees) every 0.1 s."""
    scene, tilts = robot.scene, []
    for i in range(round(seconds / scene.timestep_s)):
        geophone.kick(np.array([0.0, moment_nm * scene.timestep_s, 0.0]), scene.timestep_s)
        q, dq = scene.arm.joint_state()
        scene.step(scene.arm.bias_torque(q, dq))
        if i % 100 == 99:
            tilts.append(geophone.tilt_deg())
    return tilts


def test_a_planted_spike_rocks_at_the_free_winkler_stiffness(clay):
    """A small moment M tilts a free spike of embedded length L by M / (n_h L⁴/36 − m g h):
    the coupled lateral and rocking springs, not the n_h L⁴/4 of a spike held at the
    surface (9 times stiffer); m g h is the geophone's own weight leaning over."""
    truth, _ = clay
    robot, geophone, plant = _planted(truth)
    try:
        length = 0.09
        moment = 0.02 * truth.strength.moment_capacity_nm(length)  # elastic in every layer
        tilt = _tilt_under(robot, geophone, moment, 1.0)[-1]
        n_h = plant.subgrade_n_m3
        com_above = GeophoneGeometry().spike_tip_z + length
        lever = geophone.com_base_m[2] + com_above  # centre of mass over the surface, m
        stiffness = n_h * length**4 / 36.0 - geophone.mass_kg * 9.80665 * lever
        assert np.radians(tilt) == pytest.approx(moment / stiffness, rel=0.1)
        assert np.all(plant.state.gaps_m == 0.0)  # nothing yielded
    finally:
        robot.close()


def test_a_planted_spike_overturns_past_the_two_sided_short_pile_capacity(clay):
    """Broms' reaction on both sides of a rotation point at L/√2: a free short spike in a
    cohesionless soil carries M_u = (1 − 1/√2) K_p γ B L³ under a moment alone."""
    truth, _ = clay
    capacity = truth.strength.moment_capacity_nm(0.09)
    strength = truth.strength
    hand = (1 - 1 / np.sqrt(2)) * strength.passive_coefficient * strength.unit_weight_n_m3
    hand *= strength.width_m * 0.09**3
    assert capacity == pytest.approx(hand + 2.25 * strength.cohesion_pa * 0.008 * 0.09**2)
    tilts = {}
    for share in (0.6, 1.3):
        robot, geophone, _ = _planted(truth)
        try:
            tilts[share] = _tilt_under(robot, geophone, share * capacity, 1.5)
        finally:
            robot.close()
    assert tilts[0.6][-1] < 5.0 and tilts[0.6][-1] - tilts[0.6][-6] < 0.2  # it stands
    assert tilts[1.3][-1] > 20.0  # it goes over


def test_on_a_sloped_site_the_surface_is_the_terrains_plane(clay):
    """A 10° slope rising to the east: the plant takes the terrain's plane at the site, so a
    vertical spike with its tip 90 mm below that plane is 90 mm deep (not the depth below a
    level surface through the tip's start), and it stands there, held by the soil."""
    import math

    from action_templates.sim.scene import DeploymentScene

    truth, _ = clay
    rise = math.tan(math.radians(10.0))
    scene = DeploymentScene(ROBOT, 9.80665, lambda x, y: truth, [], height_at=lambda x, y: rise * x)
    try:
        tip = np.array([0.55, 0.0, rise * 0.55 - 0.09])
        housing = tip - np.array([0.0, 0.0, GeophoneGeometry().spike_tip_z])
        geophone = scene.add_geophone("g", housing, np.array([0.0, 0.0, 0.0, 1.0]))
        plant = scene.start_soil("g")
        plant.state.hole_depth_m = 0.09
        assert plant.surface_gradient == pytest.approx([rise, 0.0], abs=1e-9)
        assert plant.depth_m == pytest.approx(0.09, abs=1e-6)
        assert plant.surface_at(0.65, 0.0) == pytest.approx(rise * 0.65)
        for _ in range(1000):
            q, dq = scene.arm.joint_state()
            scene.step(scene.arm.bias_torque(q, dq))
        assert geophone.tilt_deg() < 1.0
        assert plant.depth_m == pytest.approx(0.09, abs=0.002)
    finally:
        scene.close()


def test_a_frozen_geophone_leaves_the_simulation_and_thaws_as_it_was(clay):
    """A deployed geophone frozen: no plant steps for it, its body leaves PyBullet (a camera
    still sees it drawn where it stood), its pose holds exactly under a kick; thawed, its own
    soil plant (with the soil's memory) acts again and the kick moves it."""
    robot, geophone, plant = _planted(clay[0])
    scene = robot.scene
    client = scene.world.client
    position = geophone.pose()[0]
    eye = position + np.array([0.25, 0.1, 0.1])

    def picture():
        with scene.camera_view(float(position[0]), float(position[1])):
            return render_rgb(client, eye, position, 64, 48, 50.0).astype(float)

    try:
        plant.state.gaps_m[:] = 0.001  # the soil's memory, to find again
        seen = picture()
        bodies = pybullet.getNumBodies(physicsClientId=client)
        scene.freeze("g")
        assert "g" not in scene.plants and geophone.frozen
        assert pybullet.getNumBodies(physicsClientId=client) == bodies - 1  # drawn for views
        drawn = picture()
        assert pybullet.getNumBodies(physicsClientId=client) == bodies - 1

        def housing(image):  # pixels of the orange housing
            r, g, b = image[..., 0], image[..., 1], image[..., 2]
            return int(np.count_nonzero((r > g + 20) & (g > b + 20)))

        assert housing(seen) > 50
        assert abs(housing(drawn) - housing(seen)) <= 0.05 * housing(seen)
        assert np.abs(drawn - seen).mean() < 2.0  # drawn as it stood (0–255 a channel)
        before = geophone.pose()
        geophone.kick(np.array([0.01, 0.0, 0.0]), scene.timestep_s)
        for _ in range(300):
            q, dq = scene.arm.joint_state()
            scene.step(scene.arm.bias_torque(q, dq))
        after = geophone.pose()
        assert np.allclose(before[0], after[0]) and np.allclose(before[1], after[1])
        scene.thaw("g")
        assert scene.plants["g"] is plant and plant.state.gaps_m[0] == 0.001
        _tilt_under(robot, geophone, 0.02, 0.3)
        assert geophone.tilt_deg() > 0.01
    finally:
        robot.close()


def test_a_saved_state_comes_back(clay):
    """World.save_state / restore_state (the benchmark times every run from one state)."""
    robot, geophone, _ = _planted(clay[0], depth_m=0.0)
    try:
        world = robot.scene.world
        saved = world.save_state()
        before = geophone.pose()[0]
        for _ in range(200):  # nothing holds it: it falls
            world.step()
        assert geophone.pose()[0][2] < before[2] - 0.05
        world.restore_state(saved)
        assert np.allclose(geophone.pose()[0], before)
    finally:
        robot.close()


def test_the_racks_geophones_ride_out_of_the_simulation_until_grasped():
    """A geophone in the rack has no body (a constrained one cost every step 3.9 µs): it
    rides where its slot goes, a camera still sees it, and a grasp brings it back to life."""
    from action_templates.sim.scene import DeploymentScene

    scene = DeploymentScene(ROBOT, 1.62, lambda x, y: None, [])
    try:
        client = scene.world.client
        bodies = pybullet.getNumBodies(physicsClientId=client)
        assert scene.load_into_rack("g1") == 0 and scene.load_into_rack("g2") == 1
        assert pybullet.getNumBodies(physicsClientId=client) == bodies
        scene.set_base_pose(2.0, 1.0, 0.5)
        for name, slot in scene.rack.items():
            position, orientation = scene.geophones[name].pose()
            expected_position, expected_orientation = scene.slot_pose(slot)
            np.testing.assert_allclose(position, expected_position, atol=1e-12)
            np.testing.assert_allclose(orientation, expected_orientation, atol=1e-12)
            assert np.hypot(*(position[:2] - [2.0, 1.0])) < 1.0  # on the rover, not at 0, 0
        with scene.camera_view(2.0, 1.0):
            assert pybullet.getNumBodies(physicsClientId=client) == bodies + 3
        scene.grasp("g1")
        assert "g1" not in scene.rack and not scene.geophones["g1"].frozen
        assert scene.geophones["g2"].frozen
        assert pybullet.getNumBodies(physicsClientId=client) == bodies + 1
        position, _ = pybullet.getBasePositionAndOrientation(
            scene.geophones["g1"].body, physicsClientId=client
        )
        np.testing.assert_allclose(position, scene.slot_pose(0)[0], atol=1e-9)  # where it rode
    finally:
        scene.close()


def test_a_drive_rolls_along_its_way_and_turns_on_the_spot():
    """Three metres east, a quarter turn, four north, a quarter turn to face west: 7 m of
    roll and two quarter turns of the wheels about the centre, at the wheels' speed."""
    import math

    from action_templates.sim.drive import Drive

    speed, radius = 0.5, 0.8
    drive = Drive.along((0.0, 0.0, 0.0), [(3.0, 0.0), (3.0, 4.0)], math.pi, speed, radius)
    assert drive.rolled_m == pytest.approx(7.0)
    assert drive.duration_s == pytest.approx((7.0 + radius * math.pi) / speed)
    assert drive.pose_at(3.0) == pytest.approx((1.5, 0.0, 0.0))  # half way along the first
    in_turn = (3.0 + radius * math.pi / 4) / speed  # half way round the first turn
    assert drive.pose_at(in_turn) == pytest.approx((3.0, 0.0, math.pi / 4))
    x, y, yaw = drive.pose_at(drive.duration_s + 1.0)
    assert (x, y, math.cos(yaw), math.sin(yaw)) == pytest.approx((3.0, 4.0, -1.0, 0.0), abs=1e-12)
    # Turns go the short way: from 3.0 rad to face −3.0 rad is 0.28 rad, not 6.
    short = Drive.along((0.0, 0.0, 3.0), [(math.cos(-3.0), math.sin(-3.0))], -3.0, speed, radius)
    assert short.duration_s == pytest.approx((1.0 + radius * (2 * math.pi - 6.0)) / speed)


def test_the_commanded_torque_is_clipped_as_numpy_clips():
    """The compiled clip gives np.clip's numbers: inside, at and beyond ±limit, and NaN."""
    rng = np.random.default_rng(2)
    limits = np.array([176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0])
    torque = rng.normal(0.0, 150.0, 7)
    torque[[1, 4]] = [-176.0, np.nan]
    clipped = np.zeros(7)
    clip_torque(torque, limits, clipped)
    np.testing.assert_array_equal(clipped, np.clip(torque, -limits, limits))
    assert np.any(np.abs(torque) > limits)  # the draw reaches beyond a limit


def test_a_joint_paths_torque_is_the_computed_torque_towards_its_point():
    """The compiled path kernel gives, bit for bit, the computed torque towards the
    minimum-jerk path's q, q̇, q̈ evaluated with numpy; a path of infinite duration holds
    the start with zero rates."""
    from action_templates.control.joint import JointController, minimum_jerk

    kinematics = Kinematics(ROBOT)
    rng = np.random.default_rng(4)
    controller = JointController()
    for _ in range(50):
        state = kinematics.state(READY_POSTURE + rng.normal(0.0, 0.2, 7), TIP)
        start, goal = rng.normal(0.0, 1.0, 7), rng.normal(0.0, 1.0, 7)
        duration, t = rng.uniform(0.5, 3.0), rng.uniform(-0.1, 3.3)
        s, ds, dds = minimum_jerk(duration, t)
        delta = goal - start
        expected = controller.torque(state, start + s * delta, ds * delta, dds * delta)
        got = controller.path_torque(state, start, delta, s, ds, dds)
        np.testing.assert_array_equal(got, expected)
    zero = np.zeros(7)
    held = controller.path_torque(state, start, zero, *minimum_jerk(np.inf, 1.0))
    np.testing.assert_array_equal(held, controller.torque(state, start, zero, zero))
    assert minimum_jerk(2.0, 1.0) == (0.5, 0.9375, 0.0)  # half way: half covered, fastest


@pytest.mark.parametrize("name", ["state_space", "impedance_ff"])
def test_a_fused_step_drives_the_arm_as_the_state_and_the_command_apart(docked, clay, name):
    """Without a stop test the loop reads the arm's state and computes the command in one
    compiled call (``compiled_step``); with one, apart: the same torques and path, bit for
    bit."""
    robot, _, start, q0 = docked
    goal = start + np.array([0.004, 0.0, -0.01])
    saved = robot.scene.world.save_state()
    runs: list[list[list[float]]] = []
    for stop_when in (None, lambda state: False):
        robot.scene.world.restore_state(saved)
        controller = make_controller(name, q0, clay[1], float(start[2]), robot.gains)
        seen: list[list[float]] = []
        runs.append(seen)

        def watch(t, state, output, target, seen=seen) -> None:
            seen.append([*state.packed, *output.torque, output.spring_z, output.feed_forward_z])

        robot.motion.line(goal, DOWN, 0.05, controller, 0.1, watch, stop_when)
    fused, apart = np.array(runs[0]), np.array(runs[1])
    assert make_controller(name, q0, clay[1], float(start[2])).compiled_step(1e-3) is not None
    assert np.abs(fused[-1, :3] - fused[0, :3]).max() > 0.01  # the joints moved
    np.testing.assert_array_equal(fused, apart)


def test_a_learning_feed_forward_takes_the_state_and_the_command_apart(clay):
    """impedance_aff updates its θ from each state in Python: no fused step."""
    controller = make_controller("impedance_aff", READY_POSTURE, clay[1], 0.0)
    assert controller.compiled_step(1e-3) is None


def test_a_fused_joint_move_drives_the_arm_as_the_path_and_the_reading_apart(docked):
    """A joint move's step (minimum-jerk path, computed torque, clip) fused with the arm's
    state gives the numbers of the state read and the path's command apart, bit for bit."""
    robot, _, _, q0 = docked
    goal = q0 + np.array([0.2, -0.1, 0.1, 0.15, -0.2, 0.1, 0.3])
    saved = robot.scene.world.save_state()
    runs: list[list[list[float]]] = []
    for stop_when in (None, lambda state: False):
        robot.scene.world.restore_state(saved)
        path = _JointPath(robot.motion.joint_controller, q0.copy(), goal, 0.3)
        seen: list[list[float]] = []
        runs.append(seen)

        def watch(t, state, output, target, seen=seen) -> None:
            seen.append([*state.packed, *output.torque])

        robot.motion.follow(path, _time_on_path, 0.4, watch, stop_when)
    fused, apart = np.array(runs[0]), np.array(runs[1])
    assert np.abs(fused[-1, :7] - q0).max() > 0.1  # the joints moved
    np.testing.assert_array_equal(fused, apart)
