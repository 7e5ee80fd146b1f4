"""report.html in headless Chromium: every figure loads, no console errors.

Needs a Chromium binary (Debian: `apt-get install -y chromium`); skipped with the reason
when there is none. The page is probed by a copy of the report with a small script at the
top of <head> that records errors and, on load, writes the image count, the broken
images and the errors into the DOM, which --dump-dom prints. A screenshot is written next
to the copy (its path is printed) so a person can look at it.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

PROBE = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(String(e.message || e.type)), true);
const log = console.error;
console.error = (...args) => { window.__errors.push(args.join(' ')); log(...args); };
window.addEventListener('load', () => {
  const images = Array.from(document.images);
  const broken = images.filter(i => !(i.complete && i.naturalWidth > 0)).length;
  const probe = document.createElement('div');
  probe.id = 'probe';
  probe.textContent = `images=${images.length} broken=${broken} errors=${window.__errors.length}`
    + ` [${window.__errors.join(' | ')}]`;
  document.body.appendChild(probe);
});
</script>"""


def chromium(*arguments: str, profile) -> subprocess.CompletedProcess:
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--enable-logging=stderr",
        "--v=0",
    ]
    return subprocess.run(
        [CHROMIUM, *flags, *arguments], capture_output=True, text=True, timeout=120
    )


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (apt-get install -y chromium)")
def test_report_opens_in_chromium_with_every_figure_loaded(built_report, tmp_path):
    html = built_report.read_text()
    expected = html.count("<img ")
    probed = tmp_path / "probed.html"
    probed.write_text(html.replace("<head>", "<head>" + PROBE, 1))

    dom = chromium(
        "--virtual-time-budget=10000", "--dump-dom", probed.as_uri(), profile=tmp_path / "a"
    )
    match = re.search(r"images=(\d+) broken=(\d+) errors=(\d+) \[(.*?)\]", dom.stdout)
    assert match, dom.stderr[-2000:]
    images, broken, errors, messages = match.groups()
    assert int(images) == expected > 0
    assert int(broken) == 0
    assert int(errors) == 0, messages
    console = [line for line in dom.stderr.splitlines() if "CONSOLE" in line]
    assert not console, console

    screenshot = tmp_path / "report.png"
    chromium(
        "--window-size=1280,3000",
        "--hide-scrollbars",
        f"--screenshot={screenshot}",
        built_report.as_uri(),
        profile=tmp_path / "b",
    )
    assert screenshot.stat().st_size > 50_000  # a blank page is a few kB
    print(f"screenshot: {screenshot}")
