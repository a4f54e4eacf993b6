"""The baseline of benchmarks/whole_process.py: scenes/bench_thin_lens.toml rendered by a plain Mitsuba
script with the built-in `thinlens` sensor (same film, aperture, focus, spp, integrator), written as EXR."""

import sys

import mitsuba as mi

mi.set_variant(sys.argv[2] if len(sys.argv) > 2 else "llvm_ad_mono")
f, f_number, focus, width, pixels, spp = 0.05, 2.8, 1.0, 0.024, 1024, 128
s_i = f * focus / (focus - f)
fov = 2 * mi.math.atan(width / 2 / s_i) if hasattr(mi.math, "atan") else None
import math  # noqa: E402

scene = mi.load_dict({
    "type": "scene", "integrator": {"type": "path", "max_depth": 2},
    "sensor": {"type": "thinlens", "fov": math.degrees(2 * math.atan(width / 2 / s_i)), "fov_axis": "x",
               "aperture_radius": f / f_number / 2, "focus_distance": focus,
               "to_world": mi.ScalarTransform4f().look_at([0, 0, 0], [0, 0, 1], [0, 1, 0]),
               "film": {"type": "hdrfilm", "width": pixels, "height": pixels, "pixel_format": "luminance",
                        "component_format": "float32", "rfilter": {"type": "box"}, "sample_border": False},
               "sampler": {"type": "independent", "sample_count": spp, "seed": 0}},
    "wall": {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, 1]).scale([1, 1, 1])
             @ mi.ScalarTransform4f().rotate([0, 1, 0], 180),
             "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 100.0}}},
})
image = mi.render(scene)
mi.Bitmap(image).write(sys.argv[1])
