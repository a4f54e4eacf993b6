"""
The notes' ray diagrams, redrawn from the model
===============================================

Figures 3, 4, 7, 9, 10, 11, 12, 13, 15 and 19 of the notes, each drawn from
:mod:`imageform.optics` (rays refracted by ``thin_lens.refract``, image
positions from the lens equation, the Scheimpflug plane from
``tilted_planes``), in the notes' meridional frame: the axis horizontal,
object space on the left (z < 0). Lengths in mm. Each registers itself as a report figure
(:func:`diagram`), with the validation claims it illustrates written under it.
"""

from __future__ import annotations

import numpy as np

from ..optics import compound, depth_of_field, pinhole, thin_lens, tilted_planes
from ..units import MM
from . import registry, save_figure
from .registry import claim_note, figure

__all__ = ["diagram", "draw_all"]


def diagram(name: str, *shows: str):
    """Register the decorated diagram (a function returning a matplotlib figure) as the report figure ``name``;
    ``shows``: the patterns of the validation claims it illustrates, whose measured values are written under it
    (:func:`~imageform.figures.registry.claim_note`). Returns the function unchanged."""

    def register(draw):
        def save(data, folder, claims=None):
            fig = draw()
            claim_note(fig, claims, *shows)
            return save_figure(fig, folder, name)

        save.__name__ = save.__qualname__ = f"save_{draw.__name__}"
        figure(name, kind="diagram")(save)
        return draw

    return register

def _axes(title):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    ax.axhline(0, color="0.5", lw=0.6)
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("z (mm)")
    ax.set_ylabel("r (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    return fig, ax


def _lens(ax, z, half, label=None):
    ax.annotate("", xy=(z, half), xytext=(z, -half), arrowprops={"arrowstyle": "<->", "color": "tab:blue"})
    if label:
        ax.text(z, half * 1.08, label, ha="center", fontsize=8, color="tab:blue")


def _trace(z_start, r_start, slope, lenses, z_end):
    """Meridional ray through thin lenses [(z, f)] (f=None: no bending); returns polyline z, r."""
    zs, rs = [z_start], [r_start]
    z, r, t = z_start, r_start, slope
    for z_lens, f in lenses:
        if z_lens <= z:
            continue
        r = r + t * (z_lens - z)
        z = z_lens
        zs.append(z)
        rs.append(r)
        if f is not None:
            t = float(thin_lens.refract(r * MM, t, f * MM))
    r = r + t * (z_end - z)
    zs.append(z_end)
    rs.append(r)
    return zs, rs


@diagram("figure03", "eq1", "eq2", "eq3")
def fig03(ax=None):
    s_o, s_i, r_o = 100.0, 50.0, 30.0
    fig, ax = _axes("Figure 3: a ray through the pinhole, R_I = -R_O S_I / S_O (eq. 3)")
    r_i = float(pinhole.image_radius(r_o * MM, s_o * MM, s_i * MM)) / MM
    ax.plot([-s_o, s_i], [r_o, r_i], "tab:orange")
    ax.plot([-s_o, -s_o], [0, r_o], "k-", lw=2)
    ax.plot([s_i, s_i], [0, r_i], "k-", lw=2)
    ax.plot([0, 0], [3, 40], "k-", lw=3)
    ax.plot([0, 0], [-3, -40], "k-", lw=3)
    ax.text(-s_o, r_o + 3, "P_O", ha="center")
    ax.text(s_i, r_i - 6, f"P_I (R_I = {r_i:.1f})", ha="center")
    return fig


@diagram("figure04", "eq4")
def fig04():
    s_o, s_i, h = 100.0, 50.0, 30.0
    fig, ax = _axes("Figure 4: similar triangles, M = -S_I/S_O (eq. 4)")
    m = float(pinhole.magnification(s_o * MM, s_i * MM))
    for r in (h, -h / 2):
        ax.plot([-s_o, s_i], [r, m * r], "tab:orange")
    ax.fill([-s_o, 0, -s_o], [h, 0, -h / 2], alpha=0.15, color="tab:green")
    ax.fill([s_i, 0, s_i], [m * h, 0, -m * h / 2], alpha=0.15, color="tab:green")
    ax.plot([-s_o, -s_o], [-h / 2, h], "k-", lw=2)
    ax.plot([s_i, s_i], [m * h, -m * h / 2], "k-", lw=2)
    ax.text(s_i + 3, 0, f"M = {m:.2f}", fontsize=8)
    return fig


@diagram("figure07", "offaxis_blur_shape")
def fig07():
    s_o, s_i, d = 100.0, 50.0, 10.0
    fig, ax = _axes("Figure 7: pinhole blur d_b = d(1 - M) (eq. 5)")
    for edge in (d / 2, -d / 2):
        slope = edge / s_o
        ax.plot([-s_o, s_i], [0, edge + slope * s_i], "tab:orange")
    d_b = float(pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM)) / MM
    ax.plot([s_i, s_i], [-d_b / 2, d_b / 2], "r-", lw=3)
    ax.plot([0, 0], [d / 2, 25], "k-", lw=3)
    ax.plot([0, 0], [-d / 2, -25], "k-", lw=3)
    ax.text(s_i + 2, 0, f"d_b = {d_b:.1f}", fontsize=8)
    return fig


@diagram("figure09")
def fig09():
    f = 50.0
    fig, ax = _axes("Figure 9: parallel rays meet at the focus f (eq. 11)")
    _lens(ax, 0, 25, "f = 50")
    for r in np.linspace(-20, 20, 9):
        zs, rs = _trace(-60, r, 0.0, [(0, f)], 90)
        ax.plot(zs, rs, "tab:orange", lw=0.8)
    ax.plot([f], [0], "ko")
    ax.text(f, -4, "F'", ha="center")
    return fig


@diagram("figure10", "eq11", "eq12", "eq13", "example1")
def fig10():
    f, phi = 50.0, np.radians(12)
    fig, ax = _axes("Figure 10: parallel rays at angle phi meet the focal plane at f tan(phi)")
    _lens(ax, 0, 25)
    for r in np.linspace(-20, 20, 9):
        zs, rs = _trace(-60, r - 60 * np.tan(phi), np.tan(phi), [(0, f)], 70)
        ax.plot(zs, rs, "tab:orange", lw=0.8)
    r_f = float(thin_lens.focal_plane_radius(f * MM, phi)) / MM
    ax.axvline(f, color="0.6", ls="--")
    ax.plot([f], [r_f], "ko")
    ax.text(f + 2, r_f, f"r = f tan(phi) = {r_f:.1f}", fontsize=8)
    return fig


@diagram("figure11", "eq14", "eq15")
def fig11(show_triangles=False):
    f, s_o, h = 50.0, 150.0, 20.0
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    m = float(thin_lens.magnification(f * MM, s_o * MM))
    title = ("Figure 12: similar triangles give M and the lens equation (eqs. 14, 15)" if show_triangles else
             "Figure 11: image formation by principal rays (eq. 15)")
    fig, ax = _axes(title)
    _lens(ax, 0, 30)
    zs, rs = _trace(-s_o, h, 0.0, [(0, f)], s_i + 20)
    ax.plot(zs, rs, "tab:orange")
    slope = (0 - h) / (-f + s_o)  # through the front focus
    zs, rs = _trace(-s_o, h, slope, [(0, f)], s_i + 20)
    ax.plot(zs, rs, "tab:green")
    ax.plot([-s_o, s_i + 20], [h, h - h / s_o * (s_o + s_i + 20)], "tab:purple", lw=0.8)
    ax.plot([-s_o, -s_o], [0, h], "k-", lw=2)
    ax.plot([s_i, s_i], [0, m * h], "k-", lw=2)
    for z, name in ((-f, "F"), (f, "F'")):
        ax.plot([z], [0], "ko", ms=3)
        ax.text(z, -3, name, ha="center", fontsize=8)
    if show_triangles:
        ax.fill([-s_o, -f, -s_o], [h, 0, 0], color="tab:green", alpha=0.15)
        ax.fill([0, -f, 0], [m * h, 0, 0], color="tab:green", alpha=0.15)
        ax.fill([0, f, 0], [h, 0, 0], color="tab:orange", alpha=0.15)
        ax.fill([s_i, f, s_i], [m * h, 0, 0], color="tab:orange", alpha=0.15)
    ax.text(s_i, m * h - 4, f"S_I = {s_i:.1f}, M = {m:.2f}", ha="center", fontsize=8)
    return fig


@diagram("figure12")
def fig12():
    return fig11(show_triangles=True)


@diagram("figure13")
def fig13():
    import matplotlib.pyplot as plt

    f, focus, d = 50.0, 200.0, 25.0
    s_i = float(thin_lens.image_distance(f * MM, focus * MM)) / MM
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    for ax, s_op, name in ((axes[0], 140.0, "a) object too close"), (axes[1], 400.0, "b) object too far")):
        s_ip = float(thin_lens.image_distance(f * MM, s_op * MM)) / MM
        for edge in (d / 2, -d / 2):
            slope = edge / s_op
            zs, rs = _trace(-s_op, 0.0, slope, [(0, f)], max(s_i, s_ip) + 10)
            ax.plot(zs, rs, "tab:orange")
        c = float(depth_of_field.blur_circle_diameter(d * MM, s_i * MM, s_ip * MM)) / MM
        ax.axhline(0, color="0.5", lw=0.6)
        ax.plot([s_i, s_i], [-c / 2, c / 2], "r-", lw=3)
        ax.axvline(s_i, color="0.6", ls="--", lw=0.8)
        _lens(ax, 0, d / 2 + 3)
        ax.set_title(f"Figure 13{name}: C = {c:.2f} mm at S_I = {s_i:.1f}", fontsize=9)
        ax.set_xlabel("z (mm)")
    return fig


@diagram("figure15")
def fig15():
    f = 50.0
    theta = np.radians(60)
    sol = tilted_planes.scheimpflug_image_plane(f * MM, [0, 0, -0.4], [0, np.sin(theta), np.cos(theta)])
    y_p = sol.hinge_height / MM
    s_o, s_i = sol.object_distance / MM, sol.image_distance / MM
    fig, ax = _axes("Figure 15: tilted object and image planes meet the lens plane in one line")
    ax.plot([-s_o, 0], [0, y_p], "k-", lw=2, label="object plane")
    ax.plot([s_i, 0], [0, y_p], "tab:red", lw=2, label="image plane")
    ax.plot([0, 0], [min(y_p, -40), max(y_p, 40)], "tab:blue", lw=1, label="lens plane")
    ax.plot([0], [y_p], "ko")
    ax.text(3, y_p, "hinge line P_P", fontsize=8)
    for t in (0.0, 0.3, 0.55):  # object points well outside the focal length (real images)
        zo, yo = -s_o + t * s_o, t * y_p
        notes = np.array([0.0, yo, zo]) * MM
        image = tilted_planes.imaging_3d.image_point(f * MM, notes) / MM
        for r_lens in (-12, 0, 12):
            ax.plot([zo, 0, image[2]], [yo, r_lens, image[1]], "tab:orange", lw=0.6)
    ax.legend(fontsize=7, loc="lower left")
    return fig


@diagram("figure19", "eq31", "eq32", "eq33", "eq34")
def fig19():
    f1, f2, length = 40.0, 30.0, 110.0
    fig, ax = _axes(f"Figure 19: focal length of two lenses L = {length:g} apart (eq. 35)")
    _lens(ax, 0, 20, "f1")
    _lens(ax, length, 20, "f2")
    r_o = 12.0
    zs, rs = _trace(-40, r_o, 0.0, [(0, f1), (length, f2)], length + 160)
    ax.plot(zs, rs, "tab:orange")
    system = compound.ThinLensSystem([f1 * MM, f2 * MM], [0.0, length * MM])
    f = system.focal_length / MM
    bfd = system.back_focal_distance / MM
    ax.plot([length + bfd], [0], "ko")
    ax.axvline(system.rear_principal_plane / MM, color="0.5", ls="--")
    ax.text(length + bfd, -5, f"F' (f = {f:.1f})", ha="center", fontsize=8)
    ax.text(system.rear_principal_plane / MM, 22, "H'", ha="center", fontsize=8)
    return fig


def draw_all(folder, claims=None) -> dict[str, list[str]]:
    """Draw every diagram (PNG and PDF); returns name -> files. ``claims``: the validation's claims, those a
    diagram shows written under it."""
    return registry.draw_all({}, folder, claims, kind="diagram")
