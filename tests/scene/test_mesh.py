"""Mesh objects: every key, every refusal (one line, before any render), placement, rows."""

import hashlib
import math
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.scene import mesh as mesh_module
from imageform.scene.schema import SceneError

DATA = Path(__file__).resolve().parents[1] / "data" / "meshes"
SQUARE = DATA / "square.ply"


def scene_dict(obj, **camera):
    cam = {"type": "thin_lens", "focal_length": 50, "f_number": 8, "focus_distance": 1000,
           "film": {"width": 3, "height": 3, "pixels": [12, 12]}} | camera
    return {"render": {"spp": 4}, "camera": cam, "objects": [obj]}


def mesh_obj(path=SQUARE, **keys):
    path = str(path) if isinstance(path, Path) else path
    return {"type": "mesh", "path": path, "center": [0, 0, 1000], "luminance": 100} | keys


def refused(obj, *parts):
    with pytest.raises(SceneError) as info:
        imf.load_scene(scene_dict(obj))
    text = str(info.value)
    assert "\n" not in text, text
    for part in parts:
        assert part in text, text
    return text


def world_bbox(spec):
    """The placed mesh's bounding box (m) from Mitsuba's own shape (scalar variant)."""
    import mitsuba as mi

    from imageform.scene.builders import object_entries

    mi.set_variant("scalar_rgb")
    (entry,) = object_entries(mi, "m", spec, (0.0, 0.0, 0.0)).values()
    shape = entry if isinstance(entry, mi.Mesh) else mi.load_dict(entry)
    box = shape.bbox()
    return np.array([list(box.min), list(box.max)])


class TestKeys:
    def test_unit_and_center_place_the_file(self):
        spec = imf.load_scene(scene_dict(mesh_obj(unit=40, center=[10, -5, 1000]))).objects[0]
        # square.ply is 1 unit wide about its origin: 40 mm wide about (10, -5, 1000) mm
        assert world_bbox(spec) == pytest.approx(np.array([[-0.010, -0.025, 1.0], [0.030, 0.015, 1.0]]), abs=1e-7)

    def test_unit_defaults_to_millimetres(self):
        spec = imf.load_scene(scene_dict(mesh_obj())).objects[0]
        assert spec.mesh.scale == 1e-3
        assert world_bbox(spec) == pytest.approx(np.array([[-5e-4, -5e-4, 1.0], [5e-4, 5e-4, 1.0]]), abs=1e-8)

    def test_rotate_turns_about_world_axes_before_the_move(self):
        # marker.ply: a 0.2-unit square at (1, 0, 0); 90 deg about z takes +x to +y
        obj = mesh_obj(DATA / "marker.ply", unit=50, rotate=[0, 0, 90], center=[10, 0, 1000])
        box = world_bbox(imf.load_scene(scene_dict(obj)).objects[0])
        assert box == pytest.approx(np.array([[0.005, 0.045, 1.0], [0.015, 0.055, 1.0]]), abs=1e-7)

    def test_rotate_order_is_x_then_y_then_z(self):
        # x then z: the file's +y goes to +z (about x by 90), stays there (about z); the file's +x goes to +y
        obj = mesh_obj(DATA / "marker.ply", unit=50, rotate=[90, 0, 90], center=[0, 0, 1000])
        box = world_bbox(imf.load_scene(scene_dict(obj)).objects[0])
        assert box == pytest.approx(np.array([[0.0, 0.045, 0.995], [0.0, 0.055, 1.005]]), abs=1e-7)

    def test_rotation_matrix_is_rz_ry_rx(self):
        """30, -45 and 60 degrees about x, y and z: the product R_z R_y R_x of the right-handed axis rotations,
        written out with c = cos and s = sin of each angle (its first column R_z R_y e_x = (cz cy, sz cy, -sy))."""
        cx, sx = math.sqrt(3) / 2, 0.5                      # 30 degrees
        cy, sy = math.sqrt(0.5), -math.sqrt(0.5)            # -45 degrees
        cz, sz = 0.5, math.sqrt(3) / 2                      # 60 degrees
        expected = [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
                    [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
                    [-sy, cy * sx, cy * cx]]
        matrix = mesh_module.rotation_matrix([math.radians(a) for a in (30, -45, 60)])
        assert matrix == pytest.approx(np.array(expected), abs=1e-15)
        # the explicit product R_z @ R_y @ R_x of the three matrices, evaluated in float64
        assert matrix == pytest.approx(np.array([[0.35355339059327384, -0.9267766952966369, 0.12682648404432192],
                                                 [0.6123724356957946, 0.12682648404432226, -0.7803300858899106],
                                                 [0.7071067811865475, 0.35355339059327373, 0.6123724356957946]]),
                                       abs=1e-15)

    @pytest.mark.parametrize("name", ["square.obj", "square_binary.stl", "square_ascii.stl"])
    def test_obj_and_stl_give_the_ply_geometry(self, name):
        spec = imf.load_scene(scene_dict(mesh_obj(DATA / name, unit=40))).objects[0]
        assert spec.mesh.triangles == 2
        assert world_bbox(spec) == pytest.approx(np.array([[-0.02, -0.02, 1.0], [0.02, 0.02, 1.0]]), abs=1e-7)

    def test_path_is_relative_to_the_scene_file(self, tmp_path):
        (tmp_path / "models").mkdir()
        shutil.copy(SQUARE, tmp_path / "models" / "sq.ply")
        (tmp_path / "s.toml").write_text(
            '[camera]\ntype = "pinhole"\naperture_diameter = 0.5\nimage_distance = 50\n'
            '[camera.film]\nwidth = 3\nheight = 3\npixels = [4, 4]\n'
            '[[objects]]\ntype = "mesh"\npath = "models/sq.ply"\ncenter = [0, 0, 1000]\nreflectance = 0.5\n')
        scene = imf.load_scene(tmp_path / "s.toml")
        assert Path(scene.objects[0].mesh.path) == tmp_path / "models" / "sq.ply"
        assert tmp_path / "models" / "sq.ply" in scene.input_files

    def test_resolved_scene_lists_the_mesh(self):
        from imageform.scene.output import resolved_scene

        (entry,) = resolved_scene(imf.load_scene(scene_dict(mesh_obj(unit=40, rotate=[0, 30, 0]))))["objects"]
        assert entry["type"] == "mesh" and entry["center"] == pytest.approx([0, 0, 1000])
        assert entry["mesh"]["unit"] == pytest.approx(40) and entry["mesh"]["rotate"] == pytest.approx([0, 30, 0])
        assert entry["mesh"]["sha256"] == hashlib.sha256(SQUARE.read_bytes()).hexdigest() and "normal" not in entry

    def test_sidecar_table_is_in_the_files_terms(self):
        spec = imf.load_scene(scene_dict(mesh_obj(unit=40, rotate=[0, 30, 0]))).objects[0]
        table = spec.mesh.table()
        assert table["unit"] == pytest.approx(40) and table["rotate"] == pytest.approx([0, 30, 0])
        assert table["triangles"] == 2 and table["texture_coordinates"] is True


class TestRefusals:
    def test_missing_file(self, tmp_path):
        refused(mesh_obj(tmp_path / "none.ply"), "objects[0].path", "none.ply", "does not exist")

    def test_directory(self, tmp_path):
        (tmp_path / "d.ply").mkdir()
        refused(mesh_obj(tmp_path / "d.ply"), "objects[0].path", "not a regular file")

    def test_unknown_ending(self, tmp_path):
        path = tmp_path / "m.glb"
        path.write_bytes(b"glTF")
        refused(mesh_obj(path), "objects[0].path", ".ply, .obj, .stl")

    @pytest.mark.parametrize("name, body", [("bad.ply", b"not a ply file\n"), ("bad.stl", b"\x00" * 30),
                                            ("bad.obj", b"v 1 2\nf 1 2 3\n")])
    def test_not_a_mesh(self, tmp_path, name, body):
        path = tmp_path / name
        path.write_bytes(body)
        with pytest.raises(SceneError) as info:
            imf.load_scene(scene_dict(mesh_obj(path)))
        text = str(info.value)
        assert "\n" not in text and "objects[0].path" in text and name in text
        assert "not a mesh" in text or "empty" in text

    def test_empty_mesh(self, tmp_path):
        path = tmp_path / "empty.stl"
        path.write_bytes(b"\x00" * 80 + struct.pack("<I", 0))
        refused(mesh_obj(path), "objects[0].path", "empty", "0 triangles")

    def test_non_finite_vertices(self, tmp_path):
        path = tmp_path / "nan.ply"
        vertices = np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], "<f4")
        header = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                  "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n")
        path.write_bytes(header.encode() + vertices.tobytes() + struct.pack("<B3i", 3, 0, 1, 2))
        refused(mesh_obj(path), "objects[0].path", "nan.ply", "vertex positions are not finite")

    def test_non_finite_stl(self, tmp_path):
        path = tmp_path / "inf.stl"
        facet = struct.pack("<12fH", 0, 0, -1, 0, 0, 0, 1, 0, 0, math.inf, 1, 0, 0)
        path.write_bytes(b"\x00" * 80 + struct.pack("<I", 1) + facet)
        refused(mesh_obj(path), "objects[0].path", "not finite")

    def test_more_triangles_than_the_limit(self, monkeypatch):
        monkeypatch.setattr(mesh_module, "MAX_MESH_TRIANGLES", 1)
        refused(mesh_obj(), "objects[0].path", "2 triangles", "at most 1")

    def test_ply_header_over_the_limit_is_refused_before_loading(self, tmp_path):
        """The count in a PLY header is refused before Mitsuba reads the body (here there is none)."""
        path = tmp_path / "huge.ply"
        count = mesh_module.MAX_MESH_TRIANGLES + 1
        path.write_text(f"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                        f"property float y\nproperty float z\nelement face {count}\n"
                        "property list uchar int vertex_indices\nend_header\n")
        refused(mesh_obj(path), "objects[0].path", f"{count} triangles", f"at most {count - 1}")

    def test_obj_over_the_limit(self, monkeypatch):
        monkeypatch.setattr(mesh_module, "MAX_MESH_TRIANGLES", 1)
        refused(mesh_obj(DATA / "square.obj"), "objects[0].path", "2 triangles", "at most 1")

    @pytest.mark.parametrize("keys, parts", [
        ({"unit": 0}, ("objects[0].unit = 0", "> 0")),
        ({"unit": -2.5}, ("objects[0].unit = -2.5", "> 0")),
        ({"unit": "mm"}, ("objects[0].unit", "must be a number")),
        ({"rotate": [0, 90]}, ("objects[0].rotate", "3 numbers")),
        ({"rotate": [0, math.nan, 0]}, ("objects[0].rotate", "finite")),
        ({"path": ""}, ("objects[0].path", "file path")),
        ({"path": 3}, ("objects[0].path = 3", "file path")),
        ({"normal": [0, 0, -1]}, ("objects[0].normal is not a valid key",)),
        ({"shading": "round"}, ("objects[0].shading", "round", "flat", "smooth")),
    ])
    def test_bad_keys(self, keys, parts):
        refused(mesh_obj(**keys), *parts)

    def test_path_is_required(self):
        obj = mesh_obj()
        del obj["path"]
        refused(obj, "objects[0].path is missing")

    def test_center_is_required(self):
        obj = mesh_obj()
        del obj["center"]
        refused(obj, "objects[0].center is missing")

    def test_exactly_one_surface(self):
        refused(mesh_obj(reflectance=0.5), "luminance and reflectance are mutually exclusive")

    def test_only_image_patterns(self):
        obj = mesh_obj(pattern={"type": "checker", "period": 5})
        del obj["luminance"]
        refused(obj, "objects[0].pattern.type = \"checker\"", "\"image\"")

    def test_image_pattern_needs_texture_coordinates(self, tmp_path):
        import matplotlib.image

        matplotlib.image.imsave(tmp_path / "p.png", np.ones((4, 4)))
        obj = mesh_obj(DATA / "marker.ply", pattern={"type": "image", "path": str(tmp_path / "p.png")})
        del obj["luminance"]
        refused(obj, "objects[0].pattern", "marker.ply", "no texture coordinates")

    def test_memory_joins_the_preflight_check(self, monkeypatch):
        scene = imf.load_scene(scene_dict(mesh_obj()))
        monkeypatch.setattr(mesh_module, "MESH_BYTES_PER_TRIANGLE", 1e15)
        with pytest.raises(ValueError, match=r"objects\[0\]\.path = .*square\.ply.* its 2 triangles") as info:
            imf.render(scene, progress=False)
        assert "\n" not in str(info.value)


class TestRenders:
    def test_surfaces_render(self, tmp_path):
        import matplotlib.image

        matplotlib.image.imsave(tmp_path / "p.png", np.ones((4, 4)), cmap="gray", vmin=0, vmax=1)
        reflect = mesh_obj(unit=40, reflectance=0.5)
        del reflect["luminance"]
        pattern = mesh_obj(unit=40, pattern={"type": "image", "path": str(tmp_path / "p.png"), "high": 4},
                           emissive=True)
        del pattern["luminance"]
        for obj, lights in ((reflect, [{"type": "uniform", "illuminance": 100}]), (pattern, [])):
            data = scene_dict(obj) | {"lights": lights}
            image = imf.render(imf.load_scene(data), spp=2, progress=False)
            assert image.data[6, 6].max() > 0

    @pytest.mark.parametrize("name", ["square.ply", "square.obj"])
    def test_image_pattern_is_upright_through_the_texture_coordinates(self, tmp_path, name):
        """A picture bright in its top-left quadrant, on a square whose u runs right and v up seen from its front
        (the files' convention), is bright in the top-left quadrant of the upright image: Mitsuba's obj loader
        turns v over, its ply loader does not (a PLY picture left unturned stands on its head)."""
        import matplotlib.image

        picture = np.zeros((8, 8))
        picture[:4, :4] = 1.0
        matplotlib.image.imsave(tmp_path / "q.png", picture, cmap="gray", vmin=0, vmax=1)
        obj = mesh_obj(DATA / name, unit=80, pattern={"type": "image", "path": str(tmp_path / "q.png"), "low": 0,
                                                      "high": 1}, emissive=True)
        del obj["luminance"]
        data = scene_dict(obj) | {"camera": {"type": "pinhole", "aperture_diameter": 0.01, "image_distance": 50,
                                             "film": {"width": 4, "height": 4, "pixels": [8, 8]}}}
        film = np.asarray(imf.render(imf.load_scene(data), spp=4, progress=False).data, float)
        film = film if film.ndim == 2 else film[..., -1]
        quadrants = [film[:4, :4].mean(), film[:4, 4:].mean(), film[4:, :4].mean(), film[4:, 4:].mean()]
        assert quadrants[0] > 0 and quadrants[1:] == [0.0, 0.0, 0.0]

    def test_stl_renders_as_the_ply(self):
        films = []
        for name in ("square.ply", "square_binary.stl"):
            image = imf.render(imf.load_scene(scene_dict(mesh_obj(DATA / name, unit=40))), spp=4, seed=3,
                               progress=False)
            films.append(np.asarray(image.data, float))
        # the same geometry and the same samples: the same film up to float32 intersection rounding at the rims
        assert films[1].sum() == pytest.approx(films[0].sum(), rel=1e-4)
        assert films[1][4:8, 4:8] == pytest.approx(films[0][4:8, 4:8], rel=1e-6)

    def test_validation_rows_hold(self):
        """The report rows (image width |M| a, exact illuminance, rotation): k from the t distribution with the
        validation's family-wise rate, model errors derived in the experiment."""
        from imageform.validate.experiments import run_all

        checks, _ = run_all(quick=True, only={"mesh_square", "mesh_rotation"}, progress=None)
        assert len(checks) == 4
        assert all(c.status == "confirmed" for c in checks), [(c.id, c.status, c.measured, c.predicted)
                                                              for c in checks]


CUBE_OBJ = """v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 4 3
f 1 3 2
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
"""
"""A cube of side 2 with its 8 corners shared by the 12 triangles (anticlockwise seen from outside), no normals."""


class TestShading:
    """A cube of side 100 mm whose -z face (at z = 1000 mm) fills a pinhole's view, lit head-on by a directional
    light along +z. Each film is divided by that of the same cube self-luminous (same seed): the camera's own
    fall-off cancels, leaving the face's radiance factor rho cos(theta) / pi at each pixel."""

    SPP = 4
    PIXELS = 8
    FILM = 4.0              # mm
    IMAGE_DISTANCE = 50.0   # mm
    DEPTH = 1000.0          # mm, the face
    HALF = 50.0             # mm, half the cube's side

    def film(self, cube, seed, **keys):
        obj = {"type": "mesh", "path": str(cube), "unit": self.HALF, "center": [0, 0, self.DEPTH + self.HALF]} | keys
        lights = [{"type": "directional", "illuminance": 100, "direction": [0, 0, 1]}] if "reflectance" in keys else []
        data = {"render": {"spp": self.SPP}, "objects": [obj], "lights": lights,
                "camera": {"type": "pinhole", "aperture_diameter": 0.01, "image_distance": self.IMAGE_DISTANCE,
                           "film": {"width": self.FILM, "height": self.FILM, "pixels": [self.PIXELS] * 2}}}
        film = np.asarray(imf.render(imf.load_scene(data), spp=self.SPP, seed=seed, progress=False).data, float)
        return film if film.ndim == 2 else film[..., -1]

    def factors(self, tmp_path, **keys):
        """The face's radiance factor over rho / pi at every pixel for seeds 1 and 2 (reflectance 0.5)."""
        cube = tmp_path / "cube.obj"
        cube.write_text(CUBE_OBJ)
        return [self.film(cube, seed, reflectance=0.5, **keys) / self.film(cube, seed, luminance=100)
                * 100 * math.pi / (0.5 * 100) for seed in (1, 2)]

    @staticmethod
    def pixel_se(first, second):
        """One pixel's Monte Carlo SE, from the spread of two independent renders' difference."""
        return float(np.std(first - second)) / math.sqrt(2)

    @pytest.mark.parametrize("keys", [{}, {"shading": "flat"}])
    def test_flat_faces_are_uniform(self, tmp_path, keys):
        """Flat (the default for a file without normals): one normal over the face, so one value (cos = 1). The
        bound: the range of 64 pixels is below 8 SE, plus float32 rounding of the films (spp + 2 ulps: the sum
        of spp samples, and the division)."""
        first, second = self.factors(tmp_path, **keys)
        bound = 8 * self.pixel_se(first, second) + (self.SPP + 2) * 2.0**-24
        spread = (first.max() - first.min()) / first.mean()
        assert spread < bound, (spread, bound)
        assert first.mean() == pytest.approx(1.0, abs=bound)

    def test_smooth_keeps_the_averaged_normals(self, tmp_path):
        """Smooth on a file without normals: Mitsuba's averaged corner normals (+-1, +-1, -1) / sqrt 3,
        interpolated, give the normal (x, y, -1) at face point (x, y) (face units), so the factor
        1 / sqrt(1 + x^2 + y^2) at each pixel centre. Model error: the pixel's average of that against its centre
        value, at most 2 h^2 / 24 (|f''| <= f on each axis, h the pixel's width in face units); 5 SE besides."""
        first, second = self.factors(tmp_path, shading="smooth")
        centres = (np.arange(self.PIXELS) + 0.5) * self.FILM / self.PIXELS - self.FILM / 2
        face = centres * self.DEPTH / self.IMAGE_DISTANCE / self.HALF
        x, y = np.meshgrid(face, face)
        expected = 1 / np.sqrt(1 + x**2 + y**2)
        h = self.FILM / self.PIXELS * self.DEPTH / self.IMAGE_DISTANCE / self.HALF
        bound = 2 * h**2 / 24 + 5 * self.pixel_se(first, second)
        assert np.abs(first - expected).max() < bound, (np.abs(first - expected).max(), bound)
        assert (first.max() - first.min()) / first.mean() > 0.2        # far from flat: the old shading

    def test_smooth_is_refused_on_stl(self):
        refused(mesh_obj(DATA / "square_binary.stl", shading="smooth"), 'objects[0].shading = "smooth"', "STL",
                '"flat"')

    def test_ply_with_normals_is_smooth_by_default(self, tmp_path):
        ply = tmp_path / "n.ply"
        ply.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                       "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                       "0 0 0 0 0 -1\n1 0 0 0 0 -1\n0 1 0 0 0 -1\n3 0 1 2\n")
        assert imf.load_scene(scene_dict(mesh_obj(ply))).objects[0].mesh.shading == "smooth"
        assert imf.load_scene(scene_dict(mesh_obj())).objects[0].mesh.shading == "flat"
        assert imf.load_scene(scene_dict(mesh_obj(ply, shading="flat"))).objects[0].mesh.table()["shading"] == "flat"


class TestSweeps:
    def test_case_id_covers_the_mesh_file(self, tmp_path):
        from imageform.scene.files import absolute_paths
        from imageform.sweeps import load_sweep
        from imageform.sweeps.plan import input_files

        shutil.copy(SQUARE, tmp_path / "m.ply")
        base = scene_dict(mesh_obj("m.ply"))
        (tmp_path / "base.toml").write_text(
            '[camera]\ntype = "pinhole"\naperture_diameter = 0.5\nimage_distance = 50\n'
            '[camera.film]\nwidth = 3\nheight = 3\npixels = [4, 4]\n'
            '[[objects]]\ntype = "mesh"\npath = "m.ply"\ncenter = [0, 0, 1000]\nluminance = 1\n')
        (tmp_path / "sweep.toml").write_text('scene = "base.toml"\n[grid]\n"render.spp" = [4, 8]\n')
        first = [cid for cid, _ in load_sweep(tmp_path / "sweep.toml").resolved]
        plan = load_sweep(tmp_path / "sweep.toml")
        assert [cid for cid, _ in plan.resolved] == first          # the same files: the same cases
        assert tmp_path / "m.ply" in [p.resolve() for p in input_files(plan)]
        assert absolute_paths(base, tmp_path)["objects"][0]["path"] == str(tmp_path / "m.ply")
        text = (tmp_path / "m.ply").read_text().replace("-0.5 -0.5 0", "-0.6 -0.5 0")
        (tmp_path / "m.ply").write_text(text)
        changed = [cid for cid, _ in load_sweep(tmp_path / "sweep.toml").resolved]
        assert all(a != b for a, b in zip(first, changed, strict=True))
