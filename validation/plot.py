"""A small SVG plot of replay errors over time (log scale), with no plotting library."""

import math

import numpy as np

COLOURS = {"open loop": "#c0392b", "PD + feed-forward": "#2471a3"}
PANELS = (("path", "path error, m"), ("heading", "heading error, rad"), ("slip", "largest slip speed, m/s"))


def write_svg(path, series, title):
    """Three stacked log-scale panels (path, heading, slip) of every replay in `series`."""
    w, h, left, top, gap = 760, 200, 90, 40, 50
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{top + len(PANELS) * (h + gap)}" '
             'font-family="sans-serif" font-size="12">',
             '<rect width="100%" height="100%" fill="white"/>',
             f'<text x="{w / 2}" y="22" text-anchor="middle" font-size="15">{title}</text>']
    for k, (key, label) in enumerate(PANELS):
        y0 = top + k * (h + gap)
        values = np.concatenate([s[key][np.isfinite(s[key]) & (s[key] > 0)] for s in series.values()])
        lo = math.floor(math.log10(values.min())) if values.size else -12
        hi = math.ceil(math.log10(values.max())) if values.size else 0
        hi = max(hi, lo + 1)
        t_end = max(s["t"][-1] for s in series.values())
        pw = w - left - 180
        sx = lambda t: left + pw * t / t_end
        sy = lambda v: y0 + h - h * (math.log10(v) - lo) / (hi - lo)
        parts.append(f'<rect x="{left}" y="{y0}" width="{pw}" height="{h}" fill="none" stroke="#444"/>')
        for d in range(lo, hi + 1):
            y = sy(10.0 ** d)
            parts.append(f'<line x1="{left}" x2="{left + pw}" y1="{y:.1f}" y2="{y:.1f}" stroke="#ddd"/>')
            parts.append(f'<text x="{left - 6}" y="{y + 4:.1f}" text-anchor="end">1e{d}</text>')
        for tick in range(0, int(t_end) + 1, 10):
            x = sx(tick)
            parts.append(f'<text x="{x:.1f}" y="{y0 + h + 16}" text-anchor="middle">{tick}</text>')
        parts.append(f'<text x="{left + pw / 2}" y="{y0 + h + 32}" text-anchor="middle">t, s</text>')
        parts.append(f'<text x="{left}" y="{y0 - 6}">{label}</text>')
        for j, (name, s) in enumerate(series.items()):
            ok = np.isfinite(s[key]) & (s[key] > 0)
            pts = " ".join(f"{sx(t):.1f},{sy(v):.1f}" for t, v in zip(s["t"][ok], s[key][ok]))
            colour = COLOURS.get(name, "black")
            parts.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.5"/>')
            ly = y0 + 20 + 18 * j
            parts.append(f'<line x1="{left + pw + 12}" x2="{left + pw + 36}" y1="{ly}" y2="{ly}" stroke="{colour}" stroke-width="2"/>')
            parts.append(f'<text x="{left + pw + 42}" y="{ly + 4}">{name}</text>')
    parts.append("</svg>")
    path.write_text("\n".join(parts) + "\n")
