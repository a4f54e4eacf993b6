"""Mesh benchmarks, whole process, alternating, medians: ``python benchmarks/meshes.py [REPEATS]``.

1. Loading: ``imageform render`` of a scene with a 1.0e6-triangle binary PLY (a wavy emitting sheet, 200 mm
   wide, 1 m away) against the same scene with a plane of the same extent (64 x 64 px, 4 spp, thin lens): the
   difference is what loading the mesh adds (imageform's checks at scene load and Mitsuba's load in the render).
2. The same mesh scene through the ``lens`` camera (the double Gauss at f/4, focused at 1 m, 256 x 256 px,
   16 spp), and through the ``thin_lens`` camera, against a plain Mitsuba script with the built-in
   ``thinlens`` (the same focal length, entrance pupil, focus, film, spp, integrator and mesh), all in
   llvm_ad_mono.

The PLY is generated in a temporary folder. Prints one JSON line.
"""

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
LENS = HERE.parent / "scenes" / "lenses" / "dgauss.50mm.dat"


def sheet_ply(path, n=708):
    """A wavy sheet of 2 n^2 triangles (1.0e6 for n = 708), 1 unit wide, facing -z, as binary PLY."""
    x, y = np.meshgrid(np.linspace(-0.5, 0.5, n + 1), np.linspace(-0.5, 0.5, n + 1))
    z = 0.02 * np.sin(20 * x) * np.cos(20 * y)
    vertices = np.stack([x, y, z], -1).reshape(-1, 3).astype("<f4")
    i = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    faces = np.concatenate([np.stack([i, i + n + 2, i + 1], 1), np.stack([i, i + n + 1, i + n + 2], 1)])
    records = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", 3)])
    records["n"], records["i"] = 3, faces
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(vertices)}\nproperty float x\n"
              f"property float y\nproperty float z\nelement face {len(faces)}\n"
              "property list uchar int vertex_indices\nend_header\n")
    Path(path).write_bytes(header.encode() + vertices.tobytes() + records.tobytes())
    return len(faces)


SCENE = """[render]
spp = {spp}
variant = "llvm_ad_mono"
integrator = "path"
max_depth = 2
sampler = "independent"

[camera]
{camera}

[camera.film]
width = 24
height = 24
pixels = [{pixels}, {pixels}]

[[objects]]
{object}
center = [0, 0, 1000]
luminance = 100
"""

THIN = 'type = "thin_lens"\nfocal_length = 50\nf_number = 4\nfocus_distance = 1000'
LENS_CAMERA = f'type = "lens"\nprescription = "{LENS}"\nf_number = 4\nfocus_distance = 1000'
MESH = 'type = "mesh"\npath = "{path}"\nunit = 200'
PLANE = 'type = "plane"\nsize = [200, 200]'

BUILTIN = """import math, sys
import mitsuba as mi
mi.set_variant("llvm_ad_mono")
f, pupil, focus, s_i, width, pixels, spp, mesh, out = (float(sys.argv[1]), float(sys.argv[2]), 1.0,
    float(sys.argv[3]), 0.024, int(sys.argv[4]), int(sys.argv[5]), sys.argv[6], sys.argv[7])
scene = mi.load_dict({
    "type": "scene", "integrator": {"type": "path", "max_depth": 2},
    "sensor": {"type": "thinlens", "fov": math.degrees(2 * math.atan(width / 2 / s_i)), "fov_axis": "x",
               "aperture_radius": pupil / 2, "focus_distance": focus,
               "to_world": mi.ScalarTransform4f().look_at([0, 0, 0], [0, 0, 1], [0, 1, 0]),
               "film": {"type": "hdrfilm", "width": pixels, "height": pixels, "pixel_format": "luminance",
                        "component_format": "float32", "rfilter": {"type": "box"}, "sample_border": False},
               "sampler": {"type": "independent", "sample_count": spp, "seed": 0}},
    "mesh": {"type": "ply", "filename": mesh,
             "to_world": mi.ScalarTransform4f().translate([0, 0, 1]).scale(0.2),
             "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 100.0}}},
})
mi.Bitmap(mi.render(scene)).write(out)
"""


def timed(command):
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def main(repeats=3):
    sys.path.insert(0, str(HERE.parent / "src"))
    import imageform as imf

    out = {}
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        ply = folder / "sheet.ply"
        out["triangles"] = sheet_ply(ply)
        out["ply_bytes"] = ply.stat().st_size
        files = {}
        for name, camera, obj, spp, pixels in (
                ("plane", THIN, PLANE, 4, 64), ("mesh", THIN, MESH.format(path=ply), 4, 64),
                ("lens", LENS_CAMERA, MESH.format(path=ply), 16, 256), ("thin", THIN, MESH.format(path=ply), 16, 256)):
            files[name] = folder / f"{name}.toml"
            files[name].write_text(SCENE.format(spp=spp, pixels=pixels, camera=camera, object=obj))
        start = time.perf_counter()
        scene = imf.load_scene(files["lens"])
        out["load_scene_s"] = time.perf_counter() - start        # in process: the checks at scene load
        model = scene.camera.model
        pupil = model.entrance_pupil()[1]
        from imageform.optics import lens

        f = lens.first_order(model.prescription).focal_length
        s_i = f * 1.0 / (1.0 - f)
        script = folder / "builtin.py"
        script.write_text(BUILTIN)
        commands = {name: [sys.executable, "-m", "imageform", "render", str(path), "-o", str(folder / f"{name}.exr"),
                           "--force"] for name, path in files.items()}
        commands["builtin"] = [sys.executable, str(script), str(f), str(pupil), str(s_i), "256", "16", str(ply),
                               str(folder / "builtin.exr")]
        times = {name: [] for name in commands}
        for _ in range(repeats):
            for name, command in commands.items():
                times[name].append(timed(command))
        med = {name: statistics.median(t) for name, t in times.items()}
        out |= {f"{name}_s": value for name, value in med.items()}
        out["load_adds_s"] = med["mesh"] - med["plane"]
        out["lens_over_builtin"] = med["lens"] / med["builtin"]
        out["thin_over_builtin"] = med["thin"] / med["builtin"]
        out["spread_lens_over_builtin"] = [min(a / b for a, b in zip(times["lens"], times["builtin"], strict=True)),
                                           max(a / b for a, b in zip(times["lens"], times["builtin"], strict=True))]
        out["repeats"] = repeats
        import os

        out["load_average"] = os.getloadavg()
    print(json.dumps(out))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
