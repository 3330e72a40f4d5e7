#!/usr/bin/python3
"""Opens an mc-report page in headless Chromium and checks what a user sees.

Drives Chromium through its DevTools pipe (--remote-debugging-pipe, fds 3/4;
stdlib only, no npm at test time): opens the page from file://, waits for the
ready flag the page sets, collects console errors and exceptions, takes
screenshots and checks that

  - every plot the page has drew data (lines, bars, timeline runs),
  - the 3D view drew the markers: the screenshot has the marker's colour
    where each measured marker of the frame projects,
  - moving the frame slider (an input event, as a user's drag) changes the
    view and the markers move with it,
  - choosing a marker shows its name.

With --measure it also plays the trial for a few seconds and reports the
frames shown against the capture rate, and the time one frame step takes.

Prints one JSON object (figures and failures); exit status 0 when every
check passed, 1 when one failed, 2 when Chromium could not be driven.

  report_browser.py --chromium /usr/bin/chromium --page report.html [--shots DIR] [--measure]
"""
import argparse
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

VIEWPORT = (1280, 900)


class Browser:
    def __init__(self, chromium):
        self.user_dir = tempfile.mkdtemp(prefix="mc-report-chromium-")
        to_chrome_r, self.to_chrome = os.pipe()
        self.from_chrome, from_chrome_w = os.pipe()

        def child_fds():
            os.dup2(to_chrome_r, 3)
            os.dup2(from_chrome_w, 4)

        args = [chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--user-data-dir=" + self.user_dir, "--remote-debugging-pipe",
                "--no-first-run", "--no-default-browser-check", "--hide-scrollbars", "--mute-audio",
                "--disable-dev-shm-usage",
                "--force-device-scale-factor=1", "--window-size=%d,%d" % VIEWPORT, "about:blank"]
        # pass_fds keeps 3 and 4 open in the child: subprocess closes the
        # others after preexec_fn has moved the pipe ends there.
        self.process = subprocess.Popen(args, pass_fds=(3, 4), preexec_fn=child_fds,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self.buffer = b""
        self.next_id = 0
        self.events = []
        self.session = None

    def _read_message(self, deadline):
        while b"\0" not in self.buffer:
            if time.monotonic() > deadline:
                raise TimeoutError("no answer from chromium")
            chunk = os.read(self.from_chrome, 1 << 20)
            if not chunk:
                err = self.process.stderr.read().decode(errors="replace")[-2000:]
                raise RuntimeError("chromium closed its DevTools pipe: " + err)
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method, params=None, session=True, timeout=60):
        t0 = time.monotonic()
        try:
            return self._send(method, params, session, timeout)
        finally:
            if os.environ.get("MC_DEBUG_CDP"):
                sys.stderr.write("%7.3f s %s %s\n" % (time.monotonic() - t0, method, str(params)[:60]))

    def _send(self, method, params, session, timeout):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            message["sessionId"] = self.session
        os.write(self.to_chrome, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError("%s: %s" % (method, reply["error"]))
                return reply.get("result", {})
            self.events.append(reply)

    def evaluate(self, expression, timeout=60):
        result = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                                "awaitPromise": True}, timeout=timeout)
        if "exceptionDetails" in result:
            raise RuntimeError("page script failed: %s: %s" % (expression[:80], result["exceptionDetails"]))
        return result["result"].get("value")

    def screenshot(self):
        data = self.send("Page.captureScreenshot", {"format": "png"})["data"]
        import base64
        return base64.b64decode(data)

    def close(self):
        try:
            self.send("Browser.close", session=False, timeout=10)
        except Exception:
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        shutil.rmtree(self.user_dir, ignore_errors=True)


def decode_png(data):
    """RGB(A) PNG (8 bits, no interlace) -> (width, height, channels, bytearray)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat = 8, b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and color in (2, 6) and interlace == 0, "unsupported PNG"
            channels = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    out = bytearray(height * stride)
    previous = bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if kind == 1:
            for i in range(channels, stride):
                line[i] = (line[i] + line[i - channels]) & 255
        elif kind == 2:
            for i in range(stride):
                line[i] = (line[i] + previous[i]) & 255
        elif kind == 3:
            for i in range(stride):
                left = line[i - channels] if i >= channels else 0
                line[i] = (line[i] + ((left + previous[i]) >> 1)) & 255
        elif kind == 4:
            for i in range(stride):
                a = line[i - channels] if i >= channels else 0
                b = previous[i]
                c = previous[i - channels] if i >= channels else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                predictor = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + predictor) & 255
        out[y * stride:(y + 1) * stride] = line
        previous = line
    return width, height, channels, out


def hex_rgb(color):
    return tuple(int(color[i:i + 2], 16) for i in (1, 3, 5))


def marker_hits(image, markers, tolerance=48, radius=2):
    """How many markers have their colour in the (2r+1)^2 pixels around where they project."""
    width, height, channels, pixels = image
    hits = 0
    for m in markers:
        want = hex_rgb(m["color"])
        cx, cy = int(round(m["x"])), int(round(m["y"]))
        found = False
        for y in range(cy - radius, cy + radius + 1):
            for x in range(cx - radius, cx + radius + 1):
                if 0 <= x < width and 0 <= y < height:
                    i = (y * width + x) * channels
                    if all(abs(pixels[i + k] - want[k]) <= tolerance for k in range(3)):
                        found = True
        hits += found
    return hits


def changed_pixels(a, b, rect):
    width, _, channels, pa = a
    _, _, _, pb = b
    x0, y0, x1, y1 = rect
    count = 0
    for y in range(max(0, y0), y1):
        for x in range(max(0, x0), x1):
            i = (y * width + x) * channels
            if abs(pa[i] - pb[i]) + abs(pa[i + 1] - pb[i + 1]) + abs(pa[i + 2] - pb[i + 2]) > 30:
                count += 1
    return count


# The measured markers of the current frame in viewport pixels, the nearest
# first (a marker behind another one cannot show its colour).
PROJECT = """(() => {
  const v = window.mcReport.viewer, r = v.renderer.domElement.getBoundingClientRect();
  const all = v.projectMarkers().filter((p) => p.state === 1);
  const visible = all.filter((p) => all.every((q) => q === p || q.distance > p.distance ||
      Math.hypot(q.x - p.x, q.y - p.y) > 14));
  return {rect: [r.left, r.top, r.right, r.bottom], count: all.length,
          markers: visible.map((p) => ({name: p.name, color: p.color, x: p.x + r.left, y: p.y + r.top}))};
})()"""

TWO_FRAMES = "new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(() => done(true))))"


def run(args):
    result = {"page": args.page, "failures": []}
    fail = result["failures"].append
    browser = Browser(args.chromium)
    try:
        # The browser's own tab: a tab made with Target.createTarget stays in
        # the background, where animation frames are throttled.
        targets = browser.send("Target.getTargets", session=False)["targetInfos"]
        target = next(t["targetId"] for t in targets if t["type"] == "page")
        browser.session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True},
                                       session=False)["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            browser.send(domain + ".enable")
        browser.send("Emulation.setDeviceMetricsOverride", {"width": VIEWPORT[0], "height": VIEWPORT[1],
                                                            "deviceScaleFactor": 1, "mobile": False})
        url = "file://" + os.path.abspath(args.page)
        begin = time.monotonic()
        browser.send("Page.navigate", {"url": url})
        state = None
        while time.monotonic() - begin < args.timeout:
            state = browser.evaluate("(() => { const r = window.mcReport; return r ? {ready: r.ready, error: r.error,"
                                     " readyMs: r.readyMs || null} : null; })()")
            if state and (state["ready"] or state["error"]):
                break
            time.sleep(0.02)
        result["ready_s"] = round(time.monotonic() - begin, 3)
        if not state or not state["ready"]:
            fail("the page never set window.mcReport.ready within %d s (error: %s)"
                 % (args.timeout, state and state["error"]))
            return result
        result["ready_page_ms"] = state["readyMs"]  # since the navigation started, by the page's clock

        result["plots"] = browser.evaluate("window.mcReport.plotData()")
        for section, count in result["plots"].items():
            if count == 0:
                fail("plot '%s' has no data elements" % section)
        result["missing_sections"] = browser.evaluate(
            "[...document.querySelectorAll('[data-missing]')].map((e) => e.dataset.missing)")

        browser.evaluate("document.getElementById('viewer').scrollIntoView({block: 'start'})")
        browser.evaluate(TWO_FRAMES)
        frames = browser.evaluate("window.mcReport.data.frames")
        first = browser.evaluate(PROJECT)
        shot1 = browser.screenshot()
        image1 = decode_png(shot1)
        hits1 = marker_hits(image1, first["markers"])
        result["frame0"] = {"measured": first["count"], "checked": len(first["markers"]), "colour_hits": hits1}
        if first["count"] > 0 and hits1 < 0.8 * len(first["markers"]):
            fail("frame 0: only %d of %d unoccluded measured markers show their colour where they project"
                 % (hits1, len(first["markers"])))

        # A user drags the slider: an input event on it.
        step_to = frames // 2
        browser.evaluate("(() => { const s = document.getElementById('frame-slider'); s.value = %d;"
                         " s.dispatchEvent(new Event('input', {bubbles: true})); })()" % step_to)
        browser.evaluate(TWO_FRAMES)
        shown = browser.evaluate("window.mcReport.viewer.frame")
        if shown != step_to:
            fail("after moving the slider to %d the viewer shows frame %s" % (step_to, shown))
        second = browser.evaluate(PROJECT)
        shot2 = browser.screenshot()
        image2 = decode_png(shot2)
        hits2 = marker_hits(image2, second["markers"])
        rect = [int(v) for v in first["rect"]]
        changed = changed_pixels(image1, image2, rect)
        result["step"] = {"to": step_to, "measured": second["count"], "checked": len(second["markers"]),
                          "colour_hits": hits2, "changed_pixels": changed}
        if second["count"] > 0 and hits2 < 0.8 * len(second["markers"]):
            fail("frame %d: only %d of %d unoccluded measured markers show their colour where they project"
                 % (step_to, hits2, len(second["markers"])))
        if changed < 50:
            fail("moving the slider from frame 0 to %d changed only %d pixels of the view" % (step_to, changed))

        # Choosing a marker shows its name and trajectory.
        name = browser.evaluate("(() => { const s = document.getElementById('marker-select');"
                                " if (s.options.length < 2) return null; s.value = 0;"
                                " s.dispatchEvent(new Event('change')); return s.options[1].textContent; })()")
        if name is not None:
            info = browser.evaluate("document.getElementById('marker-info').textContent")
            result["selected"] = info
            if name not in info:
                fail("choosing marker %s shows '%s'" % (name, info))

        if args.shots:
            os.makedirs(args.shots, exist_ok=True)
            open(os.path.join(args.shots, "frame0.png"), "wb").write(shot1)
            open(os.path.join(args.shots, "step.png"), "wb").write(shot2)
            browser.evaluate("window.scrollTo(0, 0)")
            full = browser.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True,
                                                           "clip": {"x": 0, "y": 0, "width": VIEWPORT[0],
                                                                    "height": browser.evaluate(
                                                                        "document.body.scrollHeight"),
                                                                    "scale": 1}})["data"]
            import base64
            open(os.path.join(args.shots, "page.png"), "wb").write(base64.b64decode(full))

        if args.measure:
            rate = browser.evaluate("window.mcReport.data.rate_hz")
            browser.evaluate("(() => { const r = window.mcReport; r.stepTimes.length = 0; r.framesShown = 0;"
                             " r.viewer.setFrame(0); r.play(); })()")
            time.sleep(args.play_s)
            played = browser.evaluate("(() => { const r = window.mcReport; r.pause(); const s = [...r.stepTimes]"
                                      ".sort((a, b) => a - b); return {shown: r.framesShown, frame: r.viewer.frame,"
                                      " median_ms: s[s.length >> 1], max_ms: s[s.length - 1]}; })()")
            steps = browser.evaluate("(() => { const s = window.mcReport.measureSteps(200).sort((a, b) => a - b);"
                                     " return {median_ms: s[100], p95_ms: s[190], max_ms: s[199]}; })()")
            result["playback"] = {"rate_hz": rate, "seconds": args.play_s, "frames_shown": played["shown"],
                                  "frames_expected": round(rate * args.play_s), "step_median_ms": played["median_ms"],
                                  "step_max_ms": played["max_ms"]}
            result["step_finished_on_gpu"] = steps

        time.sleep(0.1)
        browser.evaluate("1")  # collect the events that arrived meanwhile
    finally:
        errors = []
        for event in browser.events:
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                errors.append("console.%s: %s" % (params["type"], " ".join(
                    str(a.get("value", a.get("description", ""))) for a in params.get("args", []))))
            elif method == "Runtime.exceptionThrown":
                details = params.get("exceptionDetails", {})
                errors.append("exception: %s" % details.get("exception", {}).get("description", details.get("text")))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                errors.append("log: %s" % params["entry"].get("text"))
        result["console_errors"] = errors
        for error in errors:
            fail("console error: " + error)
        browser.close()
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    parser.add_argument("--page", required=True)
    parser.add_argument("--shots", help="write the screenshots here")
    parser.add_argument("--measure", action="store_true", help="play the trial and time the frame steps")
    parser.add_argument("--play-s", type=float, default=3.0)
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args()
    try:
        result = run(args)
    except Exception as error:  # Chromium did not start or answer
        print(json.dumps({"page": args.page, "driver_error": str(error)}))
        return 2
    print(json.dumps(result, indent=1))
    return 1 if result["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
