"""`mmsgen view` and `mmsgen run --view`: the 3D view of a run, checked in a real browser.

Debian's Chromium (installed by `make test`, as the cross toolchain is) loads each page headless,
with every host name unresolvable, so that a page reaching for the network fails loudly; it must
log nothing but the test's own probe line. The probe gives the matrix from ground coordinates to
clip space, and the screenshot's pixels are checked where two computations nobody in the viewer
made put the wheels: the hubs from the numeric reference's forward kinematics (mmsgen.analysis.reference,
its own numpy implementation of eq. (1)) at the CSV's pose and joint coordinates, and the contact
points the emitted C wrote into the CSV.
"""
from __future__ import annotations

import colorsys
import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from mmsgen import api
from mmsgen.export import view as V
from mmsgen.analysis.reference import Reference, quat_to_R

from .conftest import MODELS, ROOT

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--enable-logging=stderr", "--v=0",
         "--host-resolver-rules=MAP * ~NOTFOUND"]          # no network: a page that reaches for it fails
CONSOLE = re.compile(r':INFO:CONSOLE[^\]]*\] "(.*)", source: ')
# the browser's own note when the screenshot reads the canvas back (the page reads no pixels)
READBACK = re.compile(r"^\[\.WebGL-0x[0-9a-f]+\]GL Driver Message \(OpenGL, Performance, GL_CLOSE_PATH_NV, "
                      r"High\): GPU stall due to ReadPixels$")
FREE = ["-i", "V0y=4.6", "-i", "Omega0y=0.5"]


def mmsgen(*args):
    return subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT)


def browse(page, tmp, t, size=(900, 600), extra=""):
    """Load ``page`` at time ``t`` in headless Chromium: the screenshot (RGB, floats in [0, 1]), the
    page's probe (its last render's) and every other console line."""
    if CHROMIUM is None:
        pytest.fail("Chromium is not installed: `make test` installs Debian's package (apt-get install chromium)")
    import matplotlib.image
    shot = tmp / f"shot-{t:g}.png"
    r = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp / 'profile'}", f"--window-size={size[0]},{size[1]}",
                        f"--screenshot={shot}", f"{page.resolve().as_uri()}#t={t!r}&probe=1{extra}"],
                       capture_output=True, text=True, timeout=180)
    lines = [m.group(1) for m in CONSOLE.finditer(r.stderr)]
    probes = [json.loads(x[len("mmsgen-view "):]) for x in lines if x.startswith("mmsgen-view ")]
    others = [x for x in lines if not x.startswith("mmsgen-view ") and not READBACK.match(x)]
    assert shot.is_file(), r.stderr[-2000:]
    return matplotlib.image.imread(shot)[:, :, :3], (probes[-1] if probes else None), others


def pixel(probe, point):
    """Where the ground-frame point lands on the page (CSS pixels: column, row)."""
    M = np.array(probe["clip_from_ground"]).reshape(4, 4).T        # three.js stores column-major
    c = M @ np.append(point, 1.0)
    x, y = c[0] / c[3], c[1] / c[3]
    left, top, w, h = probe["rect"]
    return left + (x + 1) / 2 * w, top + (1 - y) / 2 * h


def hue_share(img, at, colour, half=3) -> float:
    """The share of the pixels around ``at`` that have the hue of ``colour`` (saturated, not dark)."""
    want = colorsys.rgb_to_hsv(*(int(colour[k:k + 2], 16) / 255 for k in (1, 3, 5)))[0]
    col, row = int(round(at[0])), int(round(at[1]))
    assert half <= col < img.shape[1] - half and half <= row < img.shape[0] - half, f"{at} is off the page"
    hits = 0
    block = img[row - half:row + half + 1, col - half:col + half + 1].reshape(-1, 3)
    for rgb in block:
        h, s, v = colorsys.rgb_to_hsv(*rgb)
        hits += s > 0.4 and v > 0.2 and min(abs(h - want), 1 - abs(h - want)) < 20 / 360
    return hits / len(block)


@pytest.fixture(scope="module")
def free_run(tmp_path_factory):
    """The free bicycle of the paper's scenario, 6 s, and its view."""
    d = tmp_path_factory.mktemp("view")
    r = mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", 6, "--dt", 0.005, *FREE,
               "-o", d / "free.csv", "-q")
    assert r.returncode == 0, r.stderr
    r = mmsgen("view", d / "free.csv", "-o", d / "free.html")
    assert r.returncode == 0, r.stderr
    return d


def wheel_points(csv, t):
    """Each wheel contact's (hub, contact point) in ground coordinates at the CSV row of time t: the
    hub by the numeric reference's forward kinematics, the contact point as the emitted C wrote it."""
    from mmsgen.runtime.tables import read_csv
    cols = read_csv(csv)
    i = int(np.argmin(abs(cols["t"] - t)))
    assert abs(cols["t"][i] - t) < 1e-12
    model = api.load(MODELS / "bicycle_benchmark.yaml")
    ref = Reference(model)
    r = np.array([cols[c][i] for c in model.coordinates])
    R_e0 = quat_to_R([cols[c][i] for c in ("quat_w", "quat_x", "quat_y", "quat_z")])
    O0 = np.array([cols[c][i] for c in ("pos_x", "pos_y", "pos_z")])
    poses = ref.poses(r)
    fwd, up = np.array([float(c) for c in model.ground.forward]), np.array([float(c) for c in model.ground.up])
    left = np.cross(up, fwd)
    out = {}
    for c, rc in zip(model.contacts, ref.contacts):
        R, P = poses[c.body]
        hub = O0 + R_e0 @ (P + R @ rc["center"])
        out[c.name] = hub, cols[f"{c.name}_x"][i] * fwd + cols[f"{c.name}_y"][i] * left
    return out, cols, i


@pytest.mark.parametrize("t", [2.0, 5.0])
def test_the_wheels_are_drawn_where_the_run_puts_them(free_run, tmp_path, t):
    img, probe, others = browse(free_run / "free.html", tmp_path, t)
    assert others == [], others
    assert probe is not None and probe["t"] == t
    colours = {c["name"]: c["colour"] for c in V.run_scene(free_run / "free.csv")["contacts"]}
    points, cols, i = wheel_points(free_run / "free.csv", t)
    for name, (hub, contact) in points.items():
        assert abs(np.linalg.norm(hub - contact) - {"front": 0.35, "rear": 0.3}[name]) < 1e-6   # the rim's radius
        inside = pixel(probe, hub + 0.55 * (contact - hub))     # half-way down the disc: no stick passes
        assert hue_share(img, inside, colours[name]) > 0.6, (name, inside)
        other = next(v for k, v in colours.items() if k != name)
        assert hue_share(img, inside, other) == 0
        outside = pixel(probe, contact + 1.2 * (contact - hub))  # below the ground, beside the wheel: not it
        assert hue_share(img, outside, colours[name]) < 0.1, (name, outside)
    # the camera follows: O0 stays near the middle of the page
    O0 = np.array([cols[c][i] for c in ("pos_x", "pos_y", "pos_z")])
    col, row = pixel(probe, O0)
    assert 0.3 < col / probe["rect"][2] < 0.7 and 0.2 < row / probe["rect"][3] < 0.8


def test_the_contact_paths_are_traced_on_the_ground(free_run, tmp_path):
    """Behind the bicycle, the rear contact's earlier points are drawn (a dark line on the ground);
    ahead of the front wheel, where the bicycle has not been yet, nothing is drawn."""
    t = 3.0
    img, probe, _ = browse(free_run / "free.html", tmp_path, t)
    from mmsgen.runtime.tables import read_csv
    cols = read_csv(free_run / "free.csv")
    fwd, left = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])     # bicycle_benchmark: up x, forward y

    def dark_near(at):
        col, row = int(round(at[0])), int(round(at[1]))
        assert 2 <= col < img.shape[1] - 2 and 2 <= row < img.shape[0] - 2, f"{at} is off the page"
        block = img[row - 2:row + 3, col - 2:col + 3]
        return bool((block.max(axis=2) < 0.45).any())
    for back in (0.2, 0.4):
        k = int(np.argmin(abs(cols["t"] - (t - back))))
        assert dark_near(pixel(probe, cols["rear_x"][k] * fwd + cols["rear_y"][k] * left)), back
    k = int(np.argmin(abs(cols["t"] - (t + 0.45))))             # 2 m ahead: past the front wheel
    assert not dark_near(pixel(probe, cols["rear_x"][k] * fwd + cols["rear_y"][k] * left))


@pytest.mark.parametrize("stem", sorted(p.stem for p in MODELS.glob("*.yaml")))
def test_every_shipped_model_is_viewed_without_a_console_line(tmp_path, stem):
    r = mmsgen("simulate", MODELS / f"{stem}.yaml", "--duration", 0.5, "--dt", 0.01, "-o", tmp_path / "run.csv", "-q")
    assert r.returncode == 0, r.stderr
    r = mmsgen("view", tmp_path / "run.csv", "-o", tmp_path / "run.html", "-q")
    assert r.returncode == 0, r.stderr
    img, probe, others = browse(tmp_path / "run.html", tmp_path, 0.25, size=(640, 480))
    assert others == [] and probe is not None
    assert img.std() > 0.05                                     # something is drawn, not a blank page


def test_the_page_stands_alone_and_is_deterministic(free_run, tmp_path):
    text = (free_run / "free.html").read_text()
    assert not re.search(r"<(script|link|img|iframe)[^>]*\b(src|href)=", text, re.I)
    assert text.startswith(V.MARKER.decode())
    assert "Three.js Authors" in text and "MIT" in text        # three.js's licence travels with it
    r = mmsgen("view", free_run / "free.csv", "-o", tmp_path / "again.html", "-q")
    assert r.returncode == 0 and (tmp_path / "again.html").read_bytes() == (free_run / "free.html").read_bytes()
    data = json.loads(re.search(r'<script id="mmsgen-data" type="application/json">(.*?)</script>', text).group(1))
    assert len(data["frames"]["t"]) == 1201 and data["frames"]["t"][-1] == 6.0


def test_run_view_writes_the_page_beside_the_csv(tmp_path):
    r = mmsgen("run", ROOT / "scenarios" / "turn.yaml", "-o", tmp_path, "--no-plots", "--view", "-q")
    assert r.returncode == 0, r.stderr
    img, probe, others = browse(tmp_path / "turn.html", tmp_path, 1.0, size=(640, 480))
    assert others == [] and probe is not None


def test_a_long_run_is_thinned_and_a_csv_without_its_description_needs_the_model(free_run, tmp_path):
    from mmsgen.runtime.tables import read_csv
    cols = read_csv(free_run / "free.csv")
    long = {k: np.concatenate([v, v[1:]]) for k, v in cols.items()}
    long["t"] = np.concatenate([cols["t"], cols["t"][1:] + cols["t"][-1]])
    api.write_csv(tmp_path / "long.csv", long)                 # no sidecar description
    r = mmsgen("view", tmp_path / "long.csv", "-o", tmp_path / "long.html")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--model" in r.stderr
    r = mmsgen("view", tmp_path / "long.csv", "-o", tmp_path / "long.html", "--model",
               MODELS / "bicycle_benchmark.yaml", "-q")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "long.html").read_text()
    data = json.loads(re.search(r'<script id="mmsgen-data" type="application/json">(.*?)</script>', text).group(1))
    assert len(data["frames"]["t"]) <= V.MAX_FRAMES + 1 and data["frames"]["t"][-1] == 12.0


@pytest.mark.parametrize("case, args, message", [
    ("not a csv", ["{csv_bad}"], "not a table"),
    ("another model", ["{csv}", "--model", MODELS / "rolling_disc.yaml"], "no column"),
    ("-p without a model", ["{csv}", "-p", "mR=3"], "--model"),
    ("a foreign file", ["{csv}", "--force-target"], "not a view written by mmsgen"),
    ("a bad -p", ["{csv}", "--model", MODELS / "bicycle_benchmark.yaml", "-p", "mR=-1"], "mR"),
])
def test_bad_input_gets_one_located_line_and_exit_2(free_run, tmp_path, case, args, message):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,zero\n")
    out = tmp_path / "page.html"
    if "--force-target" in args:
        out.write_text("my notes\n")
        args = [a for a in args if a != "--force-target"]
    args = [str(a).format(csv=free_run / "free.csv", csv_bad=bad) for a in args]
    r = mmsgen("view", *args, "-o", out)
    assert r.returncode == 2, (case, r.stderr)
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr and message in r.stderr, r.stderr
    if case == "a foreign file":
        assert out.read_text() == "my notes\n"


@pytest.mark.parametrize("damage, message", [
    (lambda sc: sc.pop("bodies"), "non-empty 'bodies'"),
    (lambda sc: sc["bodies"][1]["joint"].update(type="helical"), "its joint needs"),
    (lambda sc: sc["contacts"][0].update(radius="big"), "needs 'radius'"),
    (lambda sc: sc["contacts"][0].update(colour="red;background:url(x)"), "a colour"),
    (lambda sc: sc["bodies"][2].update(parent=7), "a parent comes before"),
])
def test_a_damaged_run_description_is_named_not_drawn(free_run, tmp_path, damage, message):
    shutil.copy(free_run / "free.csv", tmp_path / "run.csv")
    desc = json.loads((free_run / "free.json").read_text())
    damage(desc["scene"])
    (tmp_path / "run.json").write_text(json.dumps(desc))
    r = mmsgen("view", tmp_path / "run.csv", "-o", tmp_path / "run.html")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "run.json" in r.stderr and message in r.stderr, r.stderr
    assert not (tmp_path / "run.html").exists()


def test_a_fall_is_flagged_on_the_page_where_the_csv_flags_it(tmp_path):
    """A slow bicycle falls; once its rear contact stops pushing (the CSV's valid = 0), the page
    shows its red banner over the view, and not before."""
    r = mmsgen("simulate", MODELS / "bicycle_benchmark.yaml", "--duration", 0.8, "--dt", 0.01, "-i", "V0y=1",
               "-i", "Omega0y=0.5", "-o", tmp_path / "fall.csv", "-q")
    assert r.returncode == 0 and "stops being physics" in r.stderr, r.stderr
    assert mmsgen("view", tmp_path / "fall.csv", "-o", tmp_path / "fall.html", "-q").returncode == 0
    from mmsgen.runtime.tables import read_csv
    cols = read_csv(tmp_path / "fall.csv")
    bad = cols["t"][cols["valid"] == 0]
    assert 0 < len(bad) < len(cols["t"])

    def banner(img):          # the banner's red (#b3261e) in the page's top right corner
        corner = img[5:40, -300:-10].reshape(-1, 3)
        return int(np.sum((corner[:, 0] > 0.6) & (corner[:, 1] < 0.25) & (corner[:, 2] < 0.25)))
    before, _, others = browse(tmp_path / "fall.html", tmp_path, float(cols["t"][5]))
    after, _, more = browse(tmp_path / "fall.html", tmp_path, float(bad[-1]))
    assert others == [] and more == []
    assert banner(before) == 0 and banner(after) > 500


def test_the_readouts_beside_the_clock_are_the_csvs(free_run, tmp_path):
    """roll, pitch, the forward speed and the model's named outputs (steer) as the page shows them at
    t = 2.5 s (the DOM after its script ran), against the CSV's columns."""
    r = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", "--window-size=900,600",
                        "--dump-dom", f"{(free_run / 'free.html').resolve().as_uri()}#t=2.5"],
                       capture_output=True, text=True, timeout=180)
    hud = re.search(r'<div id="hud">([^<]*)</div>', r.stdout)
    assert hud, r.stdout[-500:]
    shown = {m[1]: float(m[2]) for m in re.finditer(r"(\w+) (-?[0-9.]+)", hud[1])}
    from mmsgen.runtime.tables import read_csv
    cols = read_csv(free_run / "free.csv")
    i = int(np.argmin(abs(cols["t"] - 2.5)))
    assert set(shown) == {"roll", "pitch", "V0y", "steer"}
    for name, value in shown.items():
        assert value == pytest.approx(cols[name][i], abs=5.1e-4), name
