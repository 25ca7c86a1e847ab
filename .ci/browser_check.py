"""Checks a gearsweep report in headless Chromium (called by .ci/browser-test).

The page must load with no console error, every image must have loaded and nothing may be
fetched from outside the file (only data: URIs), every figure must render with a size,
the status table's text must be there, and its PDF must have a page count in range. The
checks are first run on a deliberately broken page, which they must reject: a check that
cannot fail proves nothing.
"""

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

# Pages the demo report prints to (A4/Letter at Chromium's default margins).
PDF_PAGES = (6, 40)
TIMEOUT_S = 120

MEASURE = """<!DOCTYPE html><html><body><pre id="result">pending</pre>
<iframe id="f" src="%s" style="width:1280px;height:2000px"></iframe>
<script>
document.getElementById('f').onload = function () {
  var r = {figures: 0, empty: [], unloaded: [], external: [], status_table: false};
  try {
    var doc = this.contentDocument;
    var figs = doc.querySelectorAll('figure svg, figure img');
    r.figures = figs.length;
    figs.forEach(function (e, i) {
      var b = e.getBoundingClientRect();
      if (b.width < 50 || b.height < 50) r.empty.push(i);
    });
    doc.querySelectorAll('img').forEach(function (e, i) {
      if (!(e.complete && e.naturalWidth > 0)) r.unloaded.push(i);
    });
    doc.querySelectorAll('[src], link[href], script').forEach(function (e) {
      var u = e.getAttribute('src') || e.getAttribute('href') || (e.tagName == 'SCRIPT' ? 'script' : '');
      if (u && u.indexOf('data:') != 0) r.external.push(u.slice(0, 80));
    });
    var text = doc.body.innerText;
    r.status_table = text.indexOf('Variants by status') >= 0 && /\\bok\\b/.test(text);
  } catch (e) { r.error = String(e); }
  document.getElementById('result').textContent = JSON.stringify(r);
};
</script></body></html>
"""

BROKEN = """<!DOCTYPE html><html><body><h3>Variants by status</h3>
<figure><img src="missing.png"></figure><script>undefined_function();</script></body></html>"""


def chrome(binary, *args):
    cmd = [binary, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S)


def console_errors(binary, url):
    """Console messages logged while the page loads (any is an error: the report has no script)."""
    out = chrome(binary, "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                 "--dump-dom", url)
    return [line for line in out.stderr.splitlines() if ":CONSOLE" in line]


def measure(binary, page, work):
    harness = work / ("measure-" + page.stem + ".html")
    harness.write_text(MEASURE % page.resolve().as_uri())
    out = chrome(binary, "--allow-file-access-from-files", "--virtual-time-budget=5000",
                 "--dump-dom", harness.as_uri())
    m = re.search(r'<pre id="result">([^<]*)</pre>', out.stdout)
    if not m or m.group(1) == "pending":
        raise SystemExit("the measuring page did not run: " + out.stderr[-400:])
    return json.loads(m.group(1).replace("&quot;", '"'))


def problems(binary, page, work):
    found = []
    errors = console_errors(binary, page.resolve().as_uri())
    if errors:
        found.append("console: " + " | ".join(errors[:5]))
    r = measure(binary, page, work)
    if r.get("error"):
        found.append("measuring: " + r["error"])
    if r["figures"] == 0:
        found.append("no figure")
    if r["empty"]:
        found.append("figures without a rendered size: %s" % r["empty"])
    if r["unloaded"]:
        found.append("images that did not load: %s" % r["unloaded"])
    if r["external"]:
        found.append("resources not inline: %s" % r["external"][:5])
    if not r["status_table"]:
        found.append("the status table's text is missing")
    return found, r


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--chromium", required=True)
    p.add_argument("--report", required=True, type=Path)
    p.add_argument("--work", required=True, type=Path)
    p.add_argument("--screenshot-to", type=Path, help="also keep the screenshot here")
    a = p.parse_args()

    broken = a.work / "broken.html"
    broken.write_text(BROKEN)
    caught, _ = problems(a.chromium, broken, a.work)
    kinds = {c.split(":")[0] for c in caught}
    if not {"console", "images that did not load", "resources not inline"} <= kinds:
        sys.exit("the checks did not catch a broken page (caught: %s)" % caught)

    found, r = problems(a.chromium, a.report, a.work)
    if found:
        sys.exit("report problems:\n  " + "\n  ".join(found))
    print("browser-check: %d figures rendered, no console errors, everything inline" % r["figures"])

    shot = a.work / "report.png"
    chrome(a.chromium, "--window-size=1280,2200", "--screenshot=" + str(shot), a.report.resolve().as_uri())
    if not shot.exists() or shot.stat().st_size < 20_000:
        sys.exit("the screenshot is missing or blank")
    if a.screenshot_to:
        a.screenshot_to.write_bytes(shot.read_bytes())
    pdf = a.work / "report.pdf"
    chrome(a.chromium, "--no-pdf-header-footer", "--print-to-pdf=" + str(pdf), a.report.resolve().as_uri())
    if not pdf.exists():
        sys.exit("no PDF was printed")
    pages = len(re.findall(rb"/Type\s*/Page(?!s)", pdf.read_bytes()))
    if not PDF_PAGES[0] <= pages <= PDF_PAGES[1]:
        sys.exit("the PDF has %d pages, expected %d-%d" % (pages, *PDF_PAGES))
    print("browser-check: screenshot %d kB, PDF %d pages" % (shot.stat().st_size // 1000, pages))


if __name__ == "__main__":
    main()
