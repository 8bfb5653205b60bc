"""Small inline SVG line plots (no plotting library needed): the barrier over the state set with
the regions shaded, trajectories with the sets. Objects display in Jupyter (``_repr_svg_``)."""

import html

import numpy as np

_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
            "#7f7f7f", "#bcbd22", "#17becf"]


class Svg:
    """An SVG picture (``.text``); shown inline by Jupyter."""

    def __init__(self, text):
        self.text = text

    def _repr_svg_(self):
        return self.text

    def save(self, path):
        with open(path, "w", encoding="utf-8") as f:
            f.write(self.text)


def _ticks(lo, hi, n=5):
    if not np.isfinite(lo) or not np.isfinite(hi) or hi <= lo:
        return [lo]
    step = 10 ** np.floor(np.log10((hi - lo) / n))
    for m in (1, 2, 5, 10):
        if (hi - lo) / (m * step) <= n:
            step *= m
            break
    return list(np.arange(np.ceil(lo / step) * step, hi + step * 1e-9, step))


def plot(series, bands=(), title="", xlabel="", ylabel="", width=560, height=300, hbands=()):
    """``series``: (x, y, label) lines; ``bands``: (lo, hi, colour, label) shaded x-ranges;
    ``hbands``: the same for y-ranges."""
    left, right, top, bottom = 60, 110, 28, 40
    xs = np.concatenate([np.asarray(s[0], float).ravel() for s in series])
    ys = np.concatenate([np.asarray(s[1], float).ravel() for s in series])
    ys = ys[np.isfinite(ys)]
    x0, x1 = float(xs.min()), float(xs.max())
    y0, y1 = (float(ys.min()), float(ys.max())) if ys.size else (0.0, 1.0)
    for lo, hi, _, _ in hbands:
        y0, y1 = min(y0, lo), max(y1, hi)
    if y1 <= y0:
        y0, y1 = y0 - 1, y1 + 1
    pad = 0.05 * (y1 - y0)
    y0, y1 = y0 - pad, y1 + pad
    if x1 <= x0:
        x1 = x0 + 1
    pw, ph = width - left - right, height - top - bottom

    def px(x):
        return left + (np.asarray(x, float) - x0) / (x1 - x0) * pw

    def py(y):
        return top + (y1 - np.asarray(y, float)) / (y1 - y0) * ph

    e = html.escape
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'font-family="sans-serif" font-size="11">',
           f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="white" stroke="#444"/>']
    legend = []
    for lo, hi, colour, label in bands:
        a, b = float(px(max(lo, x0))), float(px(min(hi, x1)))
        if b > a:
            out.append(f'<rect x="{a:.1f}" y="{top}" width="{b - a:.1f}" height="{ph}" '
                       f'fill="{colour}" fill-opacity="0.18"/>')
            legend.append((colour, label, 0.4))
    for lo, hi, colour, label in hbands:
        a, b = float(py(min(hi, y1))), float(py(max(lo, y0)))
        if b > a:
            out.append(f'<rect x="{left}" y="{a:.1f}" width="{pw}" height="{b - a:.1f}" '
                       f'fill="{colour}" fill-opacity="0.18"/>')
            legend.append((colour, label, 0.4))
    for t in _ticks(x0, x1):
        out.append(f'<text x="{float(px(t)):.1f}" y="{top + ph + 14}" text-anchor="middle">'
                   f'{t:g}</text>')
    for t in _ticks(y0, y1):
        out.append(f'<text x="{left - 4}" y="{float(py(t)) + 4:.1f}" text-anchor="end">'
                   f'{t:.3g}</text>')
    for k, (x, y, label) in enumerate(series):
        colour = _COLOURS[k % len(_COLOURS)]
        x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        ok = np.isfinite(y)
        pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(px(x[ok]), py(np.clip(y[ok], y0, y1))))
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" '
                   f'stroke-width="1.5"/>')
        if label:
            legend.append((colour, label, 1.0))
    for k, (colour, label, op) in enumerate(legend[:12]):
        y = top + 8 + 15 * k
        out.append(f'<rect x="{left + pw + 8}" y="{y - 8}" width="12" height="10" '
                   f'fill="{colour}" fill-opacity="{op}"/>')
        out.append(f'<text x="{left + pw + 24}" y="{y + 1}">{e(str(label))}</text>')
    out.append(f'<text x="{left + pw / 2}" y="{height - 6}" text-anchor="middle">{e(xlabel)}'
               f'</text>')
    out.append(f'<text x="14" y="{top + ph / 2}" text-anchor="middle" '
               f'transform="rotate(-90 14 {top + ph / 2})">{e(ylabel)}</text>')
    out.append(f'<text x="{left + pw / 2}" y="16" text-anchor="middle" font-weight="bold">'
               f'{e(title)}</text></svg>')
    return Svg("\n".join(out))
