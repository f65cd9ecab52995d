"""The robot runtime over the simulated world: the one control loop, belief, perception and
kinematics (:mod:`.runtime`, which needs PyBullet), and the robot's fixed frames
(:mod:`.frames`, plain numbers)."""
