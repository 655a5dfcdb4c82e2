#!/usr/bin/env bash
# Render a study's report page in headless Chromium and save a screenshot of it.
#   scripts/screenshot-report.sh STUDY_FOLDER [OUT.png] [HEIGHT]
# STUDY_FOLDER holds the index.html that `elpmp-bench study` wrote (e.g. reports/slab);
# OUT.png defaults to STUDY_FOLDER/index.png (beside the page, not part of it); HEIGHT is the
# window height in pixels (default 4000, enough for the tables and the first figures).
# Needs Debian's `chromium` (as root: apt-get update && apt-get install -y chromium). The page
# loads nothing from the network; Chromium is also told not to.
set -euo pipefail

if [ $# -lt 1 ]; then
    echo "usage: $0 STUDY_FOLDER [OUT.png] [HEIGHT]" >&2
    exit 2
fi
dir="$1"
page="$dir/index.html"
if [ ! -f "$page" ]; then
    echo "$0: $page does not exist (run \`elpmp-bench study CASE --out $dir\` first)" >&2
    exit 2
fi
out="${2:-$dir/index.png}"
height="${3:-4000}"
browser="$(command -v chromium || command -v chromium-browser || true)"
if [ -z "$browser" ]; then
    echo "$0: chromium not found: apt-get install -y chromium" >&2
    exit 2
fi
abs="$(cd "$(dirname "$page")" && pwd)/index.html"
out_abs="$(cd "$(dirname "$out")" && pwd)/$(basename "$out")"
profile="$(mktemp -d)"
trap 'rm -rf "$profile"' EXIT
"$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
    --user-data-dir="$profile" --proxy-server="127.0.0.1:9" --window-size="1280,$height" \
    --screenshot="$out_abs" "file://$abs" >/dev/null 2>&1
if [ ! -s "$out_abs" ]; then
    echo "$0: chromium wrote no screenshot to $out_abs" >&2
    exit 1
fi
echo "$out_abs"
