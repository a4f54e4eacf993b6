"""Small Mitsuba scene fragments for the camera tests (default pose: camera at the origin looking along +z)."""

import numpy as np

BLACK = {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}}


def facing_camera(mi, centre, half_width, half_height=None):
    """to_world of a rectangle (or disk) at ``centre`` whose emitting side faces the camera (-z)."""
    half_height = half_width if half_height is None else half_height
    return (mi.ScalarTransform4f().translate(list(centre)).rotate([0, 1, 0], 180)
            .scale([half_width, half_height, 1.0]))


def uniform_wall(mi, distance, half_size, luminance):
    return {"wall": {"type": "rectangle", "to_world": facing_camera(mi, (0, 0, distance), half_size),
                     "emitter": {"type": "area", "radiance": {"type": "uniform", "value": luminance}},
                     "bsdf": BLACK}}


def pattern_scene(mi, distance=0.6, half_size=0.16, squares=5):
    """A checkerboard of emitting squares and a bright disk nearer the camera, off axis.

    No symmetry to hide orientation or mapping errors. Made of uniform emitters
    (Mitsuba's checkerboard texture cannot be sampled spectrally, which light
    tracing needs).
    """
    scene = {}
    side = 2 * half_size / squares
    for i in range(squares):
        for j in range(squares):
            centre = (0.01 - half_size + (i + 0.5) * side, -0.005 - half_size + (j + 0.5) * side, distance)
            scene[f"square_{i}_{j}"] = {
                "type": "rectangle", "to_world": facing_camera(mi, centre, side / 2),
                "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 100.0 if (i + j) % 2 else 20.0}},
                "bsdf": BLACK}
    scene["disk"] = {"type": "disk", "to_world": facing_camera(mi, (-0.03, 0.02, 0.4), 0.012),
                     "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 400.0}}, "bsdf": BLACK}
    return scene


def block_means(image, block):
    h, w = image.shape[-2:]
    return image.reshape(*image.shape[:-2], h // block, block, w // block, block).mean(axis=(-3, -1))


def film_radius_grid(film, sub=4):
    """Distances from the axis of sub-pixel points (H, W, sub*sub) of an untilted film (m)."""
    w, h = film.pixels
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    u, v = film.pixel_centres()
    du, dv = film.width / w, film.height / h
    uu = u[None, :, None, None] + offsets[None, None, :, None] * du
    vv = v[:, None, None, None] - offsets[None, None, None, :] * dv
    uu, vv = np.broadcast_arrays(uu, vv)
    return np.hypot(uu, vv).reshape(h, w, sub * sub)
