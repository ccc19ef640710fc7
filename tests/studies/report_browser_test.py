#!/usr/bin/python3
"""Opens each kind of report.html (studies/report.hpp) in headless Chromium and checks it.

For `magmas paper`, `magmas plan`, `magmas bench lqr-vs-mpc` and `magmas sweep` (short runs), this test
  1. runs the verb, which writes OUT/<kind>/report.html;
  2. checks the file is self-contained: no src= or href= to http:// or https://, a
     <script> with the data, under the size bound (5 MB);
  3. opens the report in headless Chromium at two times of the animation (URL fragment
     #t=T&group=G&exaggeration=1: paused at T) with --dump-dom and --screenshot (two loads
     side by side per time) and fails on any console
     message (the page writes none: Chromium's stderr CONSOLE lines) and on any error the
     page caught (window.onerror, console.error: its <pre id="magmas-state">);
  4. for every panel, takes the log row the page shows (the time it reports must be the
     nearest log frame to T) and computes the joint positions from the log independently of
     the page: forward kinematics of the logged joint angles with the link lengths of the
     system file (and, for simulator logs, checks them against the logged end-effector
     position pe_x, pe_y); maps them to page pixels with the page's world-to-pixel map and
     requires (a) the joints the page says it drew within 1 px of them, (b) in the
     screenshot, the end-effector joint's colour at that pixel and the tip's colour at the
     logged load tip (tip_x, tip_y: with exaggeration 1 the drawn load is the model's);
  5. keeps the screenshot of each time (OUT/report_<kind>_t<T>.png, the test's artefacts)
     and requires the animation panels to differ between the two times;
  6. (paper) opened without a time, the animation plays: its time advances.
Exit code 0: pass; 1: fail; 77: skipped (no chromium, and CI is not "true": in CI a
missing chromium fails). --docs DIR also writes one screenshot per kind, at the page's
default deflection exaggeration, to DIR/report_<kind>.png (the README's;
scripts/report_screenshots.sh).
"""
import argparse
import html
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

SKIP = 77
JOINT_RGB = (212, 0, 212)  # report.js JOINT_COLOR
TIP_RGB = (0, 150, 0)      # report.js TIP_COLOR
WINDOW = (1400, 1000)


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def run(cmd, timeout=120, cwd=None):
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd)
    if p.returncode != 0:
        fail("%s exited %d:\n%s\n%s" % (" ".join(cmd), p.returncode, p.stdout[-2000:], p.stderr[-2000:]))
    return p, time.time() - t0


def chromium_cmd(chromium, profile):
    return [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--enable-logging=stderr", "--v=0", "--user-data-dir=" + profile,
            "--window-size=%d,%d" % WINDOW, "--virtual-time-budget=1000"]


def console_lines(stderr):
    return [l for l in stderr.splitlines() if ":CONSOLE" in l or "Uncaught" in l]


def open_page(chromium, profile, url, png, timeout=120):
    """Two headless loads of `url`, run side by side: its DOM (the page's state) and, unless
    png is None, its screenshot (saved to png). Not one load with both flags: Chromium 156 hangs on that for a
    large page (the default 30 s paper report)."""
    cmds = [chromium_cmd(chromium, os.path.join(profile, "dom")) + ["--dump-dom", url]]
    if png:
        cmds.append(chromium_cmd(chromium, os.path.join(profile, "shot")) + ["--screenshot=" + png, url])
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for c in cmds]
    outs = []
    for c, p in zip(cmds, procs):
        try:
            out, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            for q in procs:
                q.kill()
            fail("%s timed out after %d s" % (" ".join(c), timeout))
        if p.returncode != 0:
            fail("%s exited %d:\n%s" % (" ".join(c), p.returncode, err[-2000:]))
        msgs = console_lines(err)
        if msgs:
            fail(url + ": console messages:\n" + "\n".join(msgs))
        outs.append(out)
    m = re.search(r'<pre id="magmas-state">(.*?)</pre>', outs[0], re.S)
    if not m or not m.group(1).strip():
        fail(url + ": the page wrote no state (its script did not run?)")
    state = json.loads(html.unescape(m.group(1)))
    if not state.get("ready"):
        fail(url + ": page not ready: " + m.group(1)[:300])
    if state["errors"]:
        fail(url + ": errors in the page: " + "; ".join(state["errors"]))
    if not png:
        return state, None
    if not os.path.exists(png):
        fail(url + ": no screenshot written")
    return state, load_png(png)


def load_png(path):
    import numpy as np
    try:
        from PIL import Image
        img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    except ImportError:
        import matplotlib.image as mpimg
        img = (np.asarray(mpimg.imread(path))[:, :, :3] * 255).round().astype(int)
    return img


def read_csv(path):
    header, rows = None, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or (header is None and line.startswith("#")):
                continue
            if header is None:
                header = line.split(",")
            else:
                rows.append([float(v) for v in line.split(",")])
    return header, rows


def link_lengths(config_path):
    """arm.links[*].length of a system file (PyYAML if installed, else the block-list form
    `- {mass: .., length: ..}` of experiments/configs/*.yaml)."""
    text = open(config_path).read()
    try:
        import yaml
        return [float(link["length"]) for link in yaml.safe_load(text)["arm"]["links"]]
    except ImportError:
        block = re.search(r"^arm:\n((?:[ \t].*\n|\n)*)", text, re.M).group(1)
        links = block[block.index("links:"):]
        return [float(v) for v in re.findall(r"length:\s*([-+0-9.eE]+)", links)]


def joints_from_row(header, row, lengths):
    """Forward kinematics of the logged joint angles (relative angles, base at the origin)."""
    n = len(lengths)
    names = ["q%d" % (i + 1) for i in range(n)] if "q1" in header else ["theta%d" % (i + 1) for i in range(n)]
    acc, x, y, pts = 0.0, 0.0, 0.0, [(0.0, 0.0)]
    for i in range(n):
        acc += row[header.index(names[i])]
        x += lengths[i] * math.cos(acc)
        y += lengths[i] * math.sin(acc)
        pts.append((x, y))
    return pts


def colour_near(img, px, py, rgb, tol=40, radius=1):
    """True if a pixel within `radius` of (px, py) has colour rgb (each channel within tol)."""
    cx, cy = int(round(px)), int(round(py))
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            yy, xx = cy + dy, cx + dx
            if 0 <= yy < img.shape[0] and 0 <= xx < img.shape[1]:
                if all(abs(int(img[yy, xx, c]) - rgb[c]) <= tol for c in range(3)):
                    return True
    return False


def check_report(kind, path, config, times, group, chromium, profile, out_dir, frame_rate=30.0):
    import numpy as np
    text = open(path, encoding="utf-8").read()
    size = os.path.getsize(path)
    if size > 5 * 1024 * 1024:
        fail("%s: %d bytes, above 5 MB" % (path, size))
    remote = re.findall(r'(?:src|href)\s*=\s*["\']?\s*(?:https?:)?//', text, re.I)
    if remote:
        fail("%s: refers to the network: %s" % (path, remote[:3]))
    if 'id="magmas-data"' not in text:
        fail(path + ": no inline data")
    lengths = link_lengths(config)
    logs = {}
    shots, states = [], []
    for t in times:
        url = "file://%s#t=%g&group=%d&exaggeration=1" % (os.path.abspath(path), t, group)
        png = os.path.join(out_dir, "report_%s_t%g.png" % (kind, t))
        state, img = open_page(chromium, profile, url, png)
        if not state["panels"]:
            fail(url + ": no animation panel")
        for p in state["panels"]:
            log = p["log"]
            if log not in logs:
                logs[log] = read_csv(log)
            header, rows = logs[log]
            ts = [r[0] for r in rows]
            # The page shows the nearest of its frames (the log decimated to ~frame_rate Hz).
            if abs(p["frame_t"] - min(t, ts[-1])) > 1.0 / frame_rate + 1e-6:
                fail("%s: panel '%s' shows t = %g for t = %g" % (url, p["label"], p["frame_t"], t))
            i = min(range(len(ts)), key=lambda k: abs(ts[k] - p["frame_t"]))
            if abs(ts[i] - p["frame_t"]) > 1e-4:
                fail("%s: frame time %g is no log time (nearest %g)" % (url, p["frame_t"], ts[i]))
            row = rows[i]
            pts = joints_from_row(header, row, lengths)
            if "pe_x" in header:
                pe = (row[header.index("pe_x")], row[header.index("pe_y")])
                if math.hypot(pe[0] - pts[-1][0], pe[1] - pts[-1][1]) > 1e-6:
                    fail("%s: the test's kinematics %s differ from the log's pe %s" % (log, pts[-1], pe))
            m = p["map"]
            to_px = lambda x, y: (m["x0"] + m["s"] * x, m["y0"] - m["s"] * y)
            for j, (wx, wy) in enumerate(pts):
                ex, ey = to_px(wx, wy)
                dx, dy = p["joints"][j][0] - ex, p["joints"][j][1] - ey
                if math.hypot(dx, dy) > 1.0:
                    fail("%s: panel '%s' joint %d drawn at %s, the log puts it at (%.1f, %.1f)"
                         % (url, p["label"], j, p["joints"][j], ex, ey))
            ex, ey = to_px(*pts[-1])
            if not colour_near(img, ex, ey, JOINT_RGB):
                fail("%s: no joint colour at the end effector's pixel (%.1f, %.1f): %s"
                     % (png, ex, ey, img[int(round(ey)), int(round(ex))]))
            tip = to_px(row[header.index("tip_x")], row[header.index("tip_y")])
            if math.hypot(p["tip"][0] - tip[0], p["tip"][1] - tip[1]) > 1.0:
                fail("%s: tip drawn at %s, the log puts it at %s" % (url, p["tip"], tip))
            if not colour_near(img, tip[0], tip[1], TIP_RGB):
                fail("%s: no tip colour at the logged tip's pixel (%.1f, %.1f)" % (png, tip[0], tip[1]))
        shots.append(img)
        states.append(state)
    # The picture changes: the panels' pixels differ between the two times.
    changed = 0
    for p in states[0]["panels"]:
        r = p["rect"]
        x0, y0 = int(r["left"]), int(r["top"])
        x1, y1 = x0 + int(r["width"]), y0 + int(r["height"])
        a, b = shots[0][y0:y1, x0:x1], shots[1][y0:y1, x0:x1]
        frac = float(np.mean(np.any(a != b, axis=2)))
        if frac < 1e-3:
            fail("%s: panel '%s' is the same picture at t = %g and %g (%.4f %% of pixels differ)"
                 % (path, p["label"], times[0], times[1], 100 * frac))
        changed += 1
    moved = max(math.hypot(a[0] - b[0], a[1] - b[1])
                for a, b in zip(states[0]["panels"][0]["joints"], states[1]["panels"][0]["joints"]))
    if moved < 1.0:
        fail("%s: the arm did not move between t = %g and %g" % (path, times[0], times[1]))
    if kind == "paper":  # opened without a time, the animation plays (virtual time runs its frames)
        url = "file://%s" % os.path.abspath(path)
        state, _ = open_page(chromium, profile, url, None)
        if not state["t"] > 0:
            fail(url + ": the animation does not play (t = %s after the virtual time budget)" % state["t"])
    print("%s: ok (%d bytes, %d panels, checked at t = %s)" % (kind, size, changed, times))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--magmas", required=True)
    ap.add_argument("--source", required=True, help="the source tree (configs, tasks)")
    ap.add_argument("--out", required=True, help="artefact directory (reports, screenshots)")
    ap.add_argument("--docs", help="copy one screenshot per kind to DIR/report_<kind>.png")
    a = ap.parse_args()
    t_start = time.time()
    chromium = find_chromium()
    if not chromium:
        msg = "chromium not found (Debian: apt-get install chromium; scripts/setup.sh installs it)"
        if os.environ.get("CI", "").lower() == "true":
            fail(msg + ": required when CI=true")
        print("SKIP: " + msg)
        return SKIP
    a.out = os.path.abspath(a.out)
    os.makedirs(a.out, exist_ok=True)
    # The verbs run in the source tree with relative inputs (as a user types them; the
    # report shows them); the outputs go to absolute paths in the build tree.
    a.magmas = os.path.abspath(a.magmas)
    config = "experiments/configs/paper.yaml"
    task = "experiments/tasks/rest_to_rest.yaml"
    runs = {
        "paper": ([a.magmas, "paper", "--config", config, "--duration", "4", "--no-figures"], [1.0, 3.0], 1),
        "plan": ([a.magmas, "plan", "--config", config, "--task", task, "--intervals", "20", "--no-figure",
                  "--compare"], [0.5, 2.0], 0),
        "bench": ([a.magmas, "bench", "lqr-vs-mpc", "--config", config, "--scenarios", "pulse", "--controllers",
                   "lqr,mpc", "--duration", "4", "--no-figures"], [1.0, 3.0], 0),
        # The sweep's report animates its hardest case (a perturbed plant: same arm, so the
        # config's link lengths still place the joints).
        "sweep": ([a.magmas, "sweep", "--spec", "experiments/sweeps/tiny.yaml", "--no-figures"], [1.0, 3.0], 0),
    }
    profile = tempfile.mkdtemp(prefix="magmas-chromium-")
    try:
        for kind, (cmd, times, group) in runs.items():
            out = os.path.join(a.out, kind)
            shutil.rmtree(out, ignore_errors=True)
            run(cmd + ["--out", out], cwd=a.source)
            report = os.path.join(out, "report.html")
            if not os.path.exists(report):
                fail("%s wrote no %s" % (kind, report))
            check_report(kind, report, os.path.join(a.source, config), times, group, chromium, profile, a.out)
            if a.docs:  # the README's picture: the page's default deflection exaggeration
                os.makedirs(a.docs, exist_ok=True)
                url = "file://%s#t=%g&group=%d" % (os.path.abspath(report), times[1], group)
                open_page(chromium, profile, url, os.path.join(a.docs, "report_%s.png" % kind))
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    print("all reports ok in %.1f s" % (time.time() - t_start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
