"""Bit-identical light tracing (``render.deterministic = true``): same bits on any thread count, the same paths
as Mitsuba's ``ptracer`` for one seed, and the same expectation as the free-threaded render.

Statistical checks: k from Student's t with ``batches - 1`` degrees of freedom (conservative for the
difference of two independent means, whose Welch degrees of freedom lie between ``batches - 1`` and
``2 (batches - 1)``), Sidak-corrected for the checks of the test, family-wise rate
``imageform.validate.bounds.FAMILYWISE_RATE`` (1 %).
"""

import math

import numpy as np
import pytest

import imageform as imf
from imageform.scene import lighttrace
from imageform.validate.bounds import k_factor

F32 = 2.0 ** -24
"""Unit roundoff of float32."""

# point sources and small glowing squares seen directly (depth 0), a reflector lit by a point light (depth 1)
# and a box beside it that the reflector's light reaches (depth 2): every kind of camera connection, and eleven
# emitters (Mitsuba lists a loaded scene's emitters, meshes among them, in an order that changes from load to load)
SCENE = {
    "render": {"integrator": "ptracer", "max_depth": 3, "sampler": "independent"},
    "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 4, "focus_distance": 600,
               "film": {"width": 8, "height": 4, "pixels": [16, 8]}},
    "objects": [{"type": "point", "center": [20 - 8 * i, 5, 600], "radius": 0.5, "luminance": 1e5 * (i + 1)}
                for i in range(2)]
    + [{"type": "plane", "center": [12 - 4 * i, -5, 600], "size": [2, 2], "luminance": 1e4 * (i + 1)}
       for i in range(8)]
    + [{"type": "plane", "center": [0, 0, 700], "size": [300, 300], "reflectance": 0.6},
       {"type": "box", "center": [-40, 0, 650], "size": [30, 60, 30], "reflectance": 0.8}],
    "lights": [{"type": "point", "position": [30, 40, 500], "intensity": 2e4}],
}

# one emitter (a glowing sphere) lighting the reflector and the box: Mitsuba's emitter order cannot differ
ONE_EMITTER = {**SCENE, "lights": [],
               "objects": [{"type": "sphere", "center": [20, 30, 600], "radius": 5, "luminance": 1e4}]
               + SCENE["objects"][-2:]}


def scene_with(base=SCENE, **render):
    return imf.load_scene({**base, "render": {**base["render"], **render}})


@pytest.fixture
def threads():
    """Restores Dr.Jit's thread count after a test that changes it."""
    import drjit as dr

    count = dr.thread_count()
    yield dr
    dr.set_thread_count(count)


class TestBitIdentical:
    def test_same_bits_on_1_to_4_threads(self, threads, tmp_path):
        scene = scene_with()
        files = []
        for count in (2, 4, 1, 2, 3, 2):
            threads.set_thread_count(count)
            image = imf.render(scene, spp=16, seed=5)
            files.append(image.save(tmp_path / f"{len(files)}_{count}.exr").read_bytes())
        assert image.channel("Y").max() > 0
        assert all(f == files[0] for f in files[1:])

    def test_parts_are_bit_identical_too(self, threads, monkeypatch):
        # records of 1 kB a part: the film is split into many parts, each seeded apart
        monkeypatch.setattr(lighttrace, "RECORD_BYTES_PER_PART", 1024)
        scene = scene_with()
        films = []
        for count in (2, 3):
            threads.set_thread_count(count)
            films.append(imf.render(scene, spp=4, seed=9).data)
        assert np.array_equal(films[0], films[1]) and films[0].max() > 0

    def test_unbounded_depth_is_bit_identical(self, threads, monkeypatch):
        # max_depth = -1, traced 2 connections at a time (the chunks of deep paths, made short here)
        monkeypatch.setattr(lighttrace, "CHUNK_DEPTH", 2)
        scene = scene_with(max_depth=-1)
        films = []
        for count in (2, 1, 3):
            threads.set_thread_count(count)
            films.append(imf.render(scene, spp=4, seed=2).data)
        assert all(f.tobytes() == films[0].tobytes() for f in films[1:]) and films[0].max() > 0


def _mitsuba_scene(mi, scene, spp, pixel_format):
    from imageform.cameras import sensor_dict
    from imageform.scene.builders import scene_entries

    camera = scene.camera
    return mi.load_dict({"type": "scene", "integrator": {"type": "ptracer", "max_depth": scene.render.max_depth},
                         "sensor": sensor_dict(camera.model, camera.position, camera.look_at, camera.up, spp=spp,
                                               sampler="independent", pixel_format=pixel_format),
                         **scene_entries(mi, scene)})


class TestMitsubaPaths:
    @pytest.mark.parametrize("variant,pixel_format", [("llvm_ad_mono", "luminance"), ("llvm_ad_rgb", "rgb"),
                                                      ("llvm_ad_spectral", "xyz")])
    def test_same_seed_same_film_to_float32_rounding(self, variant, pixel_format):
        mi = pytest.importorskip("mitsuba")
        try:
            mi.set_variant(variant)
        except (ImportError, AttributeError):
            pytest.skip(f"{variant} is not available")
        spp = 4
        scene = scene_with(ONE_EMITTER)
        mi_scene = _mitsuba_scene(mi, scene, spp, pixel_format)
        theirs = np.array(mi.render(mi_scene, seed=7, spp=spp), dtype=np.float64)
        ours = lighttrace.render_light_traced(mi, mi_scene, seed=7, spp=spp, max_depth=3)
        # Mitsuba adds a pixel's n positive splats (each times 1/spp) in float32 in any order: |error| <=
        # gamma_(n+1) * sum (Higham 2002, eq. 4.4, one more rounding for the scale); n <= every record
        w, h = scene.camera.model.film.pixels
        n = w * h * spp * lighttrace.record_count(3)
        gamma = (n + 1) * F32 / (1 - (n + 1) * F32)
        assert ours.shape == theirs.shape and theirs.max() > 0
        assert np.count_nonzero(theirs) > 20            # the sphere, the reflector and the box
        assert np.all(np.abs(ours - theirs) <= gamma * theirs + 1e-30), np.max(np.abs(ours / theirs - 1))
        # the test can fail: another seed's paths differ by far more than the rounding
        other = lighttrace.render_light_traced(mi, mi_scene, seed=8, spp=spp, max_depth=3)
        assert np.max(np.abs(other - theirs) - gamma * theirs) > 0

    @pytest.mark.parametrize("max_depth", [3, -1])
    def test_paths_traced_in_chunks_are_mitsubas(self, monkeypatch, max_depth):
        # deep paths go 2 connections at a time here (16 in use): the chunks join up to ptracer's paths
        from imageform.variants import select_variant

        mi = pytest.importorskip("mitsuba")
        mi.set_variant(select_variant("mono"))
        monkeypatch.setattr(lighttrace, "CHUNK_DEPTH", 2)
        spp = 4
        scene = scene_with(ONE_EMITTER, max_depth=max_depth)
        mi_scene = _mitsuba_scene(mi, scene, spp, "luminance")
        theirs = np.array(mi.render(mi_scene, seed=3, spp=spp), dtype=np.float64)
        ours = lighttrace.render_light_traced(mi, mi_scene, seed=3, spp=spp, max_depth=max_depth)
        w, h = scene.camera.model.film.pixels
        n = w * h * spp * 64                  # splats a pixel can take: far above the paths' depths here
        gamma = (n + 1) * F32 / (1 - (n + 1) * F32)
        assert theirs.max() > 0 and np.all(np.abs(ours - theirs) <= gamma * theirs)

    def test_bad_depth_refused(self):
        mi = pytest.importorskip("mitsuba")
        with pytest.raises(ValueError, match=r"max_depth = -2 is out of range: must be an integer >= -1"):
            lighttrace.render_light_traced(mi, None, seed=0, spp=1, max_depth=-2)


class TestSameExpectation:
    def test_agrees_with_the_free_threaded_render(self):
        batches, spp = 8, 16
        regions = {"point": (slice(0, 4), slice(8, 16)), "reflector": (slice(4, 8), slice(8, 16)),
                   "box side": (slice(0, 8), slice(0, 8)), "all": (slice(None), slice(None))}
        k = k_factor(batches, len(regions))
        fixed, free = scene_with(), scene_with(deterministic=False)
        a = np.stack([imf.render(fixed, spp=spp, seed=s).channel("Y") for s in range(batches)])
        b = np.stack([imf.render(free, spp=spp, seed=100 + s).channel("Y") for s in range(batches)])
        w, h = fixed.camera.model.film.pixels
        # model error: the free render's float32 atomics, gamma_(n+1) of a pixel for n <= every record
        n = w * h * spp * lighttrace.record_count(3)
        rounding = (n + 1) * F32 / (1 - (n + 1) * F32)
        for name, (rows, cols) in regions.items():
            x, y = a[:, rows, cols].mean(axis=(1, 2)), b[:, rows, cols].mean(axis=(1, 2))
            se = math.sqrt(x.var(ddof=1) / batches + y.var(ddof=1) / batches)
            assert x.mean() > 0 and se > 0, name
            assert abs(x.mean() - y.mean()) <= k * se + rounding * y.mean(), (name, x.mean(), y.mean(), se)


class TestPlan:
    def test_part_plan_covers_the_film_within_the_budget(self):
        plan = lighttrace.part_plan(pixels=1000, spp=16, max_depth=3, channels=1, budget=16 * 3 * 8 * 64)
        assert sum(plan) == 1000 and max(plan) == 64 and len(plan) == 16
        assert lighttrace.part_plan(10, 4, 3, 3) == [10]
        # deep paths: 16 records and the state of a path between chunks
        deep = lighttrace.part_plan(1000, 16, -1, 1, budget=16 * (16 * 8 + lighttrace.STATE_BYTES) * 10)
        assert sum(deep) == 1000 and max(deep) == 10

    def test_part_seeds_differ_and_part_0_keeps_the_seed(self):
        seeds = [lighttrace.part_seed(11, j) for j in range(50)]
        assert seeds[0] == 11 and len(set(seeds)) == 50

    def test_memory_estimate_is_bounded_by_the_part_budget(self):
        # more spp adds parts, not memory: the records of one part are bounded
        assert lighttrace.memory_estimate(4096 * 4096, 64, 3, 1) == lighttrace.memory_estimate(4096 * 4096, 4096, 3, 1)
        film = 8 * (4096 * 4096 + 1)
        assert lighttrace.memory_estimate(4096 * 4096, 64, 3, 1) - film <= 4 * lighttrace.RECORD_BYTES_PER_PART
        assert lighttrace.memory_estimate(100, 4, 3, 1) < 1e6          # a small render: a small estimate

    def test_refuses_what_cannot_fit_before_tracing(self, monkeypatch):
        from imageform.variants import select_variant

        mi = pytest.importorskip("mitsuba")
        mi.set_variant(select_variant("mono"))
        mi_scene = _mitsuba_scene(mi, scene_with(ONE_EMITTER), 16, "luminance")
        monkeypatch.setattr(lighttrace, "available_memory", lambda: 1e5)
        with pytest.raises(ValueError, match=r"^spp = 16 is out of range here: light tracing's splat records need"):
            lighttrace.render_light_traced(mi, mi_scene, seed=1, spp=16, max_depth=3)
