"""Renders as synthetic calibration data: OpenCV recovers the camera matrix of the sidecar.

A checkerboard chart (exact geometry, 10 x 8 squares of 25 mm on a bright border) is
rendered through a thin lens from several camera poses; OpenCV's calibrateCameraExtended
on the detected corners must give fx, fy, cx, cy within 3 of its reported standard
deviations of the camera matrix that imageform.scene.predict.opencv_intrinsics predicts,
and distortion coefficients within 3 of theirs of zero.
"""

import numpy as np
import pytest

import imageform as imf
from imageform.scene.predict import opencv_intrinsics

cv2 = pytest.importorskip("cv2")

SQUARE = 25.0  # mm
INNER = (9, 7)


def chart_scene(position, look_at, up=(0, 1, 0)):
    return {
        "render": {"spp": 16, "seed": 0, "integrator": "path"},
        "camera": {"type": "thin_lens", "position": list(position), "look_at": list(look_at), "up": list(up),
                   "focal_length": 16, "f_number": 11, "focus_distance": 600,
                   "film": {"width": 9.6, "height": 7.2, "pixels": [640, 480]}},
        "objects": [
            {"type": "plane", "center": [0, 0, 600], "size": [10 * SQUARE, 8 * SQUARE],
             "pattern": {"type": "checker", "period": SQUARE, "low": 5, "high": 100}, "emissive": True},
            {"type": "plane", "center": [0, 0, 601], "size": [600, 500], "luminance": 100},
        ],
    }


POSES = [((0, 0, 0), (0, 0, 600)), ((120, 60, 20), (10, 0, 600)), ((-150, -40, 0), (-10, 10, 600)),
         ((60, -120, 40), (0, -10, 600)), ((-80, 130, -30), (15, 5, 600)), ((160, 10, 60), (0, 20, 600)),
         ((0, 170, 0), (0, 0, 600)), ((-170, -90, 10), (0, 0, 600))]


def test_calibrate_camera_recovers_k():
    object_points = np.zeros((INNER[0] * INNER[1], 3), np.float32)
    object_points[:, :2] = np.mgrid[0:INNER[0], 0:INNER[1]].T.reshape(-1, 2) * SQUARE
    found_obj, found_img = [], []
    expected = None
    for position, look_at in POSES:
        scene = imf.load_scene(chart_scene(position, look_at))
        image = imf.render(scene)
        expected = np.array(opencv_intrinsics(scene)["camera_matrix"])
        gray = np.clip(image.data / image.data.max() * 255, 0, 255).astype(np.uint8)
        ok, corners = cv2.findChessboardCorners(gray, INNER)
        if not ok:
            continue
        corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1),
                                   (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4))
        found_obj.append(object_points)
        found_img.append(corners)
    assert len(found_img) >= 6, f"corners found in only {len(found_img)} of {len(POSES)} views"
    rms, k, dist, _, _, std_intrinsics, _, _ = cv2.calibrateCameraExtended(
        found_obj, found_img, (640, 480), None, None)
    sigma = std_intrinsics.ravel()[:4]  # fx, fy, cx, cy
    measured = np.array([k[0, 0], k[1, 1], k[0, 2], k[1, 2]])
    truth = np.array([expected[0, 0], expected[1, 1], expected[0, 2], expected[1, 2]])
    assert rms < 0.2, rms
    assert np.all(np.abs(measured - truth) <= 3 * sigma + 1e-9), (measured, truth, sigma)
    # the ideal lens has no distortion: every coefficient within 3 of its standard deviations
    dist_sigma = std_intrinsics.ravel()[4:4 + dist.size]
    assert np.all(np.abs(dist.ravel()) <= 3 * dist_sigma + 1e-6), (dist.ravel(), dist_sigma)
