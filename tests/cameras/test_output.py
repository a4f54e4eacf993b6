"""Orientation, determinism, variants and EXR output of the physical cameras."""

import numpy as np
import pytest

from imageform.cameras import CameraModel, Film
from imageform.cameras.render import render_film
from imageform.image import Image, read_exr, write_exr
from imageform.optics import thin_lens

from .scenes import BLACK, facing_camera, uniform_wall

FILM = Film(width=0.012, height=0.012, pixels=(24, 24))


def spot_scene(mi, x, y, z):
    """A small emitting square X right, Y up, Z in front (camera right = world -x in the default pose)."""
    return {"spot": {"type": "rectangle", "to_world": facing_camera(mi, (-x, y, z), 0.004),
                     "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 50.0}}, "bsdf": BLACK}}


def centroid(image, film):
    u, v = film.pixel_centres()
    total = image.sum()
    return (image.sum(0) @ u) / total, (image.sum(1) @ v) / total


class TestOrientation:
    @pytest.mark.parametrize("readout, sign", [("upright", 1.0), ("as_formed", -1.0)])
    def test_up_right_object(self, mono, readout, sign):
        film = Film(width=0.012, height=0.012, pixels=(24, 24), readout=readout)
        f, z = 0.05, 0.5
        model = CameraModel.thin_lens(f, f / 4, thin_lens.image_distance(f, z), film)
        image = render_film(model, spot_scene(mono, 0.03, 0.02, z), spp=64)
        u, v = centroid(image, film)
        m = abs(thin_lens.magnification(f, z))
        # the sharp image of the 8 mm square (0.89 mm, under two 0.5 mm pixels) is box-sampled: its centroid
        # is within half a pitch of the true image point
        assert u == pytest.approx(sign * m * 0.03, abs=0.5 * film.width / 24)
        assert v == pytest.approx(sign * m * 0.02, abs=0.5 * film.height / 24)


class TestDeterminism:
    def test_same_seed_bit_identical_exr(self, mono, tmp_path):
        model = CameraModel.thin_lens(0.05, 0.02, 0.055, FILM)
        scene = uniform_wall(mono, 0.5, 1.0, 10.0) | spot_scene(mono, 0.01, 0.0, 0.3)
        a = render_film(model, scene, spp=16, seed=7)
        b = render_film(model, scene, spp=16, seed=7)
        c = render_film(model, scene, spp=16, seed=8)
        assert np.array_equal(a, b) and not np.array_equal(a, c)
        write_exr(tmp_path / "a.exr", a, ("Y",), {"imageform:seed": 7})
        write_exr(tmp_path / "b.exr", b, ("Y",), {"imageform:seed": 7})
        assert (tmp_path / "a.exr").read_bytes() == (tmp_path / "b.exr").read_bytes()


class TestVariants:
    @pytest.mark.parametrize("variant", ["llvm_ad_rgb", "llvm_ad_spectral", "scalar_rgb"])
    def test_same_luminance_in_every_variant(self, mi, variant):
        from imageform.variants import probe_report

        kind = "rgb" if variant.endswith("rgb") else "spectral"
        if not probe_report(kind).get(variant, (False,))[0]:
            pytest.skip(f"{variant} does not work here")
        model = CameraModel.thin_lens(0.05, 0.02, 0.055, Film(width=0.012, height=0.012, pixels=(8, 8)))
        results = {}
        for v in ("mono", variant):
            from imageform.variants import select_variant

            mi.set_variant(select_variant("mono") if v == "mono" else v)
            films = [render_film(model, uniform_wall(mi, 0.55, 2.0, 100.0), spp=64, seed=s) for s in range(4)]
            results[v] = [f.mean() for f in films]
        m0, m1 = np.mean(results["mono"]), np.mean(results[variant])
        se = np.sqrt(np.var(results["mono"], ddof=1) / 4 + np.var(results[variant], ddof=1) / 4)
        assert abs(m0 - m1) <= 5 * se + 1e-6 * m0


class TestExr:
    def test_round_trip(self, tmp_path):
        data = np.random.default_rng(0).random((3, 4, 4)).astype(np.float32)
        meta = {"imageform:quantity": "illuminance", "imageform:spp": 16, "aperture": float(np.float32(2.8)),
                "imageform:camera": '{"film": {"width": 4.0, "height": 3.0, "shift": [1.0, 0.0]}}'}
        path = Image(data, ("R", "G", "B", "Y"), np.zeros(4), np.zeros(3), meta).save(tmp_path / "x.exr")
        back = read_exr(path)
        assert back.channels == ("R", "G", "B", "Y")
        assert np.array_equal(back.data, data)
        assert back.metadata["imageform:spp"] == 16 and back.metadata["imageform:quantity"] == "illuminance"
        assert back.metadata["aperture"] == float(np.float32(2.8))
        assert back.u == pytest.approx([-0.5, 0.5, 1.5, 2.5]) and back.v == pytest.approx([1.0, 0.0, -1.0])

    def test_float32_never_half(self, tmp_path):
        value = np.full((2, 2), 70000.123, np.float32)  # beyond half-float range
        write_exr(tmp_path / "big.exr", value, ("Y",))
        assert read_exr(tmp_path / "big.exr").data[0, 0] == value[0, 0]

    def test_failed_write_leaves_no_file(self, tmp_path, monkeypatch):
        """The writer fails after it has put bytes into the temporary file: neither the target nor the
        temporary remains, and an existing target keeps its old content."""
        import OpenEXR

        target = tmp_path / "x.exr"
        write_exr(target, np.ones((2, 2)), ("Y",))
        before = target.read_bytes()

        def broken_write(self, path):
            with open(path, "wb") as handle:
                handle.write(b"v/1\x01 partial")
            raise OSError("disk full")

        monkeypatch.setattr(OpenEXR.File, "write", broken_write)
        with pytest.raises(OSError, match="disk full"):
            write_exr(target, np.zeros((2, 2)), ("Y",))
        with pytest.raises(OSError, match="disk full"):
            write_exr(tmp_path / "new.exr", np.zeros((2, 2)), ("Y",))
        assert sorted(p.name for p in tmp_path.iterdir()) == ["x.exr"]
        assert target.read_bytes() == before

    @pytest.mark.parametrize("meta, match", [({"x": [1, 2]}, "must be str, int or float"),
                                             ({"x": 2**31}, "32-bit"), ({"x": 0.1}, "cannot be stored exactly"),
                                             ({"x": "a\0b"}, "NUL"), ({"channels": "Y"}, "standard")])
    def test_metadata_it_cannot_store_is_refused(self, tmp_path, meta, match):
        with pytest.raises(ValueError, match=match):
            write_exr(tmp_path / "bad.exr", np.zeros((2, 2)), ("Y",), meta)
        assert list(tmp_path.iterdir()) == []

    def test_umask_mode(self, tmp_path):
        import os

        old = os.umask(0o022)
        try:
            path = write_exr(tmp_path / "m.exr", np.zeros((2, 2)), ("Y",))
        finally:
            os.umask(old)
        assert path.stat().st_mode & 0o777 == 0o644

    @pytest.mark.parametrize("content", [b"not an exr at all", b"v/1\x01" + b"\x00" * 40])
    def test_read_exr_refuses_non_exr_and_truncated(self, tmp_path, content):
        path = tmp_path / "bad.exr"
        path.write_bytes(content)
        with pytest.raises(ValueError, match="bad.exr"):
            read_exr(path)

    def test_read_exr_truncated_real_file(self, tmp_path):
        path = write_exr(tmp_path / "t.exr", np.random.default_rng(1).random((64, 64)), ("Y",))
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
        with pytest.raises(ValueError, match="truncated or damaged|not a readable"):
            read_exr(path)

    def test_channel_mismatch(self, tmp_path):
        with pytest.raises(ValueError, match="channels"):
            write_exr(tmp_path / "bad.exr", np.zeros((2, 2, 2)), ("Y",))
