#!/usr/bin/env python3
"""The report of a results folder: PNG figures and one HTML page, DIR/report/index.html, with the
figures beside it (relative links, so the folder can be copied or mailed as it is).

    /usr/bin/python3 studies/scripts/report.py DIR        (what `powderbed report DIR` runs)

DIR is recognised as
  * a calibration (`powderbed calibrate`): DIR/summary.json and DIR/evaluations/*.json;
  * a spreading study (`powderbed spread`): DIR/summary.json and DIR/cases/;
  * a pipeline (`powderbed pipeline`): DIR/calibration/ and/or DIR/spreading/, each as above.
The page ends with the provenance (build, files, overrides, dates); the resolved configs are
written to DIR/report/configs/ and linked from it (report_provenance.py).
Every results file is read and checked before DIR/report/ is made: a summary or an evaluation that
is not what the commands write is refused with one line `powderbed: error: PATH: expected ...,
got ...` on stderr, and nothing is written.
Exit code 0 when the report is written, 2 when DIR holds none of these or a file of it is damaged.
Needs Debian's python3-matplotlib, python3-h5py and python3-numpy (scripts/install-deps.sh).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the sibling modules

import report_calibration  # noqa: E402
import report_html  # noqa: E402
import report_provenance  # noqa: E402
import report_spreading  # noqa: E402


def parts_of(d):
    """[(kind, folder, file name prefix)] of what d holds."""
    if report_calibration.is_calibration_dir(d):
        return [("calibration", d, "calibration_")]
    if report_spreading.is_spreading_dir(d):
        return [("spreading", d, "spreading_")]
    parts = []
    cal, spr = os.path.join(d, "calibration"), os.path.join(d, "spreading")
    if report_calibration.is_calibration_dir(cal):
        parts.append(("calibration", cal, "calibration_"))
    if report_spreading.is_spreading_dir(spr):
        parts.append(("spreading", spr, "spreading_"))
    return parts


def read_parts(d):
    """[(kind, folder, file name prefix, what the part's load returned)] of what d holds, every
    file read and checked (report_calibration.InputError names the first bad one)."""
    out = []
    for kind, folder, prefix in parts_of(d):
        module = report_calibration if kind == "calibration" else report_spreading
        out.append((kind, folder, prefix, module.load(folder)))
    return out


def main(d):
    try:
        parts = read_parts(d)
    except report_calibration.InputError as e:
        print(f"powderbed: error: {e}", file=sys.stderr)
        return 2
    if not parts:
        print(f"powderbed: error: {d}: no results to report: expected summary.json with evaluations/ "
              "(a calibration), summary.json with cases/ (a spreading study), or calibration/ and "
              "spreading/ (a pipeline)", file=sys.stderr)
        return 2
    out = os.path.join(d, "report")
    os.makedirs(out, exist_ok=True)
    sections = []
    prov = report_provenance.Provenance(out)
    prov.pipeline(d)
    for kind, folder, prefix, loaded in parts:
        module = report_calibration if kind == "calibration" else report_spreading
        sections.append(module.section(folder, out, prefix, loaded))
        if kind == "calibration":
            prov.calibration(folder, loaded[0])
        else:
            prov.spreading(folder, *loaded)
    sections.append(prov.section())
    title = "PowderBed report: " + os.path.basename(os.path.abspath(d))
    index = os.path.join(out, "index.html")
    report_html.write_atomic(index, report_html.page(title, sections, notes=[prov.headline()]))
    n = sum(len(s["figures"]) for s in sections)
    print(f"powderbed report: {n} figure(s), {' + '.join(p[0] for p in parts)}\n  report     {index}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
