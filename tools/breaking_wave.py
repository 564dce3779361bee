#!/usr/bin/env python3
"""Analyse a run of cases/breaking_wave.toml: incident wave, breaking point,
breaker height and depth, the kinematic breaking check, and snapshots.

    mps run cases/breaking_wave.toml --vtk-ascii --vtk-every 0.02 --out out/bw
    python3 tools/breaking_wave.py out/bw [--zoom X0 X1 Y0 Y1] [--figure PNG [T ...]]

Reads `diagnostics.csv` (the gauges, the reacting-gas count) and the ASCII
frames. Needs numpy (and matplotlib for --figure).

Definitions (a 2D flume, still-water depth h = 0.08 m at the paddle, the
slope's toe at x = 0.2 m, slope 1/10):
- incident wave: the full waves of `eta_flat` after the paddle's ramp and
  half a period, as `tests/breaking_wave.rs` reads them (the record
  smoothed over five rows, split into crests and troughs about its mean; a
  full wave is a crest with a whole trough either side; its height = crest -
  mean of those troughs; the incident height is the mean over the full
  waves, the period the record's peak period: that of the periodic wave, a
  fundamental and two harmonics with a drifting mean level, that fits the
  record after the ramp best);
- the free surface at x in a frame: the highest liquid particle within l0
  of x, plus l0/2 (the gauges in `diagnostics.csv` smooth over a disc of
  3 l0 instead, `src/probes/wave_gauge.rs`; for the crest of a front that
  overturns the highest particle is the crest);
- onset of breaking: the first frame in which the front face of the crest
  overhangs: two neighbouring columns (2 l0 wide) ahead of the crest hold
  liquid above a gap of at least 3 l0 of air; the breaking point x_b is the
  crest's x in that frame (every later frame where it overhangs is listed
  too: a crest that entrains air as it spills overhangs before its front
  turns over);
- breaker height H_b = crest elevation - the lowest surface within 0.3 m
  offshore of the crest; breaker depth h_b = still-water depth at x_b;
- kinematic check: the largest horizontal velocity of the liquid within
  2 l0 of the crest's top over the crest's speed (the least-squares slope
  of x_crest over five frames), at the onset, and its largest value on the
  slope over the run (a wave breaks when it reaches about 1).
"""
import csv
import glob
import os
import re
import sys

try:
    import numpy as np
except ImportError:
    sys.exit("breaking_wave.py: needs numpy (and matplotlib for --figure): "
             "pip install numpy matplotlib")

L0 = 0.002
DEPTH = float(os.environ.get("DEPTH", "0.08"))
TOE = 0.2
SLOPE = 0.1
# The paddle's wave (cases/breaking_wave.toml; its ramp is a quarter period).
HEIGHT = 0.0196
PERIOD = 0.777


def still_depth(x):
    return DEPTH - max(0.0, x - TOE) * SLOPE


def read_frame(path):
    text = open(path).read()
    points = re.search(r"<Points>\s*<DataArray[^>]*>([^<]*)<", text)
    xyz = np.array(points.group(1).split(), float).reshape(-1, 3)

    def array(name, components):
        m = re.search(r'Name="%s"[^>]*format="ascii"[^>]*>([^<]*)<' % name, text)
        if m is None:
            sys.exit(f"{path}: no ASCII array {name} (run with --vtk-ascii)")
        v = np.array(m.group(1).split(), float)
        return v.reshape(-1, components) if components > 1 else v

    return xyz[:, :2], array("velocity", 3)[:, :2], array("kind", 1).astype(int)


def frame_times(run):
    pvd = open(os.path.join(run, "run.pvd")).read()
    entries = re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)
    return [(float(t), os.path.join(run, f)) for t, f in entries]


def surface(r, kind, xs):
    """Surface elevation at each x of xs (NaN where no liquid)."""
    liquid = r[kind == 0]
    out = np.full(len(xs), np.nan)
    order = np.argsort(liquid[:, 0])
    lx = liquid[order, 0]
    ly = liquid[order, 1]
    for k, x in enumerate(xs):
        a, b = np.searchsorted(lx, [x - L0, x + L0])
        if b > a:
            out[k] = ly[a:b].max() + 0.5 * L0
    return out


def overhang(r, kind, x_crest, y_crest):
    """x of the first of two neighbouring columns ahead of the crest where
    liquid near the crest level hangs over >= 3 l0 of air, or None. A column
    is 2 l0 wide and two in a row must show it: the unsmoothed liquid of the
    scene is not on a lattice, and a single column l0 wide finds gaps of
    3 l0 inside the water now and then. Only gaps whose upper edge is within
    1 cm of the crest count (not voids by the bed)."""
    liquid = r[kind == 0]
    run = 0
    for x in np.arange(x_crest, x_crest + 0.15, L0):
        col = np.sort(liquid[np.abs(liquid[:, 0] - x) < L0, 1])
        hangs = False
        if len(col) >= 4:
            gaps = np.diff(col)
            hangs = any(col[k + 1] > y_crest - 0.01 and len(col) - 1 - k >= 2
                        for k in np.nonzero(gaps >= 3 * L0)[0])
        run = run + 1 if hangs else 0
        if run == 2:
            return x - L0
    return None


def full_waves(t, eta, after):
    """[(crest time, height, zero-up-crossing period or None)] of the full
    waves whose crests come after `after` [s]; as `full_waves` in
    src/validate/wave_record.rs."""
    n = len(eta)
    s = np.array([eta[max(0, i - 2):min(n, i + 3)].mean() for i in range(n)])
    mean = s.mean()
    ext = []  # (index, is crest)
    for i, v in enumerate(s):
        c = v > mean
        if ext and ext[-1][1] == c:
            if (c and v > s[ext[-1][0]]) or (not c and v < s[ext[-1][0]]):
                ext[-1] = (i, c)
        else:
            ext.append((i, c))

    def up(trough):
        a, b = ext[trough][0], ext[trough + 1][0]
        mid = 0.5 * (s[a] + s[b])
        i = next(i for i in range(a, b) if s[i + 1] >= mid)
        return t[i] + (mid - s[i]) / (s[i + 1] - s[i]) * (t[i + 1] - t[i])

    # Crest k's troughs k - 1 and k + 1 are whole between crests k - 2 and
    # k + 2 (the first run may be cut by the record's start, the last by its
    # end).
    return [(t[ext[k][0]], s[ext[k][0]] - 0.5 * (s[ext[k - 1][0]] + s[ext[k + 1][0]]),
             up(k + 1) - up(k - 1) if k + 3 < len(ext) else None)
            for k in range(2, len(ext) - 2) if ext[k][1] and t[ext[k][0]] > after]


HARMONICS = 3
RANGE, STEP = 4 / 3, 1.001


def peak_period(t, eta, after, guess):
    """The period of the periodic wave (fundamental and HARMONICS - 1
    harmonics) with a linearly drifting mean level that fits the record
    after `after` best, searched within a factor RANGE of `guess`; as
    `peak_period` in src/validate/wave_record.rs."""
    keep = t > after
    tt, ee = t[keep], eta[keep]
    if len(tt) == 0 or tt[-1] - tt[0] < 2 * guess:
        return None
    middle = 0.5 * (tt[0] + tt[-1])

    def misfit(period):
        w = 2 * np.pi / period
        cols = [np.ones_like(tt), tt - middle]
        for n in range(1, HARMONICS + 1):
            cols += [np.cos(n * w * tt), np.sin(n * w * tt)]
        x = np.stack(cols, axis=1)
        right = x.T @ ee
        try:
            return -np.linalg.solve(x.T @ x, right) @ right
        except np.linalg.LinAlgError:
            return np.inf

    steps = int(np.ceil(np.log(RANGE) / np.log(STEP)))
    periods = guess * STEP ** np.arange(-steps, steps + 1)
    values = [misfit(p) for p in periods]
    best = int(np.argmin(values))
    if best in (0, len(periods) - 1):
        return None
    a, b = periods[best - 1], periods[best + 1]
    ratio = 0.5 * (5 ** 0.5 - 1)
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = misfit(c), misfit(d)
    while b - a > 1e-7 * guess:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = misfit(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = misfit(d)
    return 0.5 * (a + b)


def incident_wave(t, eta, after):
    """(full waves, their mean height, the record's peak period or None), or
    None without a full wave with a period; as `incident_wave` in
    src/validate/wave_record.rs."""
    waves = full_waves(t, eta, after)
    periods = [w[2] for w in waves if w[2] is not None]
    if not periods:
        return None
    height = float(np.mean([w[1] for w in waves]))
    return waves, height, peak_period(t, eta, after, float(np.mean(periods)))


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    run = sys.argv[1]
    figure = sys.argv[sys.argv.index("--figure") + 1] if "--figure" in sys.argv else None
    view = (0.5, 1.15, 0.04, 0.14)
    if "--zoom" in sys.argv:
        k = sys.argv.index("--zoom")
        view = tuple(float(a) for a in sys.argv[k + 1:k + 5])
    rows = list(csv.DictReader(open(os.path.join(run, "diagnostics.csv"))))
    t = np.array([float(r["time"]) for r in rows])
    eta = np.array([float(r["eta_flat"]) for r in rows])
    reacting = np.array([float(r["n_reacting"]) for r in rows])

    incident = incident_wave(t, eta, 0.25 * PERIOD + 0.5 * PERIOD)
    if incident is None:
        print("eta_flat (x = 0.1 m): no full wave with a period after the ramp")
    else:
        waves, height, period = incident
        for at, h, p in waves:
            timing = "-" if p is None else f"{p:.3f} s"
            print(f"eta_flat (x = 0.1 m): full wave, crest at t = {at:.3f} s, height "
                  f"{100 * h:.2f} cm ({100 * (h / HEIGHT - 1):+.1f} %), zero-up-crossing "
                  f"period {timing}")
        timing = "no peak period" if period is None else \
            f"peak period {period:.4f} s ({100 * (period / PERIOD - 1):+.2f} %)"
        print(f"eta_flat: incident wave over {len(waves)} full waves: height "
              f"{100 * height:.2f} cm ({100 * (height / HEIGHT - 1):+.1f} %), {timing}")

    frames = frame_times(run)
    xs = np.arange(0.3, 1.3, L0)
    track = []
    overhangs = []
    for time, path in frames:
        r, u, kind = read_frame(path)
        eta_x = surface(r, kind, xs)
        k = int(np.nanargmax(eta_x))
        x_c, y_c = xs[k], eta_x[k]
        near = (kind == 0) & (np.hypot(r[:, 0] - x_c, r[:, 1] - (y_c - 0.5 * L0)) < 2 * L0)
        u_crest = u[near, 0].max() if near.any() else np.nan
        back = np.where(xs >= x_c - 0.3)[0][0]
        trough = np.nanmin(eta_x[back:k + 1])
        track.append((time, x_c, y_c, u_crest, trough))
        if time > 0.5 and overhang(r, kind, x_c, y_c) is not None:
            overhangs.append(len(track) - 1)
    print("crest on the slope (x > 0.3 m): t, x_c, crest elevation, trough behind, "
          "crest speed c, crest particle u, u/c")
    best = None
    for i in range(2, len(track) - 2):
        t1, x1, y1, u1, tr1 = track[i]
        # Crest speed: least-squares slope of x_c over five frames; a jump
        # of the highest point to another feature (the run-up tip) is
        # skipped.
        window = np.array([(tr[0], tr[1]) for tr in track[i - 2:i + 3]])
        c = np.polyfit(window[:, 0], window[:, 1], 1)[0]
        if t1 < 1.0 or not 0.05 < c < 2.0 or np.ptp(np.diff(window[:, 1])) > 0.05:
            continue
        ratio = u1 / c
        print(f"  {t1:.2f} s  x_c {x1:.3f} m  crest {y1:.4f} m  trough {tr1:.4f} m  "
              f"c {c:.3f} m/s  u {u1:.3f} m/s  u/c {ratio:.2f}")
        if best is None or ratio > best[0]:
            best = (ratio, t1, x1, y1 - tr1, still_depth(x1))
    if best:
        print(f"largest u/c = {best[0]:.2f} at t = {best[1]:.2f} s, x = {best[2]:.3f} m "
              f"(wave height {100 * best[3]:.2f} cm, still depth {100 * best[4]:.2f} cm)")
    if not overhangs:
        print("no overturning: no frame has liquid hanging over air ahead of the crest")
    for n, onset in enumerate(overhangs):
        t1, x1, y1, u1, tr1 = track[onset]
        window = np.array([(tr[0], tr[1]) for tr in track[max(0, onset - 4):onset + 1]])
        c = np.polyfit(window[:, 0], window[:, 1], 1)[0]
        hb, db = y1 - tr1, still_depth(x1)
        what = "onset of breaking (front face overhangs)" if n == 0 else "front face overhangs again"
        print(f"{what} at t = {t1:.3f} s, x_b = {x1:.3f} m")
        print(f"  H_b = {100 * hb:.2f} cm, h_b = {100 * db:.2f} cm, H_b/h_b = {hb / db:.2f}")
        print(f"  c = {c:.3f} m/s, crest particle u = {u1:.3f} m/s, u/c = {u1 / c:.2f}")
    peak = int(np.argmax(reacting))
    if reacting.max() > 0:
        print(f"reacting gas: first at t = {t[np.argmax(reacting > 0)]:.3f} s, peak "
              f"{reacting[peak]:.0f} at t = {t[peak]:.3f} s, {reacting[-1]:.0f} at t = {t[-1]:.3f} s")
    else:
        print("reacting gas: none in the whole run")

    if figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        times = []
        for a in sys.argv[sys.argv.index("--figure") + 2:]:
            if a.startswith("--"):
                break
            times.append(float(a))
        want = times or [1.7, 1.8, 1.9, 2.0, 2.1, 2.2]
        x0, x1, y0, y1 = view
        tall = (y1 - y0) / (x1 - x0) * 9 + 0.3
        chosen = [min(frames, key=lambda f: abs(f[0] - w)) for w in want]
        fig, axes = plt.subplots(len(chosen), 1, figsize=(9, tall * len(chosen)), sharex=True)
        grow = max(1.0, 0.65 / (x1 - x0))  # bigger dots in a zoomed view
        for ax, (time, path) in zip(np.atleast_1d(axes), chosen):
            r, u, kind = read_frame(path)
            for code, colour, size in [(2, "0.5", 1), (3, "0.75", 1), (0, "tab:blue", 1.5),
                                       (1, "tab:orange", 1.5), (4, "red", 4)]:
                m = kind == code
                ax.scatter(r[m, 0], r[m, 1], s=size * grow, c=colour, linewidths=0)
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            ax.set_aspect("equal")
            ax.text(0.01, 0.85, f"t = {time:.2f} s", fontsize=9, transform=ax.transAxes)
        np.atleast_1d(axes)[-1].set_xlabel("x [m]  (water blue, air orange, reacting air red, walls grey)")
        fig.savefig(figure, dpi=110, bbox_inches="tight")
        print(f"wrote {figure}")


if __name__ == "__main__":
    main()
