#!/usr/bin/env bash
# Make sure a chromium is installed for the HTML reports' browser tests (tests/browser.py).
#
# The tests drive the system's chromium through Playwright's Python API (executable_path): Playwright's own
# browser download is not used. On Debian/Ubuntu as root this installs Debian's `chromium` package; as another
# user, or without apt-get, it prints what to do, and the browser tests are skipped with that reason.
set -u
for name in chromium chromium-browser; do
  if command -v "$name" >/dev/null 2>&1; then
    echo "ensure-chromium: $(command -v "$name") found: the browser tests can run."
    exit 0
  fi
done
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "ensure-chromium: no chromium; installing Debian's chromium ..."
  if [ -z "$(ls -A /var/lib/apt/lists 2>/dev/null | grep -v -e lock -e partial)" ]; then
    apt-get update -qq || true
  fi
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1; then
    apt-get update -qq || true
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1 || {
      echo "ensure-chromium: WARNING: could not install chromium; the browser tests will be skipped." >&2
      exit 0
    }
  fi
  echo "ensure-chromium: chromium installed."
  exit 0
fi
echo "ensure-chromium: WARNING: no chromium, and not root on Debian: the browser tests will be skipped." >&2
echo "ensure-chromium: run as root:  apt-get update && apt-get install -y chromium" >&2
exit 0
