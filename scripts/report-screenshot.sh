#!/usr/bin/env bash
# Opens a run's report.html in headless Chromium with the network cut off, takes a
# screenshot and checks that it is not blank (the pictures and the summary table drew).
#
#   scripts/report-screenshot.sh output/paper-slice/report.html [screenshot.png]
#
# Needs Debian's `chromium` (apt-get install -y chromium) and python3; not part of CI.
# Exit status: 0 when the screenshot shows the page, 1 when it is blank or missing,
# 2 on bad usage or no Chromium.
set -euo pipefail

report=${1:?usage: $0 REPORT.html [SCREENSHOT.png]}
[[ -f $report ]] || { echo "$0: '$report': no such file" >&2; exit 2; }
shot=${2:-${report%.html}-screenshot.png}
browser=$(command -v chromium || command -v chromium-browser || true)
[[ -n $browser ]] || { echo "$0: no chromium: apt-get install -y chromium" >&2; exit 2; }

rm -f "$shot"
# Every host resolves to nothing: a report that needed the network would show holes.
"$browser" --headless --no-sandbox --disable-gpu --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --host-resolver-rules="MAP * ~NOTFOUND" --hide-scrollbars \
    --window-size=1100,2400 --screenshot="$shot" \
    "file://$(realpath "$report")" >/dev/null 2>&1 || true
[[ -s $shot ]] || { echo "$0: Chromium wrote no screenshot" >&2; exit 1; }

# Decode the PNG (8-bit RGB/RGBA, not interlaced, as Chromium writes it) with the
# standard library only, and count the pixels that are not the white background.
python3 - "$shot" <<'EOF'
import struct, sys, zlib

data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, header = 8, b"", None
while pos < len(data):
    length, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + length]
    if kind == b"IHDR":
        header = struct.unpack(">IIBBBBB", body)
    elif kind == b"IDAT":
        idat += body
    pos += 12 + length
width, height, depth, colour, _, _, interlace = header
if depth != 8 or colour not in (2, 6) or interlace:
    sys.exit(f"unexpected PNG format (depth {depth}, colour type {colour})")
bpp = 3 if colour == 2 else 4
raw = zlib.decompress(idat)
stride = width * bpp
previous = bytearray(stride)
ink = colours = 0
seen = set()
for y in range(height):
    kind = raw[y * (stride + 1)]
    line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b = previous[i]
        c = previous[i - bpp] if i >= bpp else 0
        if kind == 1:
            line[i] = (line[i] + a) & 255
        elif kind == 2:
            line[i] = (line[i] + b) & 255
        elif kind == 3:
            line[i] = (line[i] + (a + b) // 2) & 255
        elif kind == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    for x in range(0, stride, bpp):
        pixel = bytes(line[x:x + 3])
        if pixel != b"\xff\xff\xff":
            ink += 1
        if len(seen) < 1000:
            seen.add(pixel)
    previous = line
share = ink / (width * height)
print(f"{sys.argv[1]}: {width}x{height}, {share:.1%} of the pixels not white, "
      f"{len(seen)}{'+' if len(seen) >= 1000 else ''} colours")
# A blank page is one colour; the report's heatmaps alone bring dozens.
sys.exit(0 if share > 0.05 and len(seen) > 50 else 1)
EOF
