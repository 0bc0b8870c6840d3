"""pndmp_sim_bridge: the PyBullet Panda grasp scene, playback, collisions and camera (no ROS).

World frame z up with the table top at z = 0; trajectories are 3-D positions of the Panda's
grasp target (panda_grasptarget) with the hand pointing down; lengths in metres, angles in
radians, times in seconds. Contacts carry normals from the robot into the obstacle.
"""
from ._bridge import PandaExecutor, SimBridgeCore
from ._camera import OverheadCamera
from ._frame import TaskFrame
from ._playback import PlaybackResult, WaypointContact, play_path, solve_ik, solve_path_ik
from ._scene import DOWN_EULER, GraspScene, SceneConfig, cell_center

__all__ = [
    "GraspScene", "SceneConfig", "cell_center", "DOWN_EULER",
    "play_path", "solve_ik", "solve_path_ik", "PlaybackResult", "WaypointContact",
    "OverheadCamera", "SimBridgeCore", "PandaExecutor", "TaskFrame",
]
