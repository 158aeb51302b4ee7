"""toehold-bag view. Replay, in a real browser: Debian's headless Chromium opens the
view.html of a short stair-climb recording (toehold-sim) at given times
(the URL fragment #t=..&paused=1) and the state the page reports, read back
from its scene, must be the recording's at that time: the tick, the pelvis
pose, the CoM, the walking state and step count (from `toehold-bag export`
CSVs, computed here), and both soles where the page's robot puts them (its
bodies from forward kinematics of the recorded joint angles) must be where
the plant's ground truth has them. A screenshot must show the robot (enough
pixels of its left and right colours) and the stairs.

The page is built without --scenario: the stairs are the recording's own
scenario (toehold-sim writes it, with its --set overrides, into the file's
toehold.scenario metadata record; the recording here narrows the stairs to
1.4 m so the page's stairs can only have come from it), and the MCAP
ecosystem's indexed reader (@mcap/core, deploy/tools/mcap-decode.mjs) finds
that record through the summary's Metadata Index; --scenario still wins.

Live (`view --live`): while the stack climbs the paper's stairs over DDS
(deploy/launch, lockstep, on this test's domain, recording), a WebSocket
client speaking the Foxglove protocol to the live server receives
robot_state samples whose decoded tick and joint angles are the ones the
stack's recorder stored, and toehold/view frames whose pelvis is the ground
truth's at their tick; the served page, open in Chromium, ends on the last
frame sent.

  test_view.py replay | live
"""
import csv
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.request

import testkit

BAG = os.path.join(testkit.BIN, "toehold-bag")
SCENARIO = "stairs_paper"
DURATION = 3.6    # s simulated: stands, gets the start command at 1.72 s, first steps
RATE = 60         # the page's display frames per second (toehold-bag view --rate)
TIMES = (2.5, 3.137)   # a display frame's time, and one between frames
WIDTH_OVERRIDE = "world.stairs.width=1.4"   # recorded with the scenario (the file says 1.5)
POSITION_TOL = 1e-4    # m: the page's data is rounded to 1e-5
QUATERNION_TOL = 1e-4
FOOT_TOL = 1e-3        # m: the page's forward kinematics of the recorded angles against the plant's sole frames
BACKGROUND = (0xE9, 0xED, 0xF2)   # the page's scene background


def chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


class Recording(unittest.TestCase):
    """A short stair-climb recording and its CSVs, once per test class."""
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="toehold-view-")
        cls.recording = os.path.join(cls.dir, "recording.mcap")
        sim = subprocess.run([os.path.join(testkit.BIN, "toehold-sim"), "--scenario", SCENARIO, "--duration", str(DURATION),
                              "--set", WIDTH_OVERRIDE, "-o", cls.recording, "--log-level", "error"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
        if sim.returncode != 0:
            raise RuntimeError(f"toehold-sim failed: {sim.stdout[-3000:]}")
        cls.csv = {}
        for topic in ("ground_truth", "planner_reference", "robot_state"):
            out = os.path.join(cls.dir, topic + ".csv")
            subprocess.run([BAG, "export", cls.recording, "--topic", "toehold/" + topic, "-o", out], check=True,
                           stderr=subprocess.DEVNULL, timeout=120)
            cls.csv[topic] = {int(r["header.tick"]): r for r in read_csv(out)}


class ReplayTest(Recording):
    def browser(self, url, *args):
        exe = chromium()
        if not exe:
            self.fail("no chromium: deploy/deps installs Debian's chromium package")
        profile = tempfile.mkdtemp(prefix="chromium-", dir=self.dir)
        cmd = [exe, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
               "--no-first-run", "--disable-extensions", "--disable-dev-shm-usage", "--user-data-dir=" + profile, "--window-size=1000,700", *args, url]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        return p.stdout

    def make_view(self):
        """The page, built without --scenario: the stairs come from the recording."""
        html = os.path.join(self.dir, "view.html")
        if not os.path.exists(html):
            v = subprocess.run([BAG, "view", self.recording, "--rate", str(RATE)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
            self.assertEqual(v.returncode, 0, v.stderr)
            self.assertEqual(v.stdout.strip(), html, "prints the page's path; the default is view.html next to the recording")
            with open(os.path.join(self.dir, "view.log"), "w") as f:
                f.write(v.stderr)
        return html

    @staticmethod
    def page_data(html):
        """The data the page draws (its <script id=toehold-data> JSON)."""
        with open(html) as f:
            m = re.search(r'<script id="toehold-data" type="application/json">(.*?)</script>', f.read(), re.S)
        return json.loads(m.group(1).replace("<\\/", "</"))

    def page_state(self, html, t):
        dom = self.browser(f"file://{html}#t={t}&paused=1", "--dump-dom")
        m = re.search(r'<pre id="toehold-state"[^>]*>(.*?)</pre>', dom, re.S)
        self.assertIsNotNone(m, "the page has no <pre id=toehold-state>")
        self.assertTrue(m.group(1).strip(), "the page wrote no state")
        return json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&"))

    def test_self_contained(self):
        with open(self.make_view()) as f:
            html = f.read()
        self.assertNotRegex(html, r"<script[^>]*\ssrc=", "a script loaded from elsewhere")
        self.assertNotRegex(html, r"<link[^>]*\shref=", "a stylesheet loaded from elsewhere")
        self.assertIn("THREE.WebGLRenderer", html, "three.js is not in the page")

    def test_state_at_times_is_the_recordings(self):
        html = self.make_view()
        truth, ref = self.csv["ground_truth"], self.csv["planner_reference"]
        ticks = sorted(truth)
        t0 = int(truth[ticks[0]]["header.stamp_ns"])
        for t in TIMES:
            with self.subTest(t=t):
                s = self.page_state(html, t)
                print(f"t = {t}: page {json.dumps(s)}", flush=True)
                self.assertTrue(s["webgl"], "the page could not get WebGL")
                self.assertFalse(s["playing"], "#paused=1 must pause")
                self.assertAlmostEqual(s["t"], t, delta=1e-9)
                # The page shows the last display frame at or before t: the recorded tick at or before t, at most one
                # display period (1/RATE) earlier.
                expected = max(k for k in ticks if int(truth[k]["header.stamp_ns"]) - t0 <= round(t * 1e9))
                tick = s["tick"]
                self.assertIn(tick, truth, "the page shows a tick the recording does not have")
                lag = (int(truth[expected]["header.stamp_ns"]) - int(truth[tick]["header.stamp_ns"])) * 1e-9
                self.assertGreaterEqual(lag, 0, f"page tick {tick} is after t = {t} (tick {expected})")
                self.assertLess(lag, 1.0 / RATE + 1e-9, f"page tick {tick} is more than a display frame before tick {expected}")
                if abs(t * RATE - round(t * RATE)) < 1e-9:
                    self.assertEqual(tick, expected, "at a display frame's time the page shows that frame's tick")
                row = truth[tick]
                for axis in "xyz":
                    self.assertAlmostEqual(s["pelvis"][axis], float(row[f"pelvis.position.{axis}"]), delta=POSITION_TOL,
                                           msg=f"pelvis {axis}")
                    self.assertAlmostEqual(s["com"][axis], float(row[f"com.{axis}"]), delta=POSITION_TOL, msg=f"CoM {axis}")
                    for foot in (0, 1):
                        self.assertAlmostEqual(s["feet"][foot][axis], float(row[f"feet[{foot}].position.{axis}"]),
                                               delta=FOOT_TOL, msg=f"sole {foot} {axis}")
                for c in "wxyz":
                    self.assertAlmostEqual(s["pelvis"]["q" + c], float(row[f"pelvis.orientation.{c}"]), delta=QUATERNION_TOL,
                                           msg=f"pelvis orientation {c}")
                r = ref[tick]
                self.assertEqual(s["walking"], r["state"].removeprefix("WALKING_"))
                self.assertEqual(s["steps_completed"], int(r["steps_completed"]))
                self.assertEqual(s["steps_planned"], int(r["steps_planned"]))
                self.assertGreater(s["contact_arrows"], 0, "no contact force arrow while standing on the stairs' foot")
                print(f"t = {t}: tick page {tick} expected {expected}; pelvis page "
                      f"({s['pelvis']['x']:.5f}, {s['pelvis']['y']:.5f}, {s['pelvis']['z']:.5f}) recording "
                      f"({float(row['pelvis.position.x']):.5f}, {float(row['pelvis.position.y']):.5f}, "
                      f"{float(row['pelvis.position.z']):.5f}); CoM page ({s['com']['x']:.5f}, {s['com']['y']:.5f}, "
                      f"{s['com']['z']:.5f}) recording ({float(row['com.x']):.5f}, {float(row['com.y']):.5f}, "
                      f"{float(row['com.z']):.5f}); worst sole error "
                      f"{max(abs(s['feet'][f][a] - float(row[f'feet[{f}].position.{a}'])) for f in (0, 1) for a in 'xyz') * 1e3:.3f} mm; "
                      f"{s['walking']}, steps {s['steps_completed']}/{s['steps_planned']}", flush=True)

    def test_screenshot_shows_the_robot_and_the_stairs(self):
        import numpy as np
        try:
            from PIL import Image
            load = lambda p: np.asarray(Image.open(p).convert("RGB")).astype(int)
        except ImportError:
            import matplotlib.image
            load = lambda p: (matplotlib.image.imread(p)[..., :3] * 255).round().astype(int)
        html = self.make_view()
        png = os.path.join(self.dir, "shot.png")
        self.browser(f"file://{html}#t=2.5&paused=1", "--screenshot=" + png)
        img = load(png)
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        total = img.shape[0] * img.shape[1]
        background = (np.abs(img - np.array(BACKGROUND)).max(axis=2) <= 12).sum()
        blue = ((b - r > 50) & (b > 90)).sum()            # the robot's left side
        orange = ((r - b > 70) & (r > 120) & (g < r)).sum()  # its right side
        stairs = ((r - b > 15) & (r - b < 60) & (r > 120)).sum()  # beige steps, lit or in shade
        print(f"screenshot {img.shape[1]}x{img.shape[0]}: background {background / total:.1%}, robot left {blue} px, "
              f"right {orange} px, stairs {stairs} px", flush=True)
        self.assertLess(background, 0.9 * total, "the screenshot is mostly background")
        self.assertGreater(blue, 1500, "the robot's left side is not drawn")
        self.assertGreater(orange, 1500, "the robot's right side is not drawn")
        self.assertGreater(stairs, 0.05 * total, "the stairs are not drawn")

    def test_stairs_come_from_the_recordings_scenario(self):
        html = self.make_view()
        with open(os.path.join(self.dir, "view.log")) as f:
            log = f.read()
        self.assertIn(f"view: scenario '{SCENARIO}' from the recording's toehold.scenario record", log)
        self.assertIn(f"recorded overrides: {WIDTH_OVERRIDE}", log)
        world = self.page_data(html)["world"]
        print(f"page world: scenario {world['scenario']} from {world['scenario_source']}, {len(world['stairs'])} stairs "
              f"{[s['size'] for s in world['stairs'][:2]]}...", flush=True)
        self.assertEqual((world["scenario"], world["scenario_source"]), (SCENARIO, "recording"))
        self.assertEqual(len(world["stairs"]), 10, "stairs_paper has 10 stairs")
        for k, step in enumerate(world["stairs"], start=1):
            self.assertAlmostEqual(step["size"][1], 1.4, msg=f"stair {k}: not the recorded width (the override)")
            self.assertAlmostEqual(step["size"][2], 0.35 * k, msg=f"stair {k}: its height is k rises")
        s = self.page_state(html, TIMES[0])
        self.assertEqual(s["scenario"], SCENARIO, "the page reports the recording's scenario")
        # --scenario wins over the recording's: the file as filed (1.5 m wide).
        other = os.path.join(self.dir, "filed.html")
        v = subprocess.run([BAG, "view", self.recording, "--scenario", SCENARIO, "--rate", str(RATE), "-o", other],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
        self.assertEqual(v.returncode, 0, v.stderr)
        self.assertIn(f"view: scenario '{SCENARIO}' from --scenario", v.stderr)
        world = self.page_data(other)["world"]
        self.assertEqual(world["scenario_source"], "--scenario")
        self.assertEqual({step["size"][1] for step in world["stairs"]}, {1.5})

    def test_the_mcap_ecosystems_reader_sees_the_scenario_record(self):
        if not shutil.which("node"):
            self.skipTest("no node: deploy/deps installs Node.js")
        out = os.path.join(self.dir, "metadata.json")
        p = subprocess.run(["node", os.path.join(testkit.ROOT, "deploy", "tools", "mcap-decode.mjs"), self.recording,
                            "--metadata", out], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        with open(out) as f:
            records = json.load(f)
        self.assertEqual([r["name"] for r in records], ["toehold.scenario"])
        m = records[0]["metadata"]
        with open(os.path.join(testkit.ROOT, "deploy", "scenarios", SCENARIO + ".yaml")) as f:
            self.assertEqual(m["yaml"], f.read(), "the scenario file's full text")
        self.assertEqual((m["name"], m["overrides"]), (SCENARIO, WIDTH_OVERRIDE + "\n"))
        self.assertRegex(m["urdf_sha256"], r"^[0-9a-f]{64}$")
        info = subprocess.run([BAG, "info", self.recording], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              timeout=60)
        self.assertIn("Metadata:          toehold.scenario\n", info.stdout)
        self.assertIn(f"Scenario:          {SCENARIO} (from ", info.stdout)
        self.assertIn("1 override)", info.stdout)
        # A slice keeps the record.
        part = os.path.join(self.dir, "part.mcap")
        subprocess.run([BAG, "slice", self.recording, part, "--from", "0", "--to", "1"], check=True,
                       stdout=subprocess.DEVNULL, timeout=60)
        info = subprocess.run([BAG, "info", part], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
        self.assertIn(f"Scenario:          {SCENARIO} (from ", info.stdout)

    def test_bad_input_gives_a_clear_error(self):
        missing = subprocess.run([BAG, "view", os.path.join(self.dir, "no-such.mcap")], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertNotEqual(missing.returncode, 0)
        self.assertIn("no-such.mcap", missing.stderr)
        # A recording with the channels but no samples: a slice of a window after its end.
        empty = os.path.join(self.dir, "empty.mcap")
        subprocess.run([BAG, "slice", self.recording, empty, "--from", "1000", "--to", "1001"], check=True,
                       stdout=subprocess.DEVNULL, timeout=60)
        v = subprocess.run([BAG, "view", empty], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertNotEqual(v.returncode, 0)
        self.assertIn("expected toehold/ground_truth", v.stderr)
        self.assertIn("found:", v.stderr)
        bad = subprocess.run([BAG, "view", self.recording, "--scenario", "no_such_scenario", "-o",
                              os.path.join(self.dir, "x.html")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, timeout=60)
        self.assertNotEqual(bad.returncode, 0)
        self.assertIn("no_such_scenario", bad.stderr)


class Browser:
    """Headless Chromium with the DevTools protocol: evaluates JavaScript in an open page (for the live page,
    whose state changes after it has loaded)."""
    def __init__(self, url, workdir):
        import websocket
        exe = chromium()
        if not exe:
            raise unittest.SkipTest("no chromium")
        self.profile = tempfile.mkdtemp(prefix="chromium-", dir=workdir)
        self.proc = subprocess.Popen([exe, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                                      "--no-first-run", "--disable-extensions", "--disable-dev-shm-usage",
                                      "--user-data-dir=" + self.profile, "--remote-debugging-port=0", url],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file = os.path.join(self.profile, "DevToolsActivePort")
        deadline = time.time() + 30
        while not (os.path.exists(port_file) and open(port_file).read().strip()):
            if time.time() > deadline or self.proc.poll() is not None:
                raise RuntimeError("chromium did not open its DevTools port")
            time.sleep(0.1)
        port = open(port_file).read().split()[0]
        while True:
            pages = [t for t in json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10))
                     if t.get("type") == "page"]
            if pages or time.time() > deadline:
                break
            time.sleep(0.1)
        self.ws = websocket.create_connection(pages[0]["webSocketDebuggerUrl"], timeout=30, suppress_origin=True)
        self.id = 0

    def evaluate(self, expression):
        self.id += 1
        self.ws.send(json.dumps({"id": self.id, "method": "Runtime.evaluate",
                                 "params": {"expression": expression, "returnByValue": True}}))
        while True:
            m = json.loads(self.ws.recv())
            if m.get("id") == self.id:
                return m["result"]["result"].get("value")

    def close(self):
        self.ws.close()
        self.proc.terminate()
        self.proc.wait(timeout=20)


class LiveTest(unittest.TestCase):
    def export(self, recording):
        """The stack's recording as {topic: {tick: row}} (after the run)."""
        tables = {}
        for topic in ("ground_truth", "robot_state", "estimator_state"):
            out = os.path.join(self.dir, topic + ".csv")
            subprocess.run([BAG, "export", recording, "--topic", "toehold/" + topic, "-o", out], check=True,
                           stderr=subprocess.DEVNULL, timeout=120)
            tables[topic] = {int(r["header.tick"]): r for r in read_csv(out)}
        return tables

    def launch_output(self):
        with open(os.path.join(self.dir, "launch.out")) as f:
            return f.read()[-3000:]

    def start_stack(self, recording):
        """deploy/launch of the DDS stack on this test's domain, recording; returns once the plant ticks."""
        launch = subprocess.Popen([os.path.join(testkit.ROOT, "deploy", "launch"),
                                   os.path.join(testkit.ROOT, "deploy", "stacks", "sim.yaml"), "--bin-dir", testkit.BIN,
                                   "--log", os.path.join(self.dir, "launch.log"), "--set", f"scenario={SCENARIO}",
                                   "--set", "mode=", "--set", f"recording={recording}"],
                                  stdout=open(os.path.join(self.dir, "launch.out"), "w"), stderr=subprocess.STDOUT)
        # The plant's first tick waits for the estimator's and recorder's readers; a viewer started
        # before that could be counted as one of them, so it starts once the recording grows.
        deadline = time.time() + 60
        while not (os.path.exists(recording) and os.path.getsize(recording) > 200_000):
            if launch.poll() is not None or time.time() > deadline:
                self.fail(f"the stack did not start recording: {self.launch_output()}")
            time.sleep(0.1)
        return launch

    def test_streams_the_running_stack(self):
        import websocket  # python3-websocket (deploy/deps)
        domain = os.environ.get("TOEHOLD_DOMAIN", "0")
        self.dir = tempfile.mkdtemp(prefix="toehold-view-live-")
        recording = os.path.join(self.dir, "recording.mcap")
        launch = self.start_stack(recording)
        self.addCleanup(lambda: launch.poll() is not None or (launch.send_signal(signal.SIGINT), launch.wait(timeout=60)))
        server = subprocess.Popen([BAG, "view", "--live", "--port", "0", "--domain", domain, "--scenario", SCENARIO],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            url = server.stdout.readline().strip()
            self.assertTrue(url.startswith("http://127.0.0.1:"), f"no URL from view --live: {url!r} {server.stderr.read() if server.poll() is not None else ''}")
            with urllib.request.urlopen(url, timeout=10) as r:
                page = r.read().decode()
            self.assertIn('"live":true', page, "the served page is not the viewer in live mode")
            ws = websocket.create_connection("ws" + url[4:], subprotocols=["foxglove.websocket.v1"], timeout=10)
            info = json.loads(ws.recv())
            self.assertEqual(info["op"], "serverInfo")
            advertise = json.loads(ws.recv())
            self.assertEqual(advertise["op"], "advertise")
            channel = {c["topic"]: c for c in advertise["channels"]}
            rs = channel["toehold/robot_state"]
            self.assertEqual((rs["encoding"], rs["schemaEncoding"], rs["schemaName"]), ("cdr", "omgidl", "toehold::msg::RobotState"))
            self.assertIn("struct RobotState", rs["schema"])
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": rs["id"]},
                                                                     {"id": 8, "channelId": channel["toehold/view"]["id"]}]}))
            browser = Browser(url, self.dir)  # the live page, in Chromium, subscribing as the test does
            try:
                deadline = time.time() + 30
                while browser.evaluate("typeof window.toehold") != "object" and time.time() < deadline:
                    time.sleep(0.2)
                self.assertIsNone(browser.evaluate("window.toehold.state().tick"), "a frame before the stack runs")
            except BaseException:
                browser.close()
                raise
            states, frames = [], []
            deadline = time.time() + 60
            ws.settimeout(1.0)
            while time.time() < deadline:
                try:
                    m = ws.recv()
                except websocket.WebSocketTimeoutException:
                    if launch.poll() is not None:
                        break
                    continue
                if isinstance(m, str):
                    continue
                op, sub, _ = struct.unpack_from("<BIQ", m, 0)
                self.assertEqual(op, 1)
                payload = m[13:]
                if sub == 7:
                    # CDR: 4-byte encapsulation (little-endian plain CDR), then the header (tick, stamp_ns, seq),
                    # joint_name_hash, q[26] (XCDR1: 8-byte members aligned from the body's start).
                    self.assertEqual(payload[:2], b"\x00\x01")
                    tick, = struct.unpack_from("<Q", payload, 4)
                    q = struct.unpack_from("<26d", payload, 4 + 32)
                    states.append((tick, q))
                elif sub == 8:
                    frames.append(json.loads(payload))
            self.assertEqual(launch.wait(timeout=120), 0, self.launch_output())
            ws.close()
            try:  # the page draws the newest frame at its next animation frame: the last one sent, soon
                deadline = time.time() + 10
                while True:
                    page = json.loads(browser.evaluate("JSON.stringify(window.toehold.state())"))
                    if page["tick"] == frames[-1]["tick"] or time.time() > deadline:
                        break
                    time.sleep(0.2)
            finally:
                browser.close()
            print(f"live page: {json.dumps(page)}", flush=True)
            self.csv = self.export(recording)
            self.assertTrue(page["live"] and page["webgl"])
            self.assertEqual(page["tick"], frames[-1]["tick"], "the live page does not show the last frame sent")
            row = self.csv["ground_truth"][page["tick"]]
            for axis in "xyz":
                self.assertAlmostEqual(page["pelvis"][axis], float(row[f"pelvis.position.{axis}"]), delta=POSITION_TOL,
                                       msg=f"live page pelvis {axis} at tick {page['tick']}")
                self.assertAlmostEqual(page["com"][axis], float(row[f"com.{axis}"]), delta=POSITION_TOL,
                                       msg=f"live page CoM {axis} at tick {page['tick']}")
            print(f"live: {len(states)} robot_state samples, {len(frames)} toehold/view frames received", flush=True)
            self.assertGreaterEqual(len(states), 20, "too few robot_state samples came over the WebSocket")
            self.assertGreaterEqual(len(frames), 5, "too few toehold/view frames came over the WebSocket")
            recorded = self.csv["robot_state"]
            for tick, q in states:
                self.assertIn(tick, recorded, f"robot_state tick {tick} is not the recording's")
                for j in range(26):
                    self.assertAlmostEqual(q[j], float(recorded[tick][f"q[{j}]"]), delta=1e-12, msg=f"tick {tick} q[{j}]")
            # A frame hangs the bodies on the ground truth of its tick, or, until the server's first
            # ground_truth sample, on the estimator's pelvis of its tick; then never again.
            bases = [f["base"] for f in frames]
            first_truth = bases.index("ground_truth")
            self.assertEqual(bases[first_truth:], ["ground_truth"] * (len(bases) - first_truth), "a frame off the ground truth once it came")
            for f in frames:
                row = self.csv[f["base"]][f["tick"]]
                for k, axis in enumerate("xyz"):
                    self.assertAlmostEqual(f["bodies"][k], float(row[f"pelvis.position.{axis}"]), delta=POSITION_TOL,
                                           msg=f"live frame tick {f['tick']} pelvis {axis} (on {f['base']})")
            print(f"live: robot_state ticks {states[0][0]}..{states[-1][0]} equal the recording's (26 joint angles each); "
                  f"view frames ticks {frames[0]['tick']}..{frames[-1]['tick']} ({first_truth} first ones on the estimate), "
                  f"pelvis within {POSITION_TOL} m", flush=True)
        finally:
            server.send_signal(signal.SIGTERM)
            try:
                self.assertEqual(server.wait(timeout=10), 0, "view --live did not stop cleanly on SIGTERM")
            except subprocess.TimeoutExpired:
                server.kill()
                raise


if __name__ == "__main__":
    cases = {"replay": ReplayTest, "live": LiveTest}
    if len(sys.argv) != 2 or sys.argv[1] not in cases:
        print(f"usage: {sys.argv[0]} {' | '.join(cases)}", file=sys.stderr)
        sys.exit(2)
    suite = unittest.TestLoader().loadTestsFromTestCase(cases[sys.argv[1]])
    sys.exit(0 if unittest.TextTestRunner(verbosity=2).run(suite).wasSuccessful() else 1)
