"""The scene of a run as the viewer (``viewer.html``) and the animations draw it: where the camera
looks, how each vehicle's body is oriented, where its rotors are, and the metre grid.

Both outputs take their geometry from here, so a frame of the MP4 and the viewer's default view of
the same sample put every body at the same pixel (:func:`project_to_canvas` is the viewer's own
camera, written once more in its JavaScript).

A vehicle is drawn as a quadrotor in the "+" layout of the MuJoCo plant's rigid bodies: two arms of
half-length :data:`ARM` along its body axes b1, b2 and a rotor disc of radius :data:`ROTOR` at each
arm's end.  Its body z axis is the thrust direction: r_i on attitude runs, u_i/|u_i| on force runs
(the results keep no yaw, so b1, b2 are those of the shortest rotation from e3 to it).
"""

from __future__ import annotations

import math

import numpy as np

from ..layout import Z

__all__ = ["ARM", "ROTOR", "HUB", "CAMERA", "WIDTH", "HEIGHT", "thrust_directions", "body_axes", "rotor_centres",
           "scene_box", "grid", "camera_eye", "project_to_canvas"]

ARM = 0.18  #: [m] half-length of a vehicle's arms (as the MuJoCo plant's rigid bodies)
ROTOR = 0.06  #: [m] radius of a rotor disc
HUB = 4  #: [px] radius of the dot at a vehicle's centre and at the load
# the default camera: azimuth and elevation [deg] about the scene's centre, distance in scene radii,
# vertical field of view [deg]; the canvas is WIDTH x HEIGHT pixels
CAMERA = {"azimuth": -60.0, "elevation": 25.0, "distance": 2.3, "fov": 45.0}
WIDTH, HEIGHT = 800, 600


def thrust_directions(z, u=None, zbar=None) -> tuple[np.ndarray, np.ndarray]:
    """Each vehicle's body z axis per sample (n, 3): r_i from ``zbar`` (attitude runs), else the
    direction of its force u_i (e3 where u_i = 0 or is not given)."""
    n = len(z)
    if zbar is not None:
        return (np.asarray(zbar[:, Z.size:Z.size + 3], float), np.asarray(zbar[:, Z.size + 3:Z.size + 6], float))
    out = []
    for block in (slice(0, 3), slice(3, 6)):
        d = np.tile([0.0, 0.0, 1.0], (n, 1)) if u is None else np.array(u[:, block], dtype=float)
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        good = (norm[:, 0] > 0) & np.isfinite(norm[:, 0])
        d[good] /= norm[good]
        d[~good] = [0.0, 0.0, 1.0]
        out.append(d)
    return out[0], out[1]


def body_axes(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body x and y axes (n, 3) of the shortest rotation taking e3 to the unit vectors ``d`` (n, 3)
    (Rodrigues: R = I + [k]x + [k]x² / (1 + c), k = e3 × d, c = e3 · d; half a turn about x at d = −e3)."""
    d = np.asarray(d, dtype=float).reshape(-1, 3)
    kx, ky, c = -d[:, 1], d[:, 0], d[:, 2]
    down = c < -1 + 1e-9
    w = 1.0 / np.where(down, 1.0, 1.0 + c)
    b1 = np.stack([1 - ky * ky * w, kx * ky * w, -ky], axis=1)
    b2 = np.stack([kx * ky * w, 1 - kx * kx * w, kx], axis=1)
    b1[down], b2[down] = [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]
    return b1, b2


def rotor_centres(p: np.ndarray, b1: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """The four rotor hubs (n, 4, 3) of vehicles at ``p`` (n, 3): the ends of the two arms."""
    return np.stack([p + ARM * b1, p + ARM * b2, p - ARM * b1, p - ARM * b2], axis=1)


def scene_box(points) -> tuple[np.ndarray, float]:
    """Centre and radius of everything drawn (``points`` (..., 3)): the camera frames them; no point
    frames the origin."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if not len(pts):
        return np.zeros(3), 0.5
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 0.5)


def grid(points, centre, radius) -> dict:
    """The ground grid: lines every metre covering the scene, at the half metre below the lowest
    point (at least 0.1 m below it); the z axis from there to the highest point, ticked every 0.5 m."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    low = float(pts[:, 2].min()) if len(pts) else 0.0
    high = float(pts[:, 2].max()) if len(pts) else 1.0
    r = 1.2 * radius
    return {"x": [math.floor(centre[0] - r), math.ceil(centre[0] + r)],
            "y": [math.floor(centre[1] - r), math.ceil(centre[1] + r)],
            "z0": math.floor((low - 0.1) * 2) / 2, "z1": math.ceil(high * 2) / 2}


def camera_eye(centre, radius, camera=CAMERA) -> np.ndarray:
    """Where the camera is: ``distance`` scene radii from the centre, at its azimuth and elevation."""
    az, el = np.radians(camera["azimuth"]), np.radians(camera["elevation"])
    return np.asarray(centre) + camera["distance"] * radius * np.array([np.cos(el) * np.cos(az),
                                                                         np.cos(el) * np.sin(az), np.sin(el)])


def project_to_canvas(points, centre, radius, camera=CAMERA, width=WIDTH, height=HEIGHT):
    """Pixel coordinates (..., 2) of 3-D points under the camera (the same formulas as the viewer's JS)."""
    az, el = np.radians(camera["azimuth"]), np.radians(camera["elevation"])
    eye_dir = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    forward = -eye_dir
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    eye = np.asarray(centre) + camera["distance"] * radius * eye_dir
    d = np.asarray(points, dtype=float) - eye
    xc, yc, zc = d @ right, d @ up, d @ forward
    f = (height / 2) / np.tan(np.radians(camera["fov"]) / 2)
    return np.stack([width / 2 + f * xc / zc, height / 2 - f * yc / zc], axis=-1)
