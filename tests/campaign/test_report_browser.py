"""report.html in headless Chromium (Debian's ``chromium``): it renders, its script runs, and no
error reaches the console; the page loads nothing from the network."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BROWSER_TIMEOUT_S = 90
#: Installed first in <head>: counts uncaught errors, rejected promises and console.error calls,
#: and the last script (after the report's own) writes the count on <html>.
HOOK = ("<script>window.__errors=[];"
        "window.addEventListener('error',function(e){window.__errors.push(String(e.message));});"
        "window.addEventListener('unhandledrejection',function(e){"
        "window.__errors.push(String(e.reason));});"
        "(function(){var original=console.error;console.error=function(){"
        "window.__errors.push(Array.prototype.join.call(arguments,' '));"
        "return original.apply(console,arguments);};})();</script>")
COUNT = ("<script>document.documentElement.setAttribute('data-errors',"
         "String(window.__errors.length));"
         "document.documentElement.setAttribute('data-error-text',window.__errors.join(' | '));"
         "</script>")


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed (Debian: "
                                             "apt-get install chromium; .ci/run installs it)")
def test_report_renders_without_console_errors(local_campaign, tmp_path):
    _, out, _, _ = local_campaign
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "</body></html>" in page
    hooked = page.replace("<head>", "<head>" + HOOK, 1).replace("</body></html>",
                                                                COUNT + "</body></html>", 1)
    copy = tmp_path / "report.html"
    copy.write_text(hooked, encoding="utf-8")
    profile = tmp_path / "profile"
    result = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
         "--virtual-time-budget=5000", "--dump-dom", copy.as_uri()],
        capture_output=True, text=True, timeout=BROWSER_TIMEOUT_S)
    assert result.returncode == 0, result.stderr[-2000:]
    dom = result.stdout
    errors = re.search(r'data-errors="(\d+)"', dom)
    assert errors is not None, "the page's scripts did not run"
    text = re.search(r'data-error-text="([^"]*)"', dom)
    assert errors.group(1) == "0", text.group(1) if text else ""
    ready = re.search(r'data-ready="(\d+)"', dom)
    assert ready is not None and int(ready.group(1)) >= 3  # the sortable tables were set up
    assert dom.count("data:image/png;base64,") == 1 + 4 * 4  # every figure is in the page
    console = [line for line in result.stderr.splitlines() if "CONSOLE" in line
               or "Uncaught" in line]
    assert not console, console
