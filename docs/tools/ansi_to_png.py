"""Renders a terminal capture with ANSI colours (tmux capture-pane -p -e) to a PNG.

    tmux capture-pane -t SESSION -p -e > screen.ansi
    python docs/tools/ansi_to_png.py screen.ansi docs/img/monitor.png

Needs Pillow and the DejaVu fonts (Sans Mono for text and boxes, Sans for the Braille dots).
Used to make the README's screenshot of the monitor; nothing else depends on it.
"""

import re
import sys

from PIL import Image, ImageDraw, ImageFont

FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"
BASE16 = [
    (0, 0, 0), (205, 49, 49), (13, 188, 121), (229, 229, 16), (36, 114, 200), (188, 63, 188),
    (17, 168, 205), (229, 229, 229), (102, 102, 102), (241, 76, 76), (35, 209, 139),
    (245, 245, 67), (59, 142, 234), (214, 112, 214), (41, 184, 219), (255, 255, 255),
]
FG, BG = (220, 220, 220), (24, 24, 28)


def colour256(n):
    if n < 16:
        return BASE16[n]
    if n < 232:
        n -= 16
        steps = [0, 95, 135, 175, 215, 255]
        return steps[n // 36], steps[(n // 6) % 6], steps[n % 6]
    v = 8 + 10 * (n - 232)
    return v, v, v


def parse(text):
    """Rows of (char, fg, bg, bold) cells."""
    rows = []
    fg, bg, bold, reverse = FG, BG, False, False
    for line in text.splitlines():
        cells = []
        for token in re.split(r"(\x1b\[[0-9;]*m)", line):
            if token.startswith("\x1b["):
                codes = [int(c) if c else 0 for c in token[2:-1].split(";")]
                i = 0
                while i < len(codes):
                    c = codes[i]
                    if c == 0:
                        fg, bg, bold, reverse = FG, BG, False, False
                    elif c == 1:
                        bold = True
                    elif c == 22:
                        bold = False
                    elif c == 7:
                        reverse = True
                    elif c == 27:
                        reverse = False
                    elif 30 <= c <= 37:
                        fg = BASE16[c - 30]
                    elif 90 <= c <= 97:
                        fg = BASE16[c - 90 + 8]
                    elif c == 39:
                        fg = FG
                    elif 40 <= c <= 47:
                        bg = BASE16[c - 40]
                    elif 100 <= c <= 107:
                        bg = BASE16[c - 100 + 8]
                    elif c == 49:
                        bg = BG
                    elif c in (38, 48) and i + 1 < len(codes):
                        if codes[i + 1] == 5 and i + 2 < len(codes):
                            col = colour256(codes[i + 2])
                            i += 2
                        elif codes[i + 1] == 2 and i + 4 < len(codes):
                            col = tuple(codes[i + 2:i + 5])
                            i += 4
                        else:
                            col = FG if c == 38 else BG
                        if c == 38:
                            fg = col
                        else:
                            bg = col
                    i += 1
            else:
                for ch in token:
                    f, b = (bg, fg) if reverse else (fg, bg)
                    cells.append((ch, f, b, bold))
        rows.append(cells)
    return rows


def main():
    src, dst = sys.argv[1], sys.argv[2]
    rows = parse(open(src, encoding="utf-8").read())
    font = ImageFont.truetype(FONT, 15)
    bold = ImageFont.truetype(FONT.replace(".ttf", "-Bold.ttf"), 15)
    # The mono face has no Braille patterns (the charts' dots): DejaVu Sans has them.
    braille = ImageFont.truetype(FONT.replace("SansMono.ttf", "Sans.ttf"), 15)
    cw = round(font.getlength("M"))
    ch = 19
    width = max(len(r) for r in rows)
    img = Image.new("RGB", (width * cw + 16, len(rows) * ch + 16), BG)
    d = ImageDraw.Draw(img)
    for y, row in enumerate(rows):
        for x, (c, f, b, is_bold) in enumerate(row):
            px, py = 8 + x * cw, 8 + y * ch
            if b != BG:
                d.rectangle([px, py, px + cw, py + ch], fill=b)
            if c != " ":
                face = braille if 0x2800 <= ord(c) <= 0x28FF else (bold if is_bold else font)
                d.text((px, py), c, font=face, fill=f)
    img.save(dst)


if __name__ == "__main__":
    main()
