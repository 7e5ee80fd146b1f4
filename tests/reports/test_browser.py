"""Pages in headless Chromium with networking off: images decode, anchors resolve, nothing
external is fetched, no script error.

Needs a Chromium binary (Debian: `apt-get install -y chromium`; `.ci/run` installs it in CI).
Without one the tests are skipped locally and FAIL in CI (the ``CI`` environment variable
set), so the one check that the report renders in a real browser cannot silently vanish.

A page is probed through a copy with a small script at the top of ``<head>``: it records
script errors and, once loaded, decodes every image, measures every top-level inline SVG,
resolves every anchor, lists every resource the page fetched (Resource Timing) and writes
all that as JSON into the DOM, which ``--dump-dom`` prints. Networking is off: every host
name resolves to nothing (``--host-resolver-rules``), and Chromium's background services
are disabled. Relative links (a replay from the report) are checked to exist on disk.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

pytestmark = pytest.mark.browser

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-default-apps",
    "--disable-quic",
    "--no-first-run",
    "--no-default-browser-check",
    # Networking off: no host name resolves, so any external fetch fails (and is listed).
    "--host-resolver-rules=MAP * ~NOTFOUND",
    # WebGL (the Meshcat replay) on the CPU, as headless machines have no GPU.
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--enable-logging=stderr",
    "--v=0",
)

PROBE = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(
  String(e.message || (e.target && (e.target.src || e.target.href)) || e.type)), true);
window.addEventListener('unhandledrejection', e => window.__errors.push(String(e.reason)));
const __log = console.error;
console.error = (...args) => { window.__errors.push(args.join(' ')); __log(...args); };
window.addEventListener('load', () => setTimeout(async () => {
  const images = Array.from(document.images);
  // Each image's current source is decoded in a detached copy: a page may change an
  // image's src while it decodes (the replay's autoplaying wrist view does, every 0.4 s),
  // which rejects decode() on the live element though every source is sound.
  const decoded = await Promise.all(images.map(i => {
    const copy = new Image();
    copy.src = i.currentSrc || i.src;
    return copy.decode().then(() => copy.naturalWidth > 0, () => false);
  }));
  const svgs = Array.from(document.querySelectorAll('svg'))
    .filter(s => !s.parentElement.closest('svg'));
  const anchors = Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'));
  const inPage = anchors.filter(h => h.startsWith('#'));
  const unresolved = inPage.filter(h => h.length < 2
    || !document.getElementById(decodeURIComponent(h.slice(1))));
  const external = anchors.filter(h => /^[a-z][a-z0-9+.-]*:/i.test(h));
  const relative = anchors.filter(h => !h.startsWith('#') && !/^[a-z][a-z0-9+.-]*:/i.test(h));
  const fetched = performance.getEntriesByType('resource').map(e => e.name)
    .filter(n => !n.startsWith('data:') && !n.startsWith('blob:'));
  const probe = document.createElement('pre');
  probe.id = '__probe';
  const marker = '__PROBE' + '_RESULT__';  // split, so the script's own text never matches
  probe.textContent = marker + JSON.stringify({
    images: images.length,
    broken: images.filter((_, k) => !decoded[k]).map(i => (i.alt || i.src).slice(0, 80)),
    svgs: svgs.length,
    emptySvgs: svgs.filter(s => !(s.getBoundingClientRect().width > 0)).length,
    anchors: anchors.length, unresolved, external, relative, fetched,
    errors: window.__errors,
  }) + marker;
  document.body.appendChild(probe);
}, 500));
</script>"""


def _require_chromium() -> str:
    if CHROMIUM is None:
        message = "no chromium binary (apt-get install -y chromium; .ci/run does it in CI)"
        if os.environ.get("CI"):
            pytest.fail(f"CI: {message}")
        pytest.skip(message)
    return CHROMIUM


def chromium(*arguments: str, profile: Path) -> subprocess.CompletedProcess:
    """Run headless Chromium with a fresh profile and networking off."""
    command = [_require_chromium(), *FLAGS, f"--user-data-dir={profile}", *arguments]
    return subprocess.run(command, capture_output=True, text=True, timeout=180)


# The probe reports after the page's load event. On a loaded machine a heavy page (the
# Meshcat replay's WebGL on SwiftShader) once missed a 20 s virtual-time budget in CI while
# passing alone, so a missing result is retried with a doubled budget; a page that never
# loads still fails, with the last attempt's stderr.
PROBE_ATTEMPTS = 3


def probe(
    page: Path,
    workdir: Path,
    budget_ms: int = 15000,
    script: str = PROBE,
    flags: tuple[str, ...] = (),
) -> dict:
    """Open a copy of ``page`` probed by ``script`` (next to it, so relative links resolve
    alike), with Chromium's extra ``flags`` (a window size); the script writes its JSON
    result between ``__PROBE_RESULT__`` markers."""
    text = page.read_text(encoding="utf-8")
    head = re.search(r"<head[^>]*>", text, re.IGNORECASE)
    assert head, f"{page} has no <head>"
    probed = page.with_name(f".probed-{page.name}")
    probed.write_text(text[: head.end()] + script + text[head.end() :], encoding="utf-8")
    try:
        for attempt in range(PROBE_ATTEMPTS):
            dom = chromium(
                *flags,
                f"--virtual-time-budget={budget_ms * 2**attempt}",
                "--dump-dom",
                probed.as_uri(),
                profile=workdir / f"profile-{page.stem}-{attempt}",
            )
            match = re.search(r"__PROBE_RESULT__(.*?)__PROBE_RESULT__", dom.stdout, re.DOTALL)
            if match:
                break
    finally:
        probed.unlink()
    assert match, (
        f"no probe result in {PROBE_ATTEMPTS} attempts; last chromium stderr:\n{dom.stderr[-3000:]}"
    )
    result = json.loads(html.unescape(match.group(1)))
    result["missing_files"] = [  # links a script listed as relative (PROBE does)
        href
        for href in result.get("relative", ())
        if not (page.parent / href.split("#")[0]).exists()
    ]
    result["console"] = [line for line in dom.stderr.splitlines() if ":CONSOLE" in line]
    return result


def assert_page_is_sound(result: dict, *, min_images: int = 0, external_anchors=()) -> None:
    assert result["images"] >= min_images, result
    assert result["broken"] == [], result["broken"]
    assert result["emptySvgs"] == 0, result
    assert result["unresolved"] == [], result["unresolved"]
    assert result["missing_files"] == [], result["missing_files"]
    assert set(result["external"]) <= set(external_anchors), result["external"]
    assert result["fetched"] == [], result["fetched"]
    assert result["errors"] == [], result["errors"]


# ------------------------------------------------------------------ the probe bites
def test_probe_catches_broken_images_anchors_and_external_fetches(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text(
        "<!DOCTYPE html><html><head><title>bad</title></head><body>"
        '<img alt="not an image" src="data:image/png;base64,AAAA">'
        '<img alt="remote" src="http://example.invalid/x.png">'
        '<img alt="no source">'
        '<a href="#nowhere">x</a><a href="missing.html">y</a><a href="https://example.org/">z</a>'
        '<svg width="0" height="0"></svg>'
        "<script>undefined_function()</script></body></html>"
    )
    result = probe(page, tmp_path, budget_ms=5000)
    assert result["images"] == 3
    assert sorted(result["broken"]) == ["no source", "not an image", "remote"]
    assert result["unresolved"] == ["#nowhere"]
    assert result["missing_files"] == ["missing.html"]
    assert result["external"] == ["https://example.org/"]
    assert any("example.invalid" in url for url in result["fetched"])
    assert result["emptySvgs"] == 1
    assert any("undefined_function" in error for error in result["errors"])


def test_probe_passes_a_sound_page(tmp_path):
    (tmp_path / "other.html").write_text("<html><body>other</body></html>")
    page = tmp_path / "good.html"
    pixel = (
        "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJ"
        "RU5ErkJggg=="
    )
    page.write_text(
        "<!DOCTYPE html><html><head><title>good</title></head><body>"
        f'<h2 id="a">a</h2><img alt="dot" src="data:image/png;base64,{pixel}">'
        '<a href="#a">a</a><a href="other.html">other</a>'
        '<svg width="10" height="10"><rect width="5" height="5"/></svg></body></html>'
    )
    result = probe(page, tmp_path, budget_ms=5000)
    assert_page_is_sound(result, min_images=1)
    assert result["svgs"] == 1 and result["anchors"] == 2


# Three 640 x 480 noise images drawn on canvases (deterministic xorshift noise, which PNG
# cannot compress away, so each decode takes long enough to be interrupted); the image's
# source is swapped every 5 ms.
SWAPPING_IMAGE = """<img id="swapping" alt="swapping"><script>
const sources = [1, 2, 3].map(seed => {
  const canvas = document.createElement('canvas');
  canvas.width = 640; canvas.height = 480;
  const context = canvas.getContext('2d');
  const pixels = context.createImageData(640, 480);
  let x = seed;
  for (let k = 0; k < pixels.data.length; k++) {
    x ^= x << 13; x ^= x >>> 17; x ^= x << 5;
    pixels.data[k] = k % 4 === 3 ? 255 : x & 255;
  }
  context.putImageData(pixels, 0, 0);
  return canvas.toDataURL();
});
const image = document.getElementById('swapping');
let shown = 0;
image.src = sources[0];
setInterval(() => { image.src = sources[++shown % 3]; }, 5);
</script>"""


def test_probe_passes_an_image_whose_sound_source_changes_while_it_decodes(tmp_path):
    """The replay's wrist view swaps its source as the animation plays. decode() on the
    live element rejects when a swap lands mid-decode (a CI failure); on a copy it does
    not. With the live element's decode() this page reads as broken every time."""
    page = tmp_path / "swapping.html"
    page.write_text(
        "<!DOCTYPE html><html><head><title>swapping</title></head>"
        f"<body>{SWAPPING_IMAGE}</body></html>"
    )
    result = probe(page, tmp_path, budget_ms=3000)
    assert_page_is_sound(result, min_images=1)


# ---------------------------------------------------------------------- the pages
def test_report_opens_in_chromium_sound_and_complete(built_report, tmp_path):
    text = built_report.read_text()
    result = probe(built_report, tmp_path)
    assert result["images"] == text.count("<img ") > 0
    assert result["anchors"] >= text.count('<a href="#')  # the table of contents at least
    assert_page_is_sound(result, min_images=1)
    assert not result["console"], result["console"]

    screenshot = tmp_path / "report.png"
    chromium(
        "--window-size=1280,3000",
        "--hide-scrollbars",
        f"--screenshot={screenshot}",
        built_report.as_uri(),
        profile=tmp_path / "screenshot",
    )
    assert screenshot.stat().st_size > 50_000  # a blank page is a few kB
    print(f"screenshot: {screenshot}")


# What a reader sees first, measured in the browser's layout: the viewport, how wide the
# page is, the Summary's figure (its box, its natural size, its alt text and caption), the
# top of the first verdict heading, and the warnings box with the boxes of its bullets.
FIRST_SCREEN = """<script>
window.addEventListener('load', () => setTimeout(() => {
  const box = e => { const r = e.getBoundingClientRect();
    return {top: r.top, bottom: r.bottom, left: r.left, right: r.right, width: r.width}; };
  const summary = document.getElementById('summary');
  const figure = document.getElementById('fig-overview');
  const image = figure && figure.querySelector('img');
  const verdict = Array.from(document.querySelectorAll('h3')).find(
    h => summary.compareDocumentPosition(h) & Node.DOCUMENT_POSITION_FOLLOWING);
  const warnings = document.querySelector('#summary ~ aside.warning');
  const probe = document.createElement('pre');
  const marker = '__PROBE' + '_RESULT__';
  probe.textContent = marker + JSON.stringify({
    viewport: {width: window.innerWidth, height: window.innerHeight},
    pageWidth: document.documentElement.scrollWidth,
    image: image && {...box(image), naturalWidth: image.naturalWidth, alt: image.alt},
    caption: figure && figure.querySelector('figcaption').textContent,
    verdictTop: verdict && box(verdict).top,
    warnings: warnings && {...box(warnings), title: warnings.querySelector('p').textContent,
      bullets: Array.from(warnings.querySelectorAll('li')).map(li => box(li))},
  }) + marker;
  document.body.appendChild(probe);
}, 500));
</script>"""


def test_report_first_screen_shows_who_recovers_at_1400_px(built_report, tmp_path):
    """In a 1400 x 1000 px window the Summary's figure is whole on the first screen, above
    the first verdict, at its own size (not shrunk), with nothing to scroll sideways; its
    alt text names every scenario and the threshold each verdict names; the warnings box
    holds every warning."""
    text = built_report.read_text()
    result = probe(built_report, tmp_path, script=FIRST_SCREEN, flags=("--window-size=1400,1000",))
    # A 1000 px window with its browser frame: a viewport about 860 px high.
    viewport = result["viewport"]
    assert viewport["width"] == 1400 and 800 <= viewport["height"] <= 1000, viewport
    assert result["pageWidth"] <= 1400
    image = result["image"]
    assert image, "no overview figure"
    assert 0 <= image["top"] and image["bottom"] <= viewport["height"], image
    assert image["right"] <= 1400, image
    assert image["width"] >= 0.95 * image["naturalWidth"] >= 900, image  # not scaled down
    assert result["verdictTop"] > image["bottom"]
    alt = image["alt"]
    for scenario in ("stationary", "link-wear-step", "camera-ramp"):
        assert f" {scenario}: " in alt, alt
    summary = text[text.index('id="summary"') : text.index('id="run"')]
    thresholds = re.findall(r"recovers first below the (common threshold [0-9.]+ mm)", summary)
    assert len(thresholds) == 2 and all(threshold in alt for threshold in thresholds), alt
    assert "L (1 + rho) + delta" in result["caption"]
    warnings = result["warnings"]
    assert warnings, "no warnings box after the Summary heading"
    assert warnings["title"] == "Warnings:" and len(warnings["bullets"]) >= 3
    for bullet in warnings["bullets"]:
        assert warnings["top"] <= bullet["top"] and bullet["bottom"] <= warnings["bottom"]
        assert warnings["left"] <= bullet["left"] and bullet["right"] <= warnings["right"]


def test_replay_and_the_report_linking_it_open_sound(tmp_path):
    """A real tiny run: its replay (Meshcat, WebGL) and its report, which links the
    replay by a relative path that must exist."""
    from reports import build_report
    from testbed.cli import main
    from tests.testbed.replay_run import tiny_run

    _require_chromium()
    run = tiny_run(tmp_path / "run")
    assert main(["replay", str(run), "--scenario", "wear", "--learner", "nested"]) == 0
    (replay,) = (run / "replays").glob("*.html")
    report = build_report(run)

    result = probe(replay, tmp_path, budget_ms=20000)
    # Meshcat's page may link to the WebXR site (a link, never fetched).
    assert_page_is_sound(result, min_images=1, external_anchors=("https://immersiveweb.dev/",))
    webgl_notes = [line for line in result["console"] if "GL Driver Message" not in line]
    assert not webgl_notes, webgl_notes

    result = probe(report, tmp_path)
    assert f"../replays/{replay.name}" in result["relative"]
    assert_page_is_sound(result, min_images=1)
