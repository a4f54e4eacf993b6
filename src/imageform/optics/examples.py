"""
The notes' worked examples, computed by the model
=================================================

Each ``exampleN()`` returns a :class:`WorkedExample`: the notes' own inputs,
every quantity the example derives (computed here), the value the notes print
beside it where they print one, and a remark where the two differ. These feed
``imageform example N``, the tests and the validation report.

Values are SI inside; each row states the unit it is shown in.

References
----------
:cite:`Notes` Optics notes, Examples 1-6.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..units import MM
from . import depth_of_field, illuminance, photometry, pinhole, thin_lens, tilted_planes  # noqa: F401

__all__ = ["Row", "WorkedExample", "example", "EXAMPLES"]

UM = 1e-6


def _printed_tolerance(printed: str) -> float:
    """Half a unit in the last digit the notes print: ``"33.3"`` -> 0.05, ``"1.04e-7"`` -> 5e-10."""
    mantissa, _, exponent = printed.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** int(exponent or 0)


@dataclass(frozen=True)
class Row:
    """One derived quantity of a worked example.

    ``value`` is in ``unit`` (display units). ``printed`` is the number as the
    notes print it (text, None where they print none); the two agree when they
    differ by less than ``tolerance``, by default half a unit in the last
    printed digit.
    """

    name: str
    value: float
    unit: str
    printed: str | None = None
    remark: str = ""
    tolerance: float | None = None

    @property
    def printed_value(self) -> float | None:
        return None if self.printed is None else float(self.printed.replace(",", ""))

    @property
    def agrees(self) -> bool | None:
        if self.printed is None:
            return None
        tol = self.tolerance if self.tolerance is not None else _printed_tolerance(self.printed.replace(",", ""))
        return abs(self.value - self.printed_value) <= tol


@dataclass(frozen=True)
class WorkedExample:
    number: int
    title: str
    inputs: dict
    rows: list = field(default_factory=list)

    def row(self, name: str) -> Row:
        for r in self.rows:
            if r.name == name:
                return r
        raise KeyError(f"example {self.number} has no row {name!r}; rows: {[r.name for r in self.rows]}")

    def format(self) -> str:
        inputs = ", ".join(f"{k} = {v}" for k, v in self.inputs.items())
        lines = [f"Example {self.number}: {self.title}", "inputs: " + inputs]
        width = max(len(r.name) for r in self.rows)
        for r in self.rows:
            printed = "" if r.printed is None else f"  (notes: {r.printed}{' OK' if r.agrees else ' DIFFERS'})"
            lines.append(f"  {r.name:<{width}} = {r.value:.6g} {r.unit}{printed}")
            if r.remark:
                lines.append(f"  {'':<{width}}   {r.remark}")
        return "\n".join(lines)


def example1() -> WorkedExample:
    """Parallel rays at angle ``phi`` meet the focal plane at ``f tan(phi)``."""
    f, phi = 50 * MM, np.radians(10.0)
    heights = np.linspace(-10, 10, 5) * MM
    slopes = thin_lens.refract(heights, np.tan(phi), f)
    at_focal_plane = heights + slopes * f
    spread = float(np.ptp(at_focal_plane))
    return WorkedExample(1, "parallel rays focus in the focal plane", {"f": "50 mm", "phi_O": "10 deg",
                         "ray heights at lens": "-10..10 mm"}, [
        Row("focal-plane radius f tan(phi)", float(thin_lens.focal_plane_radius(f, phi)) / MM, "mm"),
        Row("traced rays at z = f, mean radius", float(np.mean(at_focal_plane)) / MM, "mm"),
        Row("traced rays at z = f, spread", spread / MM, "mm", "0", "all rays of the bundle meet in one point",
            tolerance=1e-9),
    ])


def example2() -> WorkedExample:
    f, s_o = 25 * MM, 100 * MM
    s_i = float(thin_lens.image_distance(f, s_o))
    return WorkedExample(2, "lens equation with extension tube", {"f": "25 mm", "S_O": "100 mm"}, [
        Row("image distance S_I (object at infinity)", float(thin_lens.image_distance(f, np.inf)) / MM, "mm", "25"),
        Row("image distance S_I", s_i / MM, "mm", "33.3"),
        Row("image plane shift S_I - f", (s_i - f) / MM, "mm", "8.3"),
        Row("magnification M = -S_I/S_O", float(pinhole.magnification(s_o, s_i)), "", "-0.33"),
        Row("magnification by eq. (14) as printed", float(thin_lens.magnification_as_printed(f, s_o)), "", "-0.33",
            "eq. (14) as printed gives +0.33: sign erratum E4"),
    ])


def example3() -> WorkedExample:
    f, f_no, m = 50 * MM, 2.8, -0.1
    sensor, pixels = 8 * MM, 400
    d = float(thin_lens.aperture_diameter(f, f_no))
    c = sensor / pixels
    s_o = float(thin_lens.object_distance_for_magnification(f, m))
    delta = float(depth_of_field.object_distance_tolerance(f, d, s_o, c))
    delta_printed = float(depth_of_field.object_distance_tolerance_as_printed(f, d, s_o, c))
    near, far = depth_of_field.depth_of_field_limits_exact(f, d, s_o, c)
    printed_19a = float(depth_of_field.depth_of_field_limit_as_printed(f, d, s_o, c, 1))
    return WorkedExample(3, "depth of field", {"f": "50 mm", "f-number": "f/2.8 (notes: N = 1/2.8)", "M": -0.1,
                                               "sensor": "8 mm, 400 px"}, [
        Row("field of view 2 R_I / |M|", sensor / abs(m) / MM, "mm", "80"),
        Row("pixel width", c / UM, "um", "20"),
        Row("lens diameter D", d / MM, "mm", "17.9"),
        Row("C / D", c / d, "", "0.0011", tolerance=0.00005),
        Row("object distance S_O = f (M-1)/M", s_o / MM, "mm", "550"),
        Row("half depth of field Delta S_O = S_O C/(D |M|)", delta / MM, "mm", "6.2",
            "the example evaluates the correct Delta S_I / M^2; eq. (18b) as printed does not (E6)"),
        Row("half depth of field by eq. (18b) as printed", delta_printed / MM, "mm", "6.2",
            "-Delta S_I / M is 10x too small at M = -0.1 (E6)"),
        Row("depth of field 2 Delta S_O", 2 * delta / MM, "mm", "12.4", "the notes double the rounded 6.2",
            tolerance=0.1),
        Row("exact near limit (corrected eq. 19a)", float(near) / MM, "mm"),
        Row("exact far limit (corrected eq. 19a)", float(far) / MM, "mm"),
        Row("exact depth of field", (float(far) - float(near)) / MM, "mm", "12.4",
            "asymmetric: 6.09 mm nearer, 6.23 mm farther", tolerance=0.1),
        Row("eq. (19a) as printed, far limit", printed_19a / MM, "mm", "556.2",
            "the printed form gives a negative distance (E7)"),
    ])


def example4() -> WorkedExample:
    # The notes give no numbers: A, B, C are three points on a floor seen obliquely.
    f = 50 * MM
    a = np.array([0.0, -100.0, -500.0]) * MM
    b = np.array([150.0, -100.0, -500.0]) * MM
    c = np.array([0.0, -60.0, -900.0]) * MM
    solution = tilted_planes.scheimpflug_from_points(f, a, b, c)
    normal = tilted_planes.plane_normal_from_points(a, b, c)
    printed_rotation = tilted_planes.rotation_as_printed(tilted_planes.meridional_angle_as_printed(normal))
    y_dot_n_printed = float((printed_rotation @ normal)[1])
    residuals = []
    for p in (a, b, c):
        image = tilted_planes.imaging_3d.image_point(f, p)
        residuals.append(abs(float(np.dot(image - solution.image_point, solution.image_normal))))
    return WorkedExample(4, "Scheimpflug: sharp image of three points", {
        "f": "50 mm", "A": "(0, -100, -500) mm", "B": "(150, -100, -500) mm", "C": "(0, -60, -900) mm"}, [
        Row("hinge line height y_P (eq. 25a)", solution.hinge_height / MM, "mm"),
        Row("axial object distance S_O (eq. 25e corrected)", solution.object_distance / MM, "mm"),
        Row("axial image distance S_I", solution.image_distance / MM, "mm"),
        Row("object plane tilt", float(np.degrees(solution.object_tilt)), "deg"),
        Row("image plane tilt", float(np.degrees(solution.image_tilt)), "deg"),
        Row("max distance of images of A, B, C from image plane", max(residuals) / UM, "um", "0",
            "the three sharp images lie on the computed plane", tolerance=1e-6),
        Row("y . N_O after the printed rotation (23c)", y_dot_n_printed, "", None,
            "zero: the printed rotation puts N_O along x, so eq. (25a) divides by zero (E9)"),
    ])


def example5() -> WorkedExample:
    s_o, m, d_pin = 550 * MM, -0.1, 20 * UM
    f, f_no = 50 * MM, 2.8
    d_lens = float(thin_lens.aperture_diameter(f, f_no))
    s_i = abs(m) * s_o
    e_pin = float(pinhole.illuminance_on_axis(1.0, d_pin, s_i))
    e_lens = float(illuminance.lens_illuminance_paraxial(1.0, d_lens, s_i))
    e_lens_printed_d = float(illuminance.lens_illuminance_paraxial(1.0, 19.7 * MM, s_i))
    e_lens_exact = float(illuminance.on_axis_illuminance_exact(1.0, d_lens, s_i))
    d_for_blur = d_pin / (1.0 - m)  # pinhole whose blur circle d(1-M) is one pixel
    return WorkedExample(5, "pinhole against thin lens illuminance", {
        "S_O": "550 mm", "M": -0.1, "pinhole d": "20 um", "lens": "50 mm f/2.8 (D from Example 3)"}, [
        Row("E_pinhole / L_O (eq. 7)", e_pin, "sr", "1.04e-7"),
        Row("E_thin_lens / L_O (eq. 27), D = 17.9 mm", e_lens, "sr", "0.083"),
        Row("E_thin_lens / L_O with the printed D = 19.7 mm", e_lens_printed_d, "sr", "0.083",
            "the printed 19.7 mm is a transposition of 17.9 mm (E13); 0.083 is computed with 17.9"),
        Row("E_thin_lens / L_O exact, pi sin^2(alpha)", e_lens_exact, "sr", None,
            "the paraxial eq. (27) overestimates by (D / 2 S_I)^2 to first order"),
        Row("gain (D / d)^2", (d_lens / d_pin) ** 2, "", "800,000", tolerance=5e4),
        Row("pinhole d whose blur d(1-M) is 20 um", d_for_blur / UM, "um", "20",
            "the example uses the blur size as the hole size; the consistent hole is 18.2 um (E13)", tolerance=1e-6),
    ])


def example6() -> WorkedExample:
    rho, e_light, f_no = 0.5, 1000.0, 2.8
    exitance = rho * e_light
    lum = float(illuminance.lambertian_reflector_luminance(rho, e_light))
    e_sensor = float(illuminance.lens_illuminance_distant_object(lum, f_no))
    f = 50 * MM  # any focal length: at M = 0 only the f-number matters
    e_exact = float(illuminance.on_axis_illuminance_exact(lum, thin_lens.aperture_diameter(f, f_no), f))
    return WorkedExample(6, "sensor illuminance in room light", {
        "reflectance": 0.5, "illuminance": "1000 lux", "lens": "f/2.8", "M": 0}, [
        Row("object exitance E_O = rho E", exitance, "lm/m^2", "500"),
        Row("object luminance L_O = rho E / pi", lum, "cd/m^2", "500",
            "the notes call the 500 lux exitance the 'luminance'; L_O = 500/pi = 159 cd/m^2 (E14)"),
        Row("sensor illuminance pi L_O / (4 F^2)", e_sensor, "lux", "15.9"),
        Row("sensor illuminance exact, pi L sin^2(alpha)", e_exact, "lux", None,
            "the paraxial value is 3.2 % high at f/2.8"),
        Row("luminous efficacy of white (CIE E), for W/m^2", photometry.luminous_efficacy(), "lm/W"),
    ])


EXAMPLES = {1: example1, 2: example2, 3: example3, 4: example4, 5: example5, 6: example6}


def example(number: int) -> WorkedExample:
    """Worked example ``number`` (1-6), computed.

    Examples
    --------
    >>> round(example(2).row("image distance S_I").value, 2)
    33.33
    """
    if number not in EXAMPLES:
        raise ValueError(f"number = {number!r} is out of range: the notes have worked examples 1 to 6")
    return EXAMPLES[number]()
