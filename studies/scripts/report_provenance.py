"""The provenance part of `powderbed report` (report.py): which build computed the results, when,
from which files and overrides, and the resolved configs (each config as the run read it, after
every `--set` and `set:`), written beside the page as YAML files and linked from it.

Everything comes from the result files (summary.json of a calibration or spreading study,
result.json of the spreading cases, pipeline.json of a pipeline); a key an older result lacks is
"not recorded". A result's date is its `written_at` (UTC); for a result written before the
results carried it, the file's modification time, marked as such.
"""
import datetime
import json
import os

import report_html

NOT_RECORDED = "not recorded"
# Keys a result may carry its command line in.
COMMAND_KEYS = ("command_line", "command", "argv")


def read_json(path):
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def file_time(path):
    """The modification time of path as local ISO date and time, or None."""
    try:
        t = os.path.getmtime(path)
    except OSError:
        return None
    return datetime.datetime.fromtimestamp(t).astimezone().strftime("%Y-%m-%d %H:%M:%S %Z")


def mtime(path):
    try:
        return os.path.getmtime(path)
    except OSError:
        return None


def written_time(path, record):
    """(sort key, text) of when the result at path was written: its `written_at`, else the file's
    modification time, or None."""
    stamp = (record or {}).get("written_at")
    if isinstance(stamp, str) and stamp:
        try:
            t = datetime.datetime.strptime(stamp, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=datetime.timezone.utc)
            return t.timestamp(), t.astimezone().strftime("%Y-%m-%d %H:%M:%S %Z")
        except ValueError:
            pass
    when = file_time(path)
    return (mtime(path), when + " (file time)") if when else None


def command_of(record):
    """The recorded command line (a string, or a list of arguments), or None."""
    for key in COMMAND_KEYS:
        v = record.get(key) if record else None
        if isinstance(v, list) and v:
            return " ".join(str(a) for a in v)
        if isinstance(v, str) and v:
            return v
    return None


def revision_text(rev):
    if not rev:
        return NOT_RECORDED
    return rev + (" (built from a working tree with uncommitted changes)" if rev.endswith("-dirty") else "")


def quoted(args):
    return " ".join(f"'{a}'" if any(c in a for c in " {}[],;*?$'\"") else a for a in args)


def write_config(out_dir, rel, text):
    """Writes text to out_dir/rel (folders made); returns rel, the link."""
    path = os.path.join(out_dir, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    report_html.write_atomic(path, text if text.endswith("\n") else text + "\n")
    return rel


def base_name(path, default):
    name = os.path.basename(path or "")
    return name if name.endswith((".yaml", ".yml")) else default


class Provenance:
    """Collects rows [(what, value)] and resolved configs [(title, link, text)] part by part."""

    def __init__(self, out_dir):
        self.out_dir = out_dir
        self.rows = []
        self.configs = []
        self.revisions = []  # (where, revision)
        self.versions = []
        self.written = []  # (modification time, ISO text) of the parts' result files

    def config(self, title, rel, text):
        if not text:
            return None
        link = write_config(self.out_dir, rel, text)
        self.configs.append((title, link, text))
        return report_html.Link(link, link)

    def note_build(self, where, record):
        if record.get("git_revision"):
            self.revisions.append((where, record["git_revision"]))
        if record.get("powderbed_version"):
            self.versions.append((where, record["powderbed_version"]))

    def pipeline(self, d):
        path = os.path.join(d, "pipeline.json")
        p = read_json(path)
        if p is None:
            return
        self.note_build("pipeline", p)
        stale = any(os.path.exists(s) and os.path.getmtime(s) > os.path.getmtime(path)
                    for s in (os.path.join(d, "calibration", "summary.json"), os.path.join(d, "spreading", "summary.json")))
        written = written_time(path, p)
        when = written[1] if written else None
        self.rows.append(("pipeline", "pipeline.json" + (f", written {when}" if when else "") +
                          (" (older than the stages' results: from an earlier run of this folder; the pipeline "
                           "writes it after the report)" if stale else "")))
        self.rows.append(("pipeline: file", p.get("config_file") or NOT_RECORDED))
        for stage in ("calibration", "spreading"):
            s = p.get(stage) or {}
            sets = s.get("set") or []
            wall = s.get("wall_time_s")
            self.rows.append((f"pipeline: {stage}", (s.get("file") or NOT_RECORDED) +
                              (f", overrides {quoted(sets)}" if sets else ", no overrides") +
                              (f", {wall:.0f} s wall" if isinstance(wall, (int, float)) else "")))
        if isinstance(p.get("wall_time_s"), (int, float)):
            self.rows.append(("pipeline: wall time", f"{p['wall_time_s']:.0f} s"))
        cmd = command_of(p)
        self.rows.append(("pipeline: command line", cmd or f"{NOT_RECORDED}; equivalent: powderbed pipeline "
                          f"{p.get('config_file', 'FILE')} --out {d} (the stage overrides above from the file "
                          "or from --set)"))

    def calibration(self, d, summary):
        self.note_build("calibration", summary)
        path = os.path.join(d, "summary.json")
        written = written_time(path, summary)
        when = written[1] if written else None
        if written:
            self.written.append(written)
        self.rows.append(("calibration", f"{d}/summary.json" + (f", written {when}" if when else "")))
        overrides = summary.get("overrides") or []
        self.rows.append(("calibration: file", (summary.get("config_file") or NOT_RECORDED) +
                          (f", overrides {quoted(overrides)}" if overrides else
                           (", no overrides" if "overrides" in summary else ""))))
        cmd = command_of(summary)
        if not cmd and summary.get("config_file") and "overrides" in summary:
            cmd = (f"{NOT_RECORDED}; equivalent: powderbed calibrate {summary['config_file']} " +
                   "".join(f"--set {quoted([o])} " for o in overrides) + f"--out {d}")
        self.rows.append(("calibration: command line", cmd or NOT_RECORDED))
        for key, what in (("mpi_ranks", "MPI ranks"), ("seeds", "seeds")):
            if key in summary:
                self.rows.append((f"calibration: {what}", ", ".join(map(str, summary[key]))
                                  if isinstance(summary[key], list) else str(summary[key])))
        links = []
        main = self.config("calibration (resolved)", f"configs/calibration/{base_name(summary.get('config_file'), 'calibrate.yaml')}",
                           summary.get("config"))
        if main:
            links.append(main)
        for name, ex in (summary.get("experiments") or {}).items():
            if isinstance(ex, dict):
                link = self.config(f"calibration: {name} experiment (resolved, {ex.get('file', '')})",
                                   f"configs/calibration/{base_name(ex.get('file'), name + '.yaml')}", ex.get("config"))
                if link:
                    links.append(link)
        self.rows.append(("calibration: resolved configs",
                          sum(([lk, ", "] for lk in links), [])[:-1] if links else NOT_RECORDED))

    def spreading(self, d, summary, results):
        self.note_build("spreading", summary)
        written = written_time(os.path.join(d, "summary.json"), summary)
        when = written[1] if written else None
        if written:
            self.written.append(written)
        self.rows.append(("spreading", f"{d}/summary.json" + (f", written {when}" if when else "")))
        self.rows.append(("spreading: file", summary.get("config_file") or NOT_RECORDED))
        if summary.get("calibration"):
            self.rows.append(("spreading: calibration", summary["calibration"]))
        cmd = command_of(summary)
        self.rows.append(("spreading: command line", cmd or NOT_RECORDED + (
            " (the resolved config below holds every override and the calibrated values)" if summary.get("config") else "")))
        for name, r in sorted(results.items()):
            self.note_build(f"case {name}", r)
            if r.get("fill_git_revision") and r.get("fill_git_revision") != r.get("git_revision"):
                self.revisions.append((f"case {name}: its fill (reused)", r["fill_git_revision"]))
        threads = sorted({r.get("threads") for r in results.values() if r.get("threads") is not None})
        if threads:
            self.rows.append(("spreading: threads per case", ", ".join(map(str, threads))))
        link = self.config("spreading (resolved)", f"configs/spreading/{base_name(summary.get('config_file'), 'spreading.yaml')}",
                           summary.get("config"))
        self.rows.append(("spreading: resolved config", link or NOT_RECORDED))

    def build_rows(self):
        """The version and revision rows: one value when all parts agree, else each part's."""
        rows = []
        for what, pairs in (("version", self.versions), ("git revision", self.revisions)):
            values = sorted({v for _, v in pairs})
            if not values:
                rows.append((what, NOT_RECORDED))
            elif len(values) == 1:
                rows.append((what, ("powderbed " + values[0]) if what == "version" else revision_text(values[0])))
            else:
                by = {}
                for where, v in pairs:
                    by.setdefault(v, []).append(where)
                rows.append((what, "differs between the parts: " + "; ".join(
                    f"{v}: {', '.join(ws[:4])}{' ...' if len(ws) > 4 else ''}" for v, ws in by.items())))
        return rows

    def headline(self):
        """One line for the top of the page."""
        versions = sorted({v for _, v in self.versions})
        revisions = sorted({v for _, v in self.revisions})
        made = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
        written = f"results written {max(self.written)[1]}; " if self.written else ""
        return (f"powderbed {', '.join(versions) or '(version not recorded)'}, git revision "
                f"{', '.join(revisions) or NOT_RECORDED}; {written}report made {made}. Files, overrides and the "
                "resolved configs: see Provenance at the end.")

    def section(self):
        rows = self.build_rows() + [list(r) for r in self.rows]
        rows.append(("report made", datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M:%S %Z")))
        return {"title": "Provenance", "source": None, "figures": [], "notes": [
                    "The build, the files and the overrides of every part, from the result files. Dates are when "
                    "each result was written (its written_at), or a file's modification time where it says so. The resolved configs are the files as the run read them, after "
                    "every override (and, for the spreading study, with the calibrated values): they are written "
                    "beside this page (configs/) and shown below."],
                "tables": [("Build, files and commands", ["", ""], rows)],
                "details": [(f"{title}: {link}", text) for title, link, text in self.configs]}
