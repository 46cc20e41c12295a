#!/usr/bin/env python3
"""Draws our reading of the paper's Figure 1 (the recoater of the spreading study) from a study
file, with every dimension of its `geometry` map.

    /usr/bin/python3 studies/scripts/draw_spreading_geometry.py \
        data/paper/spreading.yaml docs/spreading-geometry.png

`geometry.reservoir` picks the layout: `pocket` (default), the feedstock in a pocket
`reservoir_depth` below the tables; `heap`, the feedstock heaped on one flat feed table that runs
from behind the parked blade to the deposition pocket. `sweep.variants` are ignored: the file's
own geometry is drawn.

Needs Debian's python3-matplotlib and python3-yaml (scripts/install-deps.sh).
"""
import math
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
READINGS = ("pocket", "heap")
SETTLED_PACKING = 0.56  # fill.settled_packing's default (studies/spread_config.hpp)

# Font sizes in pt: nothing in the figure is smaller than SMALL.
SMALL, NORMAL, TITLE = 9, 10, 11
SOLID = dict(facecolor="#9aa4b1", edgecolor="#39424e", lw=0.8)
BLADE = "#7a3b12"


def read_geometry(cfg):
    """The geometry map in SI with the defaults filled in, and the feedstock reading."""
    given = dict(cfg.get("geometry") or {})
    reading = str(given.pop("reservoir", None) or "pocket")
    if reading not in READINGS:
        sys.exit(f"geometry.reservoir: {reading!r} is not one of {', '.join(READINGS)}")
    g = dict(DEFAULTS)
    g.update({k: float(v) for k, v in given.items() if v is not None})
    return g, reading


def layout(cfg):
    """Every length in um (keys of the geometry map plus the derived positions)."""
    g, reading = read_geometry(cfg)
    s = {k: v * 1e6 for k, v in g.items()}
    s["heap"] = reading == "heap"
    s["gap"] = float(cfg["sweep"]["layer_gaps_m"][0]) * 1e6
    s["table"] = s["reservoir_depth"]
    s["blade_bottom"] = s["table"] + s["blade_clearance"]
    s["plate"] = s["blade_bottom"] - s["gap"]
    s["acc0"] = s["accumulation_start"]
    s["acc1"] = s["acc0"] + s["accumulation_length"]
    s["dep0"] = s["acc1"] + s["zone_gap"]
    s["dep1"] = s["dep0"] + s["deposition_length"]
    s["front0"] = s["acc0"] - s["blade_start_clearance"]
    s["front1"] = s["dep1"] + s["blade_overrun"]
    return s


def fill_level(cfg, s):
    """The settled feedstock's mean level above its floor in um (fill.height_m, or fill.particles
    at fill.settled_packing over the accumulation zone's footprint), None if it cannot be told."""
    fill = cfg.get("fill") or {}
    if fill.get("height_m") is not None:
        return float(fill["height_m"]) * 1e6
    dist = cfg.get("distribution") or {}
    try:
        volume = sum(math.pi / 6 * (float(d) * 1e6) ** 3 * float(f)
                     for d, f in zip(dist["diameters"], dist["number_fractions"]))
        packing = float(fill.get("settled_packing") or SETTLED_PACKING)
        return float(fill["particles"]) * volume / (packing * s["accumulation_length"] * s["width_y"])
    except (KeyError, TypeError, ValueError):
        return None


def fill_text(cfg):
    fill = cfg.get("fill") or {}
    if fill.get("particles") is not None:
        return f"{int(fill['particles'])} particles"
    if fill.get("height_m") is not None:
        return f"filled {float(fill['height_m']) * 1e6:.0f} µm high"
    return "the feedstock"


def rounded_block(ax, x0, x1, z0, z1, r, **kw):
    ax.add_patch(patches.FancyBboxPatch((x0 + r, z0 + r), max(x1 - x0 - 2 * r, 1e-9),
                                        max(z1 - z0 - 2 * r, 1e-9),
                                        boxstyle=f"round,pad={r}", **kw))


def dim(ax, x0, x1, z, text, vertical=False, color="k", offset=0.0, pad=12, **kw):
    """A two-headed dimension arrow from x0 to x1 at z (or from z = x0 to x1 at x = z if vertical),
    labelled above it (or to its right)."""
    style = dict(arrowstyle="<->", color=color, lw=0.8, shrinkA=0, shrinkB=0)
    if vertical:
        ax.annotate("", (z, x0), (z, x1), arrowprops=style)
        ax.text(z + pad + offset, 0.5 * (x0 + x1), text, va="center", ha="left", fontsize=SMALL,
                color=color, **kw)
    else:
        ax.annotate("", (x0, z), (x1, z), arrowprops=style)
        ax.text(0.5 * (x0 + x1), z + pad + offset, text, ha="center", va="bottom", fontsize=SMALL,
                color=color, **kw)


def draw_solids(a, s):
    """Floor, tables, build plate, the blade parked and (dashed) where it stops, the domain box."""
    f = s["fillet_radius"]
    a.add_patch(patches.Rectangle((0, -40), s["length_x"], 40, facecolor="#c9ced6", edgecolor="none"))
    rounded_block(a, s["dep0"] - 4 * f, s["dep1"] + 4 * f, -60, s["plate"], f, **SOLID)  # build plate
    if s["heap"]:
        rounded_block(a, -4 * f, s["dep0"], -60, s["table"], f, **SOLID)               # feed table
    else:
        rounded_block(a, -4 * f, s["acc0"], -60, s["table"], f, **SOLID)               # rear table
        rounded_block(a, s["acc1"], s["dep0"], -60, s["table"], f, **SOLID)            # middle table
    rounded_block(a, s["dep1"], s["length_x"] + 4 * f, -60, s["table"], f, **SOLID)    # far table
    a.plot([0, s["length_x"]], [0, 0], color="#39424e", lw=1.0)                        # reservoir floor
    rb, top = s["blade_fillet_radius"], s["height_z"] + 40
    rounded_block(a, s["front0"] - s["blade_width"], s["front0"], s["blade_bottom"], top, rb,
                  facecolor="#e07b39", edgecolor=BLADE, lw=0.8, alpha=0.9)
    rounded_block(a, s["front1"] - s["blade_width"], s["front1"], s["blade_bottom"], top, rb,
                  facecolor="none", edgecolor=BLADE, lw=0.8, ls="--")
    a.add_patch(patches.Rectangle((0, -0.1 * s["reservoir_depth"]), s["length_x"],
                                  s["height_z"] + 0.1 * s["reservoir_depth"], fill=False, ls=":", lw=0.8))


def draw_heap(ax, s, level):
    """The feedstock heaped on the feed table over [acc0, acc1): a schematic mound whose mean
    height is the settled fill level. Returns the z of its top."""
    x0, x1, z0 = s["acc0"], s["acc1"], s["table"]
    run = 0.2 * (x1 - x0)  # horizontal run of each flank
    h = (level if level else 0.3 * s["height_z"]) * (x1 - x0) / (x1 - x0 - run)
    h = min(h, s["height_z"] - z0 - 250)
    ax.add_patch(patches.Polygon([(x0, z0), (x0 + run, z0 + h), (x1 - run, z0 + h), (x1, z0)],
                                 closed=True, facecolor="#d9c27a", edgecolor="#7d6a2a", lw=0.8,
                                 hatch="..", zorder=1.5))
    return z0 + h


def label_feedstock(ax, s, cfg):
    """The reservoir pocket, or the heap, and the dimension of its floor below the table."""
    middle = 0.5 * (s["acc0"] + s["acc1"])
    if s["heap"]:
        top = draw_heap(ax, s, fill_level(cfg, s))
        ax.text(middle, 0.5 * (s["table"] + top),
                f"feedstock heaped on the table\n(accumulation zone, shape schematic)\n{fill_text(cfg)}",
                ha="center", va="center", fontsize=NORMAL,
                bbox=dict(boxstyle="round,pad=0.3", facecolor="white", edgecolor="none", alpha=0.8))
        ax.text(0.5 * (s["acc0"] + s["dep0"]) + 100, 0.5 * s["table"], "feed table: one flat table from\n"
                "behind the parked blade to the deposition pocket", ha="center", va="center", fontsize=SMALL)
        dim(ax, 0, s["table"], s["acc0"] + 40, f"table top\nz = {s['reservoir_depth']:.0f}", vertical=True)
        return top
    # A shallow pocket has no room for its label: it goes above the tables.
    deep = s["table"] >= 200
    ax.text(middle + 60, 0.45 * s["table"] if deep else s["table"] + 40,
            f"reservoir pocket\n(accumulation zone)\n{fill_text(cfg)} settle here",
            ha="center", va="center" if deep else "bottom", fontsize=NORMAL)
    dim(ax, 0, s["table"], s["acc0"] + 40, f"reservoir\ndepth {s['reservoir_depth']:.0f}", vertical=True)
    return s["table"]


def annotate_main(ax, s, cfg):
    """Labels and dimensions of the side view."""
    feed_top = label_feedstock(ax, s, cfg)
    travel = max(0.62 * s["height_z"], feed_top + 100)
    half = 0.5 * s["blade_width"]
    ax.annotate("", (s["front1"] - half, travel), (s["front0"] - half, travel),
                arrowprops=dict(arrowstyle="->", color=BLADE, lw=1.2))
    ax.text(0.5 * (s["front0"] + s["front1"]) - half, travel + 20, "blade travel (+x) at the set speed",
            ha="center", fontsize=NORMAL, color=BLADE)
    regions = int((cfg.get("analysis") or {}).get("sub_regions", 15))
    below = s["plate"] - 60 >= 60  # room under the plate's top, above the floor
    ax.text(0.5 * (s["dep0"] + s["dep1"]), s["plate"] - 60 if below else s["blade_bottom"] + 30,
            f"build plate: deposition pocket, {regions} sub-regions", ha="center", va="top" if below else "bottom",
            fontsize=NORMAL)
    for k in range(1, regions):
        x = s["dep0"] + k * s["deposition_length"] / regions
        ax.plot([x, x], [s["plate"], s["blade_bottom"]], color="#5b8", lw=0.4)
    ax.text(s["dep1"] + 12, s["table"] - 15, "far table:\nthe end wall\n('rebound\neffect')",
            fontsize=SMALL, va="top")
    top = s["height_z"] + 70
    dim(ax, 0, s["length_x"], top + 90, f"L_x = {s['length_x']:.0f}")
    dim(ax, s["front0"] - s["blade_width"], s["front0"], top, f"W_blade = {s['blade_width']:.0f}")
    dim(ax, s["acc0"], s["acc1"], top, f"L_acc = {s['accumulation_length']:.0f}")
    dim(ax, s["acc1"], s["dep0"], top, f"L_in = {s['zone_gap']:.0f}")
    dim(ax, s["dep0"], s["dep1"], top, f"L_dep = {s['deposition_length']:.0f}")
    dim(ax, 0, s["acc0"], -120, f"{s['accumulation_start']:.0f}")
    dim(ax, s["dep1"], s["front1"], -120, f"overrun {s['blade_overrun']:.0f}")
    dim(ax, -0.1 * s["reservoir_depth"], s["height_z"], s["length_x"] + 25, f"L_z = {s['height_z']:.0f}",
        vertical=True)
    ax.set_xlim(-120, s["length_x"] + 330)
    ax.set_ylim(-190, s["height_z"] + 230)
    ax.set_aspect("equal")
    ax.set_xlabel("x [µm] (spreading direction)")
    ax.set_ylabel("z [µm]")
    held = "; feedstock heaped on the table" if s["heap"] else ""
    ax.set_title(f"Recoater of the spreading study (side view; y periodic, L_y = {s['width_y']:.0f} µm{held}; "
                 "all lengths in µm)", fontsize=TITLE)


def draw_zoom(zoom, s):
    """Detail where the blade leaves the table for the deposition pocket."""
    x_mid = 0.5 * (s["acc1"] + s["dep0"])
    bx = x_mid + 0.5 * s["blade_width"]  # blade front placed over the table before the pocket
    rounded_block(zoom, bx - s["blade_width"], bx, s["blade_bottom"], s["height_z"] + 40, s["blade_fillet_radius"],
                  facecolor="#e07b39", edgecolor=BLADE, lw=0.8, alpha=0.5)
    x_depth, x_gap = s["dep0"] + 230, s["dep0"] + 400
    # The levels the dimensions in the pocket refer to: the blade's lower edge and the table top.
    zoom.plot([bx, x_gap + 20], [s["blade_bottom"]] * 2, color=BLADE, lw=0.6, ls="--")
    zoom.plot([s["dep0"], x_depth + 20], [s["table"]] * 2, color="#39424e", lw=0.6, ls="--")
    dim(zoom, s["table"], s["blade_bottom"], x_mid, f"blade clearance {s['blade_clearance']:.0f}",
        vertical=True, pad=8)
    dim(zoom, s["plate"], s["blade_bottom"], x_gap, f"layer gap\nH_layer = {s['gap']:.0f}", vertical=True, pad=8)
    dim(zoom, s["plate"], s["table"], x_depth, f"pocket depth\n{s['table'] - s['plate']:.0f}", vertical=True, pad=8)
    for d, x in ((13, s["dep0"] + 45), (21, s["dep0"] + 75), (28, s["dep0"] + 112), (42, s["dep0"] + 165)):
        zoom.add_patch(patches.Circle((x, s["plate"] + d / 2), d / 2, facecolor="#3b6fb6", edgecolor="none"))
    zoom.text(s["dep0"] + 105, s["plate"] - 15, "13, 21, 28, 42 µm\nparticles to scale", fontsize=SMALL,
              ha="center", va="top")
    zoom.text(x_mid, s["plate"] - 25, "feed table" if s["heap"] else "middle table", fontsize=SMALL,
              ha="center", va="center")
    if not s["heap"]:
        zoom.text(s["acc1"] - 110, s["plate"] - 15, "reservoir pocket\n(floor below)", fontsize=SMALL,
                  ha="center", va="center")
    zoom.text(s["acc1"] - 205, s["blade_bottom"] + 105,
              f"table edges rounded r = {s['fillet_radius']:.0f},\nblade edges r = {s['blade_fillet_radius']:.0f}",
              fontsize=SMALL, ha="left", va="top")
    zoom.set_xlim(s["acc1"] - 220, s["dep0"] + 540)
    zoom.set_ylim(s["plate"] - 60, s["blade_bottom"] + 120)
    zoom.set_aspect("equal")
    zoom.set_xlabel("x [µm]")
    zoom.set_ylabel("z [µm]")
    where = "the feed table's end at the deposition pocket" if s["heap"] else "the table between the pockets"
    zoom.set_title(f"Detail: {where}, blade passing over it", fontsize=NORMAL)


def draw(cfg, out):
    s = layout(cfg)
    plt.rcParams.update({"font.size": NORMAL, "axes.labelsize": NORMAL, "xtick.labelsize": NORMAL,
                         "ytick.labelsize": NORMAL, "legend.fontsize": NORMAL})
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(13, 10.5), gridspec_kw=dict(height_ratios=[1.6, 1]))
    for a in (ax, zoom):
        draw_solids(a, s)
    annotate_main(ax, s, cfg)
    draw_zoom(zoom, s)
    fig.tight_layout()
    fig.savefig(out, dpi=130)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1]) as fh:
        draw(yaml.safe_load(fh), sys.argv[2])
