#!/usr/bin/env bash
# CI: open a freshly written report in a real headless browser (Debian's
# chromium) and check what a reader sees: the page renders (a screenshot
# that is neither blank nor tiny), every figure loads (naturalWidth > 0 for
# each <img>), the expected sections are there, and the console shows no
# error. Installs chromium when missing. Exit 77 when no browser can be had.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null 2>&1; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) || true
fi
command -v chromium >/dev/null 2>&1 || { echo "chromium not available"; exit 77; }
BIN=target/release/mitigate
[ -x "$BIN" ] || cargo build --release --quiet
work=$(mktemp -d)
trap '[ -n "${KEEP_SHOT:-}" ] && cp "$work/shot.png" "$KEEP_SHOT"; rm -rf "$work"' EXIT
# a study without forms, and one with two forms (a type test: every form counts)
"$BIN" run tests/data/small.ron --out "$work/report" --quiet --no-cache >/dev/null
"$BIN" run tests/data/type-test.ron --out "$work/forms" --quiet --no-cache >/dev/null 2>&1
page="$work/report/report.html"
# a checker page beside the report: loads it in a frame and reports what it finds
for name in report forms; do
sed "s/REPORT/$name/" > "$work/check-$name.html" <<'HTML'
<!DOCTYPE html><html><body><div id="out">pending</div>
<iframe id="f" src="REPORT/report.html" style="width:1280px;height:3000px"></iframe>
<script>
const f = document.getElementById('f');
f.onload = () => {
  const d = f.contentDocument;
  const imgs = Array.from(d.images);
  const broken = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).length;
  const h2 = Array.from(d.querySelectorAll('h2')).map(h => h.textContent).join('|');
  const tables = d.querySelectorAll('table').length;
  const ticks = (d.body.innerText.match(/`/g) || []).length;
  const contents = d.querySelectorAll('nav a').length;
  // the first screen (1280 x 900 px): the answer's heading first, its table's bottom edge on it
  const first = d.querySelector('h2');
  let answer = 'no', figure = 'no';
  if (first && first.textContent === 'Answer') {
    let n = first.nextElementSibling;
    while (n && n.tagName !== 'TABLE' && n.tagName !== 'H2') n = n.nextElementSibling;
    if (n && n.tagName === 'TABLE' && n.getBoundingClientRect().bottom <= 900) answer = 'yes';
    // the answer's figure, whole within the first two screens (at most one screen scrolled)
    let m = first.nextElementSibling;
    while (m && m.tagName !== 'FIGURE' && m.tagName !== 'H2') m = m.nextElementSibling;
    if (m && m.tagName === 'FIGURE' && m.getBoundingClientRect().bottom <= 1800) figure = 'yes';
  }
  // nothing wider than the page: no horizontal scrolling at 1280 px
  const overflow = d.documentElement.scrollWidth > d.documentElement.clientWidth ? 'yes' : 'no';
  document.getElementById('out').textContent =
    'CHECK' + `RESULT images=${imgs.length} broken=${broken} tables=${tables} backticks=${ticks} contents=${contents} answer=${answer} figure=${figure} overflow=${overflow} sections=${h2}`;
};
</script></body></html>
HTML
done
flags=(--headless --no-sandbox --disable-gpu --allow-file-access-from-files --hide-scrollbars)
for name in report forms; do
dom=$(chromium "${flags[@]}" --virtual-time-budget=15000 --dump-dom "file://$work/check-$name.html" 2>/dev/null)
result=$(printf '%s' "$dom" | grep -o 'CHECKRESULT[^<]*' || true)
echo "browser ($name): $result"
case "$result" in
    *"broken=0"*) ;;
    *) echo "FAIL: figures did not load or the page did not render: ${result:-no result}"; exit 1 ;;
esac
case "$result" in
    *"backticks=0 "*) ;;
    *) echo "FAIL: literal backticks in the rendered text: $result"; exit 1 ;;
esac
contents=$(printf '%s' "$result" | sed -n 's/.*contents=\([0-9]*\).*/\1/p')
[ "${contents:-0}" -ge 3 ] || { echo "FAIL: no table of contents (${contents:-0} entries)"; exit 1; }
images=$(printf '%s' "$result" | sed -n 's/.*images=\([0-9]*\).*/\1/p')
[ "${images:-0}" -ge 5 ] || { echo "FAIL: only ${images:-0} figures in the report"; exit 1; }
case "$result" in
    *"answer=yes "*) ;;
    *) echo "FAIL: the first screen does not hold the answer table: $result"; exit 1 ;;
esac
case "$result" in
    *"figure=yes "*) ;;
    *) echo "FAIL: the answer's figure is not within the first two screens: $result"; exit 1 ;;
esac
case "$result" in
    *"overflow=no "*) ;;
    *) echo "FAIL: the page is wider than 1280 px (horizontal scrolling): $result"; exit 1 ;;
esac
for s in Answer Headline Ranking "Per hand" Figures "How to rerun"; do
    printf '%s' "$result" | grep -q "$s" || { echo "FAIL: section '$s' missing"; exit 1; }
done
done
# console errors of the report itself
chromium "${flags[@]}" --enable-logging=stderr --v=0 --virtual-time-budget=5000 \
    --screenshot="$work/shot.png" --window-size=1280,2400 "file://$page" 2>"$work/console.log" >/dev/null || true
if grep -E 'CONSOLE|Uncaught|Failed to load|Not allowed to load' "$work/console.log"; then
    echo "FAIL: the browser console reported the lines above"
    exit 1
fi
# the screenshot shows a page: many colours, a fair share of non-white pixels
python3 - "$work/shot.png" <<'PY'
import sys, zlib, struct
data = open(sys.argv[1], 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
pos, idat, w, h = 8, b'', 0, 0
while pos < len(data):
    n, kind = struct.unpack('>I4s', data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b'IHDR':
        w, h, depth, ctype = struct.unpack('>IIBB', body[:10])
        assert depth == 8 and ctype in (2, 6), f'unexpected PNG format {depth}/{ctype}'
        bpp = 3 if ctype == 2 else 4
    elif kind == b'IDAT':
        idat += body
    pos += 12 + n
raw = zlib.decompress(idat)
stride = w * bpp
prev = bytearray(stride)
colours, ink = set(), 0
for y in range(h):
    f = raw[y * (stride + 1)]
    line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b = prev[i]
        c = prev[i - bpp] if i >= bpp else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    if y % 4 == 0:
        for x in range(0, w, 4):
            px = tuple(line[x * bpp:x * bpp + 3])
            colours.add(px)
            ink += px != (255, 255, 255)
    prev = line
share = ink / ((h // 4 + 1) * (w // 4 + 1))
print(f'screenshot {w}x{h}: {len(colours)} colours, {100 * share:.1f} % non-white')
assert w >= 1000 and h >= 2000, 'screenshot too small'
assert len(colours) > 50, 'the page looks blank'
assert share > 0.03, 'the page is almost empty'
PY
echo "browser check passed"
