"""A small Stage world written by the tests themselves, with its walls as line segments.

A 6 m x 4 m room (walls 0.1 m thick) with one box inside, drawn as a binary PGM at 0.05 m
per pixel; the world's resolution (Stage's cell) is the pixel unless asked otherwise. The
walls' faces that the laser can see are returned as segments, for an independent reference.
"""
import os

import numpy as np

PIXEL = 0.05
ROOM = (6.0, 4.0)
WALL = 0.1
BOX = (1.0, -0.5, 1.5, -0.2)          # x0, y0, x1, y1
ROBOT_POSE = (-1.0, 0.3, 20.0)        # x, y, yaw in degrees
LASER_POSE = (0.1, 0.0, 0.0)          # on the robot
ROBOT_HEIGHT = 0.25

WORLD_TEMPLATE = """# written by test/lab3_testing/stage_world.py
define testlaser ranger
(
  sensor( range [ 0.0 {range_max} ] fov {fov} samples {samples} )
  color "black"
)
define testbot position
(
  size [ 0.30 0.30 {height} ]
  drive "diff"
  testlaser( pose [ {lx} {ly} 0.0 {la} ] )
)
define floorplan model ( color "gray30" boundary 0 ranger_return 1 )
resolution {resolution}
interval_sim 100
window ( size [ 400 300 ] scale 50 )
floorplan ( bitmap "room.pgm" size [ {width} {depth} 0.5 ] pose [ 0 0 0 0 ] )
testbot( pose [ {rx} {ry} 0 {ra} ] name "robot" )
"""


def room_image():
    """Return the room as uint8 (0 = wall), row 0 at +y."""
    cols, rows = int(round(ROOM[0] / PIXEL)), int(round(ROOM[1] / PIXEL))
    x = (np.arange(cols) + 0.5) * PIXEL - ROOM[0] / 2.0
    y = ROOM[1] / 2.0 - (np.arange(rows) + 0.5) * PIXEL
    x, y = np.meshgrid(x, y)
    solid = ((np.abs(x) > ROOM[0] / 2.0 - WALL) | (np.abs(y) > ROOM[1] / 2.0 - WALL)
             | ((x > BOX[0]) & (x < BOX[2]) & (y > BOX[1]) & (y < BOX[3])))
    return np.where(solid, 0, 255).astype(np.uint8)


def write_test_world(directory, range_max=8.0, fov=270.0, samples=271, resolution=PIXEL):
    """Write room.pgm and room.world into ``directory``; return the world's path."""
    image = room_image()
    with open(os.path.join(directory, 'room.pgm'), 'wb') as handle:
        handle.write(b'P5\n%d %d\n255\n' % (image.shape[1], image.shape[0]))
        handle.write(image.tobytes())
    path = os.path.join(directory, 'room.world')
    with open(path, 'w') as handle:
        handle.write(WORLD_TEMPLATE.format(
            range_max=range_max, fov=fov, samples=samples, height=ROBOT_HEIGHT,
            lx=LASER_POSE[0], ly=LASER_POSE[1], la=LASER_POSE[2], resolution=resolution,
            width=ROOM[0], depth=ROOM[1], rx=ROBOT_POSE[0], ry=ROBOT_POSE[1],
            ra=ROBOT_POSE[2]))
    return path


def wall_segments():
    """Return the (S, 4) faces of the room's walls and of the box, world frame."""
    half_x, half_y = ROOM[0] / 2.0 - WALL, ROOM[1] / 2.0 - WALL
    x0, y0, x1, y1 = BOX
    return np.array([
        [-half_x, -half_y, half_x, -half_y], [half_x, -half_y, half_x, half_y],
        [half_x, half_y, -half_x, half_y], [-half_x, half_y, -half_x, -half_y],
        [x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]])


def distance_to_walls(points):
    """Return each (N, 2) point's distance to the nearest wall face or box face."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    best = np.full(points.shape[0], np.inf)
    for x0, y0, x1, y1 in wall_segments():
        start = np.array([x0, y0])
        along = np.array([x1 - x0, y1 - y0])
        fraction = np.clip((points - start) @ along / (along @ along), 0.0, 1.0)
        nearest = start + fraction[:, None] * along
        best = np.minimum(best, np.hypot(*(points - nearest).T))
    return best
