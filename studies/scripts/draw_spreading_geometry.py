#!/usr/bin/env python3
"""Draws our reading of the paper's Figure 1 (the recoater of the spreading study) from a study
file, with every dimension of its `geometry` map.

    /usr/bin/python3 studies/scripts/draw_spreading_geometry.py \
        data/paper/spreading.yaml docs/spreading-geometry.png

Needs Debian's python3-matplotlib and python3-yaml (scripts/install-deps.sh).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches as patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import yaml  # noqa: E402

# SpreadingGeometry's defaults (studies/spreading_geometry.hpp), used for keys the file omits.
DEFAULTS = dict(length_x=3250e-6, width_y=175e-6, height_z=1125e-6, accumulation_length=1250e-6,
                zone_gap=150e-6, deposition_length=1250e-6, blade_width=250e-6,
                reservoir_depth=250e-6, accumulation_start=300e-6, blade_start_clearance=25e-6,
                fillet_radius=10e-6, blade_fillet_radius=2e-6, blade_clearance=42e-6,
                blade_overrun=275e-6)


def layout(cfg):
    g = dict(DEFAULTS)
    g.update({k: float(v) for k, v in (cfg.get("geometry") or {}).items()})
    gap = float(cfg["sweep"]["layer_gaps_m"][0])
    um = {k: v * 1e6 for k, v in g.items()}
    s = dict(um)
    s["gap"] = gap * 1e6
    s["table"] = um["reservoir_depth"]
    s["blade_bottom"] = s["table"] + um["blade_clearance"]
    s["plate"] = s["blade_bottom"] - s["gap"]
    s["acc0"] = um["accumulation_start"]
    s["acc1"] = s["acc0"] + um["accumulation_length"]
    s["dep0"] = s["acc1"] + um["zone_gap"]
    s["dep1"] = s["dep0"] + um["deposition_length"]
    s["front0"] = s["acc0"] - um["blade_start_clearance"]
    s["front1"] = s["dep1"] + um["blade_overrun"]
    return s


def rounded_block(ax, x0, x1, z0, z1, r, **kw):
    ax.add_patch(patches.FancyBboxPatch((x0 + r, z0 + r), max(x1 - x0 - 2 * r, 1e-9),
                                        max(z1 - z0 - 2 * r, 1e-9),
                                        boxstyle=f"round,pad={r}", **kw))


def dim(ax, x0, x1, z, text, vertical=False, color="k", offset=0.0):
    if vertical:
        ax.annotate("", (z, x0), (z, x1), arrowprops=dict(arrowstyle="<->", color=color, lw=0.8))
        ax.text(z + 12 + offset, 0.5 * (x0 + x1), text, va="center", ha="left", fontsize=7, color=color)
    else:
        ax.annotate("", (x0, z), (x1, z), arrowprops=dict(arrowstyle="<->", color=color, lw=0.8))
        ax.text(0.5 * (x0 + x1), z + 12 + offset, text, ha="center", va="bottom", fontsize=7, color=color)


def draw(cfg, out):
    s = layout(cfg)
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(12, 7.8), gridspec_kw=dict(height_ratios=[2.3, 1]))
    solid = dict(facecolor="#9aa4b1", edgecolor="#39424e", lw=0.8)
    f = s["fillet_radius"]
    for a in (ax, zoom):
        a.add_patch(patches.Rectangle((0, -40), s["length_x"], 40, facecolor="#c9ced6", edgecolor="none"))
        rounded_block(a, s["dep0"] - 4 * f, s["dep1"] + 4 * f, -60, s["plate"], f, **solid)  # build plate
        rounded_block(a, -4 * f, s["acc0"], -60, s["table"], f, **solid)                  # rear table
        rounded_block(a, s["acc1"], s["dep0"], -60, s["table"], f, **solid)              # middle table
        rounded_block(a, s["dep1"], s["length_x"] + 4 * f, -60, s["table"], f, **solid)  # far table
        a.plot([0, s["length_x"]], [0, 0], color="#39424e", lw=1.0)                      # reservoir floor
        # The blade parked and (dashed) where it stops.
        rb = s["blade_fillet_radius"]
        rounded_block(a, s["front0"] - s["blade_width"], s["front0"], s["blade_bottom"], s["height_z"] + 40, rb,
                      facecolor="#e07b39", edgecolor="#7a3b12", lw=0.8, alpha=0.9)
        rounded_block(a, s["front1"] - s["blade_width"], s["front1"], s["blade_bottom"], s["height_z"] + 40, rb,
                      facecolor="none", edgecolor="#7a3b12", lw=0.8, ls="--")
        # Domain box.
        a.add_patch(patches.Rectangle((0, -0.1 * s["reservoir_depth"]), s["length_x"],
                                      s["height_z"] + 0.1 * s["reservoir_depth"], fill=False, ls=":", lw=0.8))
    ax.annotate("", (s["front1"] - 0.5 * s["blade_width"], 0.62 * s["height_z"]),
                (s["front0"] - 0.5 * s["blade_width"], 0.62 * s["height_z"]),
                arrowprops=dict(arrowstyle="->", color="#7a3b12", lw=1.2))
    ax.text(0.5 * (s["front0"] + s["front1"]) - 0.5 * s["blade_width"], 0.64 * s["height_z"],
            "blade travel (+x) at the set speed", ha="center", fontsize=8, color="#7a3b12")
    ax.text(0.5 * (s["acc0"] + s["acc1"]), 0.45 * s["table"], "reservoir pocket\n(accumulation zone)\n4500 particles settle here",
            ha="center", va="center", fontsize=8)
    ax.text(0.5 * (s["dep0"] + s["dep1"]), s["plate"] - 70, "build plate: deposition pocket, 15 sub-regions",
            ha="center", va="top", fontsize=8)
    for k in range(1, 15):
        x = s["dep0"] + k * s["deposition_length"] / 15
        ax.plot([x, x], [s["plate"], s["blade_bottom"]], color="#5b8", lw=0.4)
    ax.text(s["dep1"] + 10, s["table"] - 20, "far table:\nthe end wall\n('rebound\neffect')", fontsize=7, va="top")
    # Dimensions.
    top = s["height_z"] + 70
    dim(ax, 0, s["length_x"], top + 70, f"$L_x$ = {s['length_x']:.0f}")
    dim(ax, s["acc0"], s["acc1"], top, f"$L_{{acc}}$ = {s['accumulation_length']:.0f}")
    dim(ax, s["acc1"], s["dep0"], top, f"$L_{{in}}$ = {s['zone_gap']:.0f}", offset=20)
    dim(ax, s["dep0"], s["dep1"], top, f"$L_{{dep}}$ = {s['deposition_length']:.0f}")
    dim(ax, 0, s["acc0"], -110, f"{s['accumulation_start']:.0f}")
    dim(ax, s["front0"] - s["blade_width"], s["front0"], s["height_z"] - 60, f"$W_{{blade}}$ = {s['blade_width']:.0f}")
    dim(ax, s["dep1"], s["front1"], -110, f"overrun {s['blade_overrun']:.0f}")
    dim(ax, -0.1 * s["reservoir_depth"], s["height_z"], s["length_x"] + 25, f"$L_z$ = {s['height_z']:.0f}", vertical=True)
    dim(ax, 0, s["table"], s["acc0"] + 40, f"reservoir depth {s['reservoir_depth']:.0f}", vertical=True)
    ax.set_xlim(-120, s["length_x"] + 330)
    ax.set_ylim(-180, s["height_z"] + 200)
    ax.set_aspect("equal")
    ax.set_xlabel("x [um] (spreading direction)")
    ax.set_ylabel("z [um]")
    ax.set_title(f"Recoater of the spreading study (side view; y periodic, $L_y$ = {s['width_y']:.0f} um; all lengths in um)",
                 fontsize=10)

    # Zoom: the middle table between the pockets, with the blade passing over it.
    x_mid = 0.5 * (s["acc1"] + s["dep0"])
    bx = x_mid + 0.5 * s["blade_width"]  # blade front placed over the middle table
    rounded_block(zoom, bx - s["blade_width"], bx, s["blade_bottom"], s["height_z"] + 40, s["blade_fillet_radius"],
                  facecolor="#e07b39", edgecolor="#7a3b12", lw=0.8, alpha=0.5)
    dim(zoom, s["table"], s["blade_bottom"], s["acc1"] + 0.5 * s["zone_gap"], f"blade clearance {s['blade_clearance']:.0f}", vertical=True)
    dim(zoom, s["plate"], s["blade_bottom"], s["dep0"] + 140, f"layer gap $H_{{layer}}$ = {s['gap']:.0f}", vertical=True)
    dim(zoom, s["plate"], s["table"], s["dep0"] + 300, f"pocket depth {s['table'] - s['plate']:.0f}", vertical=True)
    for d, x in ((13, s["dep0"] + 60), (21, s["dep0"] + 85), (28, s["dep0"] + 110), (42, s["dep0"] + 230)):
        zoom.add_patch(patches.Circle((x, s["plate"] + d / 2), d / 2, facecolor="#3b6fb6", edgecolor="none"))
    zoom.text(s["dep0"] + 180, s["plate"] - 25, "13, 21, 28, 42 um particles to scale", fontsize=7, ha="center", va="top")
    zoom.text(s["acc1"] - 10, s["table"] - 40, f"table edges rounded r = {f:.0f}, blade edges r = {s['blade_fillet_radius']:.0f}",
              fontsize=7, ha="right")
    zoom.set_xlim(s["acc1"] - 220, s["dep0"] + 430)
    zoom.set_ylim(s["plate"] - 60, s["blade_bottom"] + 120)
    zoom.set_aspect("equal")
    zoom.set_xlabel("x [um]")
    zoom.set_ylabel("z [um]")
    zoom.set_title("Detail: the table between the pockets, blade passing over it", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=130)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1]) as fh:
        draw(yaml.safe_load(fh), sys.argv[2])
