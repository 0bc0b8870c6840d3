"""pndmp_kinematics: a robot arm's kinematics from its own URDF (no ROS, no simulator).

The URDF text is what ``robot_state_publisher`` publishes on ``robot_description``
(``std_msgs/String``, transient local). Lengths in metres, angles in radians, times in
seconds; orientations are unit quaternions (x, y, z, w), the ROS order.

Public API::

    KinematicChain.from_urdf(urdf, base_link, tip_link)   the chain between two links
        .joint_names, .joint_types, .lower, .upper        the joints from the base
        .forward(q) -> (position, quaternion)             one (n_joints,) or many (n, n_joints)
        .jacobian(q) -> (6, n_joints)                     base frame, [linear; angular]
        .inverse_path(positions, orientations, initial, times=...) -> JointPath
    solve_path                                            the same IK, as a function
    joint_velocities(times, positions)                    continuous (cubic-spline) velocities
    UnreachableWaypointError, URDFError                   the errors (both ValueError)
"""
from ._chain import KinematicChain
from ._ik import JointPath, UnreachableWaypointError, solve_path
from ._rotations import matrix_to_quaternion, quaternion_angle, quaternion_to_matrix
from ._urdf import URDFError
from ._velocity import joint_velocities

__all__ = ["KinematicChain", "JointPath", "UnreachableWaypointError", "URDFError",
           "solve_path", "joint_velocities", "matrix_to_quaternion", "quaternion_to_matrix",
           "quaternion_angle"]
