#!/usr/bin/pvbatch
"""Opens a result's .xmf with ParaView's own XDMF readers and checks that the particles are cells.

    xvfb-run -a pvbatch scripts/check_paraview.py DIR/result.xmf [--png OUT.png] [--frame K]
        [--readers default,xdmf3,xdmf2]

Needs Debian's paraview (pvbatch) and xvfb (xvfb-run gives the render window a display):
`POWDERBED_WITH_PARAVIEW=1 scripts/install-deps.sh`. Debian's python3-vtk9 alone has no XDMF
reader, so the script runs under pvbatch (or pvpython), not /usr/bin/python3.

For each reader and each time step it counts the points and cells of the particle block (the one
with the point array diameter_m) and of the walls (the blocks with the cell array wall):
  default  the reader paraview.simple.OpenDataFile picks for .xmf (Xdmf3ReaderS, "Xdmf3 Reader
           (Top Level Partition)", in ParaView 5.11);
  xdmf3    Xdmf3ReaderT, "Xdmf3 Reader";
  xdmf2    XDMFReader, the legacy "XDMF Reader".
It asserts, for every reader:
  - the particle block has cells == points > 0 at every time step, each cell one vertex (the
    readers make a VTK_POLY_VERTEX of one point) on the point of its own index (cell i is point i);
  - the number of time steps equals the number of <Time> values of the file, and is > 1 when the
    file has several frames.
Then it renders frame K (default: the last) as the default reader gives it to PNG (default:
beside the .xmf, named like it with .png): the particle cells as spheres of their diameter,
coloured by it (points without cells are not drawn, as in ParaView's own views), the walls as a
translucent surface, framed on the particles. Exit code 0 when every check passes, 1 otherwise.
"""
import argparse
import os
import re
import sys

from paraview import servermanager as sm
from paraview import simple
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
import numpy as np
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL render window)
from vtkmodules.vtkCommonCore import vtkLookupTable
from vtkmodules.vtkCommonDataModel import VTK_POLY_VERTEX, VTK_VERTEX
from vtkmodules.vtkFiltersCore import vtkCleanPolyData, vtkGlyph3D
from vtkmodules.vtkFiltersGeometry import vtkGeometryFilter
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderer, vtkRenderWindow,
                                         vtkTextActor, vtkWindowToImageFilter)

READERS = {
    "default": None,
    "xdmf3": "Xdmf3ReaderT",
    "xdmf2": "XDMFReader",
}


def open_reader(kind, path):
    if kind == "default":
        return simple.OpenDataFile(path)
    if kind == "xdmf2":
        return simple.XDMFReader(FileNames=[path])
    return getattr(simple, READERS[kind])(FileName=[path])


def leaves(data):
    """The non-composite blocks of a dataset, in order."""
    if not data.IsA("vtkCompositeDataSet"):
        return [data]
    out = []
    it = data.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        out.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    return out


def split(data):
    """(particle blocks, wall blocks) of one time step."""
    particles, walls = [], []
    for b in leaves(data):
        if b.GetPointData().GetArray("diameter_m") is not None:
            particles.append(b)
        elif b.GetCellData().GetArray("wall") is not None:
            walls.append(b)
    return particles, walls


def connectivity_problem(block):
    """None if every cell of BLOCK is one vertex, on the point of its own index, else what is wrong.
    (The XDMF readers make a Polyvertex of one node per element a VTK_POLY_VERTEX of one point.)"""
    n = block.GetNumberOfCells()
    types = vtk_to_numpy(block.GetCellTypesArray()) if n else np.zeros(0)
    if n and not np.all((types == VTK_VERTEX) | (types == VTK_POLY_VERTEX)):
        return "cells that are not vertices (types %s)" % sorted(set(types.tolist()))
    cells = block.GetCells()
    conn = vtk_to_numpy(cells.GetConnectivityArray()) if n else np.zeros(0)
    offsets = vtk_to_numpy(cells.GetOffsetsArray()) if n else np.zeros(1)
    if not (np.array_equal(conn, np.arange(n)) and np.array_equal(offsets, np.arange(n + 1))):
        return "cell i is not the vertex of point i"
    return None


def span(values):
    lo, hi = min(values), max(values)
    return "%d" % lo if lo == hi else "%d..%d" % (lo, hi)


def check(kind, path, frames_in_file):
    """Checks one reader; returns (failures, reader, time values)."""
    failures = []
    reader = open_reader(kind, path)
    name = reader.GetXMLName()
    tv = reader.TimestepValues
    times = list(tv) if hasattr(tv, "__len__") else ([tv] if tv is not None else [])
    if frames_in_file > 1 and len(times) != frames_in_file:
        failures.append("%d time steps, the file has %d frames" % (len(times), frames_in_file))
    pts, cells, wall_pts, wall_cells = [], [], [], []
    for k, t in enumerate(times or [None]):
        if t is None:
            reader.UpdatePipeline()
        else:
            reader.UpdatePipeline(t)
        particles, walls = split(sm.Fetch(reader))
        where = "step %d (t = %.6g s)" % (k, t if t is not None else 0.0)
        if len(particles) != 1:
            failures.append("%s: %d particle blocks" % (where, len(particles)))
            continue
        p = particles[0]
        n, c = p.GetNumberOfPoints(), p.GetNumberOfCells()
        pts.append(n)
        cells.append(c)
        if not (c == n > 0):
            failures.append("%s: %d particle points, %d cells" % (where, n, c))
        else:
            problem = connectivity_problem(p)
            if problem:
                failures.append("%s: %s" % (where, problem))
        wall_pts.append(sum(w.GetNumberOfPoints() for w in walls))
        wall_cells.append(sum(w.GetNumberOfCells() for w in walls))
    line = "%-8s %-13s %3d time steps; particles: points %s, cells %s" % (
        kind, name, len(times), span(pts) if pts else "-", span(cells) if cells else "-")
    if any(wall_cells):
        line += "; walls: points %s, cells %s" % (span(wall_pts), span(wall_cells))
    print(line + ("  FAIL" if failures else "  ok (cells == points, cell i is point i)"))
    for f in failures[:10]:
        print("    FAIL " + f)
    if len(failures) > 10:
        print("    ... and %d more" % (len(failures) - 10))
    return failures, reader, times


def render(reader, times, frame, png, title):
    t = times[frame] if times else None
    if t is None:
        reader.UpdatePipeline()
    else:
        reader.UpdatePipeline(t)
    particles, walls = split(sm.Fetch(reader))
    ren = vtkRenderer()
    ren.SetBackground(1.0, 1.0, 1.0)
    lut = vtkLookupTable()
    lut.SetHueRange(0.667, 0.0)
    d = np.concatenate([vtk_to_numpy(p.GetPointData().GetArray("diameter_m")) for p in particles]) \
        if particles else np.zeros(0)
    if d.size:
        lut.SetTableRange(d.min() * 1e6, d.max() * 1e6)
    lut.Build()
    drawn = 0
    for p in particles:
        # The vertex cells' points only: a point without a cell is not drawn, as in ParaView.
        geo = vtkGeometryFilter()
        geo.SetInputData(p)
        clean = vtkCleanPolyData()  # drops the points no cell uses
        clean.PointMergingOff()
        clean.SetInputConnection(geo.GetOutputPort())
        clean.Update()
        poly = clean.GetOutput()
        if poly.GetNumberOfVerts() == 0:
            continue
        drawn += poly.GetNumberOfVerts()
        um = vtk_to_numpy(poly.GetPointData().GetArray("diameter_m")) * 1e6
        arr = numpy_to_vtk(np.ascontiguousarray(um), deep=1)
        arr.SetName("diameter_um")
        poly.GetPointData().AddArray(arr)
        poly.GetPointData().SetActiveScalars("diameter_m")
        sphere = vtkSphereSource()
        sphere.SetRadius(0.5)  # scaled by the diameter
        sphere.SetThetaResolution(12)
        sphere.SetPhiResolution(8)
        glyph = vtkGlyph3D()
        glyph.SetInputData(poly)
        glyph.SetSourceConnection(sphere.GetOutputPort())
        glyph.SetScaleModeToScaleByScalar()
        glyph.SetScaleFactor(1.0)
        glyph.OrientOff()
        m = vtkPolyDataMapper()
        m.SetInputConnection(glyph.GetOutputPort())
        m.SetLookupTable(lut)
        m.UseLookupTableScalarRangeOn()
        m.SetScalarModeToUsePointFieldData()
        m.SelectColorArray("diameter_um")
        a = vtkActor()
        a.SetMapper(m)
        ren.AddActor(a)
    for w in walls:
        geo = vtkGeometryFilter()
        geo.SetInputData(w)
        geo.Update()
        m = vtkPolyDataMapper()
        m.SetInputData(geo.GetOutput())
        m.ScalarVisibilityOff()
        a = vtkActor()
        a.SetMapper(m)
        a.GetProperty().SetColor(0.55, 0.55, 0.6)
        a.GetProperty().SetOpacity(0.35)
        a.GetProperty().EdgeVisibilityOn()
        a.GetProperty().SetEdgeColor(0.3, 0.3, 0.35)
        ren.AddActor(a)
    bar = vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle("diameter (\u00b5m)")
    bar.SetNumberOfLabels(4)
    bar.SetLabelFormat("%.0f")
    bar.SetWidth(0.08)
    bar.SetHeight(0.5)
    bar.SetPosition(0.9, 0.25)
    for prop in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
        prop.SetColor(0, 0, 0)
        prop.SetFontSize(14)
        prop.BoldOff()
        prop.ItalicOff()
        prop.ShadowOff()
    bar.UnconstrainedFontSizeOn()
    ren.AddActor2D(bar)
    text = vtkTextActor()
    text.SetInput("%s\n%s, t = %.4g s: %d particle cells, %d wall triangles" % (
        title, reader.GetXMLName(), t if t is not None else 0.0, drawn,
        sum(w.GetNumberOfCells() for w in walls)))
    text.GetTextProperty().SetColor(0, 0, 0)
    text.GetTextProperty().SetFontSize(16)
    text.SetPosition(10, 10)
    ren.AddActor2D(text)
    # Framed on all the particle block's points (with or without cells), so a file whose
    # particles have no cells shows the same view, empty.
    box = [np.inf, -np.inf] * 3
    for p in particles:
        b = p.GetBounds()
        if p.GetNumberOfPoints():
            for i in range(3):
                box[2 * i], box[2 * i + 1] = min(box[2 * i], b[2 * i]), max(box[2 * i + 1], b[2 * i + 1])
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(0, 0, 0)
    cam.SetPosition(0.35, -1.0, 0.45)  # from the front (-y), a little from +x and above
    cam.SetViewUp(0, 0, 1)
    if np.isfinite(box).all():
        ren.ResetCamera(box)
        cam.Zoom(1.1)
    else:
        ren.ResetCamera()
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(1400, 800)
    win.AddRenderer(ren)
    win.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.Update()
    out = vtkPNGWriter()
    out.SetFileName(png)
    out.SetInputConnection(grab.GetOutputPort())
    out.Write()
    print("rendered %s: frame %d, t = %.6g s, %d particle cells, %d wall triangles" % (
        png, frame if frame >= 0 else len(times) + frame, t if t is not None else 0.0, drawn,
        sum(w.GetNumberOfCells() for w in walls)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("xmf")
    ap.add_argument("--png", help="the picture (default: beside the .xmf, with .png)")
    ap.add_argument("--frame", type=int, default=-1, help="the time step to render (default: the last)")
    ap.add_argument("--readers", default="default,xdmf3,xdmf2",
                    help="comma-separated among default, xdmf3, xdmf2 (default: all three)")
    args = ap.parse_args()
    path = os.path.abspath(args.xmf)
    with open(path) as fh:
        frames = len(re.findall(r"<Time Value=", fh.read()))
    print("%s: %d frames" % (path, frames))
    failures = 0
    rendered = None
    for kind in args.readers.split(","):
        if kind not in READERS:
            sys.exit("unknown reader %r (default, xdmf3, xdmf2)" % kind)
        f, reader, times = check(kind, path, frames)
        failures += len(f)
        if rendered is None:
            rendered = (reader, times)
    if rendered:
        png = args.png or os.path.splitext(path)[0] + ".png"
        render(rendered[0], rendered[1], args.frame, png, path)
    print("FAIL: %d check(s) failed" % failures if failures else "OK: particles are cells in every reader")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
