"""Perception without a simulator or ROS: camera model and the red-cap bottle detector.

Conventions: pixels ``(u, v)`` right/down with integer coordinates at pixel centres (OpenCV),
camera frame x right, y down, z forward; depth images hold camera-frame z in metres; the world
frame has z up (the bottle stands upright on a horizontal surface). The detector needs OpenCV
(``opencv-python-headless``) and numpy only.
"""
from ._bottle import BottleDetector, Detection
from ._camera import CameraModel
from ._draw import draw_detection

__all__ = ["CameraModel", "BottleDetector", "Detection", "draw_detection"]
