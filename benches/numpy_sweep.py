#!/usr/bin/env python3
"""The design sweep of `bpm design`, written in NumPy: the yardstick of the README's performance
table (benches/README.md says how to run it beside `bpm`).

    python benches/numpy_sweep.py SPEC.toml [--criterion thesis|full-stroke|isometric] [--chunk N]

It reads the same spec (doumit-pet muscle family only), sweeps the same grid with the same
physics, vectorised over all cells at once (in chunks of cells, so memory stays bounded), and
prints the candidate count, the feasible count, the miss counts, the Pareto front size and the
best candidate. `--criterion` overrides the spec's `design.criterion` (concentric specs) and
checks an isometric spec is isometric.

Ported from the Rust code, equation for equation:
- geometry (thesis 4-1…4-5 with pantograph cones, Table 4-1 volumes; src/model/geometry.rs):
  the frustum shape, its analytic dL/dθ and dV/dθ, and the reachable range of braid angles
  (the edges by 60 bisections on admissibility from an angle inside it), all cells at once;
- the force-based model (5-2…5-27; src/model/force.rs, bladder.rs, friction.rs): bladder
  polynomial (5-1) with its tangent continued, Hertz contact of the crossings, static friction;
- full-stroke: the end angle where L = L(rest) − stroke, by vectorised bisection over every cell
  (to 10⁻¹³ rad, as bpm's Brent tolerance), or the shortest reachable length;
- isometric (6.2): sealed gas P_abs V^n_g = const at every operating angle, the full-model
  stiffness dF/dL at constant mass by the same central differences (h = 10⁻⁶ rad) as bpm;
- the judging: requirement and limit tolerance 10⁻⁹, shortfall, score (air per stroke, pressure,
  length, diameter or margin), top candidates by (score, larger force margin, index), the five
  nearest misses, and the Pareto front over (pressure, rest length, air).

What it simplifies (so it does less than `bpm design`, never more):
- no charts, report, muscle files or sweep state are written; nothing but the summary printed;
- the doumit-pet family only (no muscle TOML); no speed requirement (no simulation);
- the Pareto front is found among each cell's first feasible candidate along the ascending
  pressure axis (a cell's later feasible candidates have its rest length and more pressure and
  air, so that one dominates them: the front is the same);
- no check that a candidate's judged quantities are finite (they are, on every grid it is run
  on) and no per-cell error messages: an impossible cell simply has no candidates.
"""

import argparse
import math
import sys
import time
import tomllib

import numpy as np

ATM = 101_325.0
THETA_O = math.radians(20.0)
REL_TOL = 1e-9
PI = math.pi

UNITS = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5},
    "force": {"N": 1.0, "kN": 1e3},
    "stiffness": {"N/m": 1.0, "kN/m": 1e3, "N/mm": 1e3},
    "ratio": {"%": 1e-2},
    "angle": {"deg": math.pi / 180.0, "rad": 1.0},
}


def quantity(text, dim):
    """'7 cm' -> 0.07 (SI)."""
    if isinstance(text, (int, float)) and dim is None:
        return float(text)
    num, unit = text.strip().split(None, 1) if " " in text.strip() else (text, "")
    return float(num) * UNITS[dim][unit.strip()]


def axis(v, dim):
    """A sweep axis: {from, to, steps}, a list, or one value (bpm's spec rules)."""
    if isinstance(v, dict):
        a, b = quantity(v["from"], dim), quantity(v["to"], dim)
        steps = int(v["steps"]) if "steps" in v else int(b - a + 1)
        if steps == 1:
            return np.array([a])
        i = np.arange(steps, dtype=float)
        return a + (b - a) * i / (steps - 1)
    if isinstance(v, list):
        return np.array([quantity(x, dim) for x in v])
    return np.array([quantity(v, dim)])


def load_spec(path, criterion):
    raw = tomllib.load(open(path, "rb"))
    mode = raw["mode"]
    req, lim, sw = raw["requirement"], raw.get("limits", {}), raw["sweep"]
    des = raw.get("design", {})
    s = {
        "mode": mode,
        "force": quantity(req["force"], "force"),
        "max_p": quantity(lim["max_pressure"], "pressure") if "max_pressure" in lim else math.inf,
        "max_len": quantity(lim["max_length"], "length") if "max_length" in lim else math.inf,
        "max_d": quantity(lim["max_diameter"], "length") if "max_diameter" in lim else math.inf,
        "d_o": axis(sw["d_o"], "length"),
        "n": axis(sw["n"], None),
        "p": axis(sw["pressure"], "pressure"),
        "ratio": axis(sw["fixture_ratio"], None) if "fixture_ratio" in sw else np.array([1.0]),
        "top": int(raw.get("output", {}).get("top", 10)),
        "objective": raw.get("rank", {}).get("objective"),
    }
    if mode == "concentric":
        s["stroke"] = quantity(req["stroke"], "length")
        s["criterion"] = criterion or des.get("criterion", "full-stroke")
        s["rest"] = quantity(des["rest_angle"], "angle") if "rest_angle" in des else THETA_O
        s["objective"] = s["objective"] or "air_per_stroke"
    else:
        if criterion not in (None, "isometric"):
            sys.exit("an isometric spec takes --criterion isometric")
        s["criterion"] = "isometric"
        s["stiffness"] = quantity(req["stiffness"], "stiffness")
        s["tolerance"] = quantity(req["stiffness_tolerance"], "ratio")
        s["n_g"] = float(des.get("polytropic_index", 1.4))
        s["angles"] = (
            axis(sw["operating_angle"], "angle")
            if "operating_angle" in sw
            else np.radians(25.0 + np.arange(11.0))
        )
        s["objective"] = s["objective"] or "diameter"
    return s


# --- The doumit-pet family (src/model/muscle.rs, src/spec/mod.rs MuscleFamily::build) --------
JS_TEMPLATE = math.radians(12.0)  # Table 4-2, the D1.9 braid the family is built from
COVERAGE = 2.0 * math.sin(JS_TEMPLATE) * math.cos(JS_TEMPLATE)  # N w / (L_y / n)
BAND_W = 0.96e-3
T_F = 2.0 * 0.254e-3
T_B = 1.0e-3
E_FIBRE, NU, MU_S = 3.0e9, 0.40, 0.20
LAW = np.array([-3.5, -408.0, 13175.0, -46824.0, 75592.0, -58131.0, 17331.0])  # (5-1), kPa
LAW_FIT = 1.0


def family(n, d_o, ratio):
    """Per-cell muscle constants (arrays of the cells' shape)."""
    ly = PI * n * d_o / math.sin(THETA_O)
    per_turn = ly / n
    bands = COVERAGE * per_turn / BAND_W
    s2 = bands * BAND_W / per_turn  # sin 2θ_js (4-10)
    js = 0.5 * np.arcsin(s2)
    jc = PI / 2 - js
    d90 = ly / (PI * n)
    d = ratio * d_o
    d_max, d_min = d90 * np.sin(jc), d90 * np.sin(js)
    lz = np.maximum(d_max - d, d - d_min) / 2.0
    m = dict(ly=ly, n=n, bands=bands, js=js, jc=jc, d90=d90, d=d, lz=lz,
             b=d_o * 1.0, lb=ly * math.cos(THETA_O), theta_e=np.arcsin(np.minimum(d / d90, 1.0)))
    m["valid"] = (d < d_max) & (T_F <= 0.1 * d90) & (T_B <= 0.25 * m["b"]) & (s2 < 1.0)
    return m


def stress_pa(eps):
    """Bladder stress (5-1), floored at 0, tangent beyond the fit, zero in compression."""
    def poly(e):
        v = np.zeros_like(e)
        dv = np.zeros_like(e)
        for c in LAW[::-1]:
            dv = dv * e + v
            v = v * e + c
        return v, dv
    v, _ = poly(np.clip(eps, 0.0, LAW_FIT))
    v1, d1 = poly(np.array(LAW_FIT))
    kpa = np.where(eps <= LAW_FIT, v, v1 + d1 * (eps - LAW_FIT))
    return np.where(eps <= 0.0, 0.0, np.maximum(kpa, 0.0) * 1e3)


def core(m, t):
    """Frustum length model (4-3…4-5): L, dL/dθ and the intermediates; ok = the shape exists."""
    d90, d, lz = m["d90"], m["d"], m["lz"]
    sin_t, cos_t = np.sin(t), np.cos(t)
    dia = d90 * sin_t
    ddia = d90 * cos_t
    sin_b = (dia - d) / (2.0 * lz)
    ok = (t > 0) & (t < PI / 2) & (d < d90) & (np.abs(sin_b) <= 1.0)
    cos_b = np.sqrt(np.maximum(1.0 - sin_b * sin_b, 0.0))
    te = m["theta_e"]
    h = 0.5 * (t - te)
    mid = 0.5 * (t + te)
    small = np.abs(h) < 1e-4
    sh = np.where(small, 1.0, np.sin(h))
    hos = np.where(small, 1.0 + h * h / 6.0, h / sh)
    dht = np.where(small, h / 3.0, (sh - h * np.cos(h)) / (sh * sh))
    c = np.cos(mid)
    g = hos / c
    dg = 0.5 * dht / c + 0.5 * hos * np.sin(mid) / (c * c)
    cone_fibre = lz * g
    mid_fibre = m["ly"] - 2.0 * cone_fibre
    ok &= mid_fibre >= 0.0
    middle = mid_fibre * cos_t
    dmiddle = -2.0 * lz * dg * cos_t - mid_fibre * sin_t
    cone_len = lz * cos_b
    with np.errstate(divide="ignore", invalid="ignore"):
        dcone = np.where(cos_b > 0.0, -sin_b * ddia / (2.0 * cos_b), -np.inf)
    return dict(ok=ok, t=t, sin_t=sin_t, cos_t=cos_t, dia=dia, ddia=ddia, sin_b=sin_b,
                middle=middle, dmiddle=dmiddle, cone_len=cone_len, dcone=dcone,
                L=middle + 2.0 * cone_len, dL=dmiddle + 2.0 * dcone)


def admissible(m, t):
    k = core(m, t)
    return k["ok"] & np.isfinite(k["dL"]) & (k["dL"] < 0.0)


def shape(m, t):
    """Full shape: volumes and area (Table 4-1) on top of `core`."""
    k = core(m, t)
    d = m["d"]

    def frustum(hh, dhh, big_r, dbig_r, r):
        kk = big_r * big_r + big_r * r + r * r
        return PI / 3.0 * hh * kk, PI / 3.0 * (dhh * kk + hh * (2.0 * big_r + r) * dbig_r)

    wall = T_F + 2.0 * T_B
    di = np.maximum(k["dia"] - wall, 0.0)
    ri = np.maximum((d - wall) / 2.0, 0.0)
    vci, dvci = frustum(k["cone_len"], k["dcone"], di / 2.0, k["ddia"] / 2.0, ri)
    k["gas"] = PI * di * di / 4.0 * k["middle"] + 2.0 * vci
    k["dgas"] = PI / 4.0 * (2.0 * di * k["ddia"] * k["middle"] + di * di * k["dmiddle"]) + 2.0 * dvci
    k["area"] = PI * k["dia"] * k["middle"] + 2.0 * PI * (k["dia"] / 2.0 + d / 2.0) * m["lz"]
    k["beta"] = np.arcsin(np.clip(k["sin_b"], -1.0, 1.0))
    return k


def angle_range(m, inside):
    """Reachable braid angles of every cell, given an angle `inside` the range of each: the
    jamming angles themselves where admissible, otherwise the edge found by 60 bisections on
    admissibility (geometry::frustum_angle_range finds the same edges where the reachable set is
    one interval, as it is for this family; it scans 97 angles first). `ok` is False for a cell
    whose `inside` angle is not admissible."""
    js, jc = m["js"], m["jc"]
    ok = admissible(m, inside)

    def edge(at_jam, jam):
        """`jam` where admissible, else the last admissible angle from `inside` towards it."""
        out = np.where(at_jam, jam, inside)
        need = np.flatnonzero(~at_jam)
        if need.size:
            sub = {k: v[need] if isinstance(v, np.ndarray) else v for k, v in m.items()}
            good, bad = inside[need], jam[need]
            for _ in range(60):
                mid = 0.5 * (good + bad)
                a = admissible(sub, mid)
                good, bad = np.where(a, mid, good), np.where(a, bad, mid)
            out[need] = good
        return out

    lo = edge(admissible(m, js), js)
    hi = edge(admissible(m, js + (jc - js) * 96.0 / 96.0), jc)
    return lo, hi, ok


def prepare(m, k):
    """The pressure-independent part of the force-based model (ForceBased::prepare)."""
    dia, t = k["dia"], k["t"]
    d_p = dia - T_F - 2.0 * T_B
    d_b = dia - T_F - T_B
    s_h = stress_pa((dia - T_F) / m["b"] - 1.0)
    s_l = stress_pa(k["L"] / m["lb"] - 1.0)
    cot2 = (k["cos_t"] ** 2) / (k["sin_t"] ** 2)
    nh = m["bands"] / 2.0
    q = 2.0 * m["n"] * nh * nh + nh
    z = BAND_W / np.sin(2.0 * t)
    c_e = 2.0 * (1.0 - NU * NU) / E_FIBRE
    width = 1.6 * np.sqrt(np.maximum(k["area"] / q / z * (BAND_W / 2.0) * c_e, 0.0))
    return dict(hoop=PI * dia * cot2 * d_p / 2.0, hoop_b=PI * dia * cot2 * s_h * T_B,
                area=PI * d_p * d_p / 4.0, long_b=s_l * PI * d_b * T_B, contact=width * z * q)


def force(pr, p, root, sign):
    """Net force (5-13…5-17, 5-27) at gauge pressure p (root = √p)."""
    hoop = pr["hoop"] * p - pr["hoop_b"]
    lng = p * pr["area"] - pr["long_b"]
    fric = MU_S * (p * (pr["contact"] * root) + np.maximum(lng, 0.0))
    return hoop - lng + sign * fric


def over(x, limit):
    d = x - limit
    return np.where(d <= REL_TOL * abs(limit), 0.0, d)


def short_of(req, x):
    d = req - x
    return np.where(d <= REL_TOL * abs(req), 0.0, d)


def score_of(s, air, p, rest, maxd, margin):
    o = s["objective"]
    return {"air_per_stroke": air, "pressure": p, "length": rest, "diameter": maxd,
            "margin": -margin}[o]


class Result:
    """The running result: counts, top K, nearest misses, Pareto candidates (per chunk)."""

    def __init__(self, top):
        self.k = top
        self.evaluated = self.feasible = 0
        self.miss_counts = np.zeros(6, dtype=np.int64)
        self.top = []     # arrays (score, -margin, index, row dict)
        self.misses = []
        self.pareto = []  # (p, rest, air, index)

    def offer(self, idx, feas, score, fmargin, shortfall, missed, rows, pareto_pts):
        """Count a chunk and keep its best and nearest; `rows(sel)` gives the figures of the
        candidates at positions `sel` (only the kept ones are gathered)."""
        self.evaluated += idx.size
        self.feasible += int(feas.sum())
        inf = ~feas
        self.miss_counts += (missed[:, inf] > 0.0).sum(axis=1)
        f = np.flatnonzero(feas)
        if f.size:
            if f.size > self.k:
                kth = np.partition(score[f], self.k - 1)[self.k - 1]
                f = f[score[f] <= kth]
            o = np.lexsort((idx[f], -fmargin[f], score[f]))[: self.k]
            sel = f[o]
            self.top.append((score[sel], -fmargin[sel], idx[sel], rows(sel)))
        i = np.flatnonzero(inf)
        if i.size:
            if i.size > 5:
                kth = np.partition(shortfall[i], 4)[4]
                i = i[shortfall[i] <= kth]
            o = np.lexsort((idx[i], shortfall[i]))[:5]
            sel = i[o]
            self.misses.append((shortfall[sel], idx[sel]))
        self.pareto.append(pareto_pts)

    def finish(self):
        best = None
        if self.top:
            sc = np.concatenate([t[0] for t in self.top])
            nm = np.concatenate([t[1] for t in self.top])
            ix = np.concatenate([t[2] for t in self.top])
            o = np.lexsort((ix, nm, sc))[: self.k]
            keys = self.top[0][3].keys()
            rows = {k: np.concatenate([t[3][k] for t in self.top])[o] for k in keys}
            best = {k: v[0] for k, v in rows.items()}
            best["score"] = sc[o][0]
        nearest = None
        if self.misses:
            sf = np.concatenate([m[0] for m in self.misses])
            ix = np.concatenate([m[1] for m in self.misses])
            o = np.lexsort((ix, sf))[:5]
            nearest = (sf[o], ix[o])
        front = pareto_front(np.concatenate([p for p in self.pareto], axis=1))
        return best, nearest, front


def pareto_front(pts):
    """Non-dominated points of (p, rest, air, index), in chunks: sorted lexicographically, a
    point can only be dominated by an earlier one."""
    if pts.shape[1] == 0:
        return pts
    o = np.lexsort((pts[3], pts[2], pts[1], pts[0]))
    pts = pts[:, o]
    front = np.empty((4, 0))
    for a in range(0, pts.shape[1], 256):
        c = pts[:, a : a + 256]
        # Dominated by a member of the front so far?
        le = (front[0][:, None] <= c[0]) & (front[1][:, None] <= c[1]) & (front[2][:, None] <= c[2])
        dom = le.any(axis=0) if front.shape[1] else np.zeros(c.shape[1], bool)
        # ... or by an earlier point of the chunk.
        le = (c[0][:, None] <= c[0]) & (c[1][:, None] <= c[1]) & (c[2][:, None] <= c[2])
        le &= np.tri(c.shape[1], k=-1, dtype=bool).T
        dom |= le.any(axis=0)
        front = np.concatenate([front, c[:, ~dom]], axis=1)
    return front


def cells_of(s):
    """(n, D_o, ratio) of every cell, n slowest, ratio fastest (as bpm numbers them)."""
    n, d, r = np.meshgrid(s["n"], s["d_o"], s["ratio"], indexing="ij")
    return n.ravel(), d.ravel(), r.ravel()


def concentric(s, res, cells, first_cell):
    n, d_o, ratio = cells
    m = family(n, d_o, ratio)
    p = s["p"]
    root = np.sqrt(np.maximum(p, 0.0))
    if s["criterion"] == "thesis":
        ra, fa, ea = (math.radians(a) for a in (20.0, 30.0, 40.0))
        rest, mid, end = shape(m, ra + 0 * n), shape(m, fa + 0 * n), shape(m, ea + 0 * n)
        valid = m["valid"] & rest["ok"] & mid["ok"] & end["ok"]
        judged = prepare(m, mid)
    else:
        rest_a = s["rest"] + 0 * n
        lo, hi, any_ok = angle_range(m, rest_a)
        rest = shape(m, rest_a)
        short = core(m, hi)["L"]
        target = rest["L"] - s["stroke"]
        at_edge = target <= short
        # Vectorised bisection of L(θ) = target on [rest, hi] (L decreases), to 1e-13 rad.
        a, b = rest_a.copy(), hi.copy()
        for _ in range(64):
            mid_t = 0.5 * (a + b)
            big = core(m, mid_t)["L"] > target
            a, b = np.where(big, mid_t, a), np.where(big, b, mid_t)
            if np.max(b - a) < 1e-13:
                break
        end_a = np.where(at_edge, hi, 0.5 * (a + b))
        end = shape(m, end_a)
        valid = m["valid"] & any_ok & rest["ok"] & end["ok"] & (rest_a >= lo)
        judged = prepare(m, end)
    at_rest, at_end = prepare(m, rest), prepare(m, end)
    cols = lambda x: x[:, None]
    pr = {k: cols(v) for k, v in judged.items()}
    f = force(pr, p[None, :], root[None, :], -1.0)  # contracting: friction lowers the force
    f_max = force({k: cols(v) for k, v in at_rest.items()}, p[None, :], root[None, :], -1.0)
    f_min = force({k: cols(v) for k, v in at_end.items()}, p[None, :], root[None, :], -1.0)
    stroke = cols(rest["L"] - end["L"])
    rest_l = cols(rest["L"])
    max_d = cols(np.maximum(end["dia"], rest["dia"]) + T_F)
    air = ((p[None, :] + ATM) * cols(end["gas"]) - ATM * cols(rest["gas"])) / ATM
    fr = s["force"]
    m_f = short_of(fr, f)
    m_p = over(p, s["max_p"])[None, :] + 0 * f
    m_l = over(np.maximum(rest_l, 0.0), s["max_len"]) + 0 * f
    m_d = over(max_d, s["max_d"]) + 0 * f
    m_s = short_of(s["stroke"], stroke) + 0 * f
    rel = np.maximum.reduce([m_f / fr, m_p / s["max_p"], m_l / s["max_len"], m_d / s["max_d"],
                             m_s / s["stroke"]])
    feas = (m_f == 0) & (m_p == 0) & (m_l == 0) & (m_d == 0) & (m_s == 0)
    fmargin = (f - fr) / fr
    margin = np.minimum(fmargin, (stroke - s["stroke"]) / s["stroke"])
    score = score_of(s, air, p[None, :], rest_l, max_d, margin)
    keep = valid
    np_ = p.size
    idx = (first_cell + np.arange(n.size))[:, None] * np_ + np.arange(np_)[None, :]
    sel = lambda x: np.broadcast_to(x, f.shape)[keep].ravel()
    missed = np.stack([sel(m_f), sel(m_s), 0 * sel(m_f), sel(m_p), sel(m_l), sel(m_d)])
    pos = np.flatnonzero(np.broadcast_to(keep[:, None], f.shape))

    def rows(at):
        g = lambda x: np.broadcast_to(x, f.shape).ravel()[pos[at]]
        return dict(n=g(cols(n)), d_o=g(cols(d_o)), ratio=g(cols(ratio)), p=g(p[None, :]),
                    rest=g(rest_l), force=g(f), stroke=g(stroke), air=g(air), f_min=g(f_min),
                    f_max=g(f_max))

    # Pareto: each cell's first feasible candidate (ascending pressures).
    fk = feas & keep[:, None]
    has = fk.any(axis=1)
    j = np.argmax(fk, axis=1)
    r = np.flatnonzero(has)
    pts = np.stack([p[j[r]], rest["L"][r], air[r, j[r]], idx[r, j[r]].astype(float)])
    res.offer(sel(idx), sel(feas), sel(score), sel(fmargin), sel(rel), missed, rows, pts)


def isometric(s, res, cells, first_cell):
    n, d_o, ratio = cells
    m = family(n, d_o, ratio)
    lo, hi, any_ok = angle_range(m, s["angles"][0] + 0 * n)
    c3 = lambda x: x[:, None] if isinstance(x, np.ndarray) else x
    m2 = {k: c3(v) for k, v in m.items()}
    charge = shape(m, math.radians(35.0) + 0 * n)
    th = s["angles"][None, :] + 0 * n[:, None]
    h = np.minimum(1e-6, np.minimum(0.5 * np.maximum(th - c3(lo), 1e-9),
                                    0.5 * np.maximum(c3(hi) - th, 1e-9)))
    sh, sp, sm = shape(m2, th), shape(m2, th + h), shape(m2, th - h)
    valid = m["valid"] & any_ok & charge["ok"] & sh["ok"].all(axis=1) & sp["ok"].all(axis=1) & sm["ok"].all(axis=1)
    pc, ps, pm = prepare(m2, sh), prepare(m2, sp), prepare(m2, sm)
    n_g = s["n_g"]
    with np.errstate(divide="ignore", invalid="ignore"):
        comp = (c3(charge["gas"]) / sh["gas"]) ** n_g
    # axes: cell, angle, pressure
    P = s["p"][None, None, :]
    e = lambda d: {k: v[:, :, None] for k, v in d.items()}
    pc3, ps3, pm3 = e(pc), e(ps), e(pm)
    p_op = np.maximum((P + ATM) * comp[:, :, None] - ATM, 0.0)
    root = np.sqrt(p_op)
    f = force(pc3, p_op, root, 1.0)  # isometric/eccentric: friction raises the force
    # Full-model stiffness at constant gas mass (stiffness::Stencil), central differences.
    h3 = h[:, :, None]
    dfdt = (force(ps3, p_op, root, 1.0) - force(pm3, p_op, root, 1.0)) / (2.0 * h3)
    hp = 1e-4 * p_op + 1.0
    lo_p = np.maximum(p_op - hp, 0.0)
    dfdp = (force(pc3, p_op + hp, np.sqrt(p_op + hp), 1.0) - force(pc3, lo_p, np.sqrt(lo_p), 1.0)) / (p_op + hp - lo_p)
    dpdt = -n_g * (p_op + ATM) / sh["gas"][:, :, None] * sh["dgas"][:, :, None]
    k = (dfdt + dfdp * dpdt) / sh["dL"][:, :, None]
    fr, kr, tol = s["force"], s["stiffness"], s["tolerance"]
    len_lim = np.maximum(c3(charge["L"]), sh["L"])[:, :, None]
    max_d = (np.maximum(sh["dia"], c3(charge["dia"])) + T_F)[:, :, None]
    m_f = short_of(fr, f)
    m_p = over(p_op, s["max_p"])
    m_l = over(len_lim, s["max_len"]) + 0 * f
    m_d = over(max_d, s["max_d"]) + 0 * f
    dev = np.abs(k - kr)
    dd = dev - tol * kr
    m_k = np.where(dd <= REL_TOL * kr, 0.0, dd)
    rel = np.maximum.reduce([m_f / fr, m_p / s["max_p"], m_l / s["max_len"], m_d / s["max_d"], m_k / kr])
    # Best operating angle per (cell, pressure): smallest shortfall, then |k − k_req|, first.
    best_rel = rel.min(axis=1, keepdims=True)
    kd = np.where(rel == best_rel, dev, np.inf)
    j = np.argmin(kd, axis=1)  # (cell, pressure)
    g = lambda x: np.take_along_axis(x + 0 * f, j[:, None, :], axis=1)[:, 0, :]
    fb, kb, pb, relb = g(f), g(k), g(p_op), g(rel)
    f_min, f_max = f.min(axis=1), f.max(axis=1)
    air = ((s["p"][None, :] + ATM) * charge["gas"][:, None] - ATM * charge["gas"][:, None]) / ATM
    fmargin = (fb - fr) / fr
    margin = np.minimum(fmargin, (tol * kr - np.abs(kb - kr)) / kr)
    score = score_of(s, air, s["p"][None, :], charge["L"][:, None], g(max_d), margin)
    feas = relb == 0.0
    np_ = s["p"].size
    idx = (first_cell + np.arange(n.size))[:, None] * np_ + np.arange(np_)[None, :]
    keep = valid
    sel = lambda x: np.broadcast_to(x, fb.shape)[keep].ravel()
    missed = np.stack([sel(g(m_f)), 0 * sel(fb), sel(g(m_k)), sel(g(m_p)), sel(g(m_l)), sel(g(m_d))])
    pos = np.flatnonzero(np.broadcast_to(keep[:, None], fb.shape))

    def rows(at):
        h = lambda x: np.broadcast_to(x, fb.shape).ravel()[pos[at]]
        return dict(n=h(n[:, None]), d_o=h(d_o[:, None]), ratio=h(ratio[:, None]),
                    p=h(s["p"][None, :]), rest=h(charge["L"][:, None]), force=h(fb),
                    stiffness=h(kb), p_op=h(pb), op_len=h(g(sh["L"][:, :, None] + 0 * f)),
                    f_min=h(f_min), f_max=h(f_max))

    fs = sel(feas)
    pts = np.stack([sel(s["p"][None, :])[fs], sel(charge["L"][:, None])[fs], sel(air)[fs],
                    sel(idx)[fs].astype(float)])
    res.offer(sel(idx), fs, sel(score), sel(fmargin), sel(relb), missed, rows, pts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("spec")
    ap.add_argument("--criterion", choices=["thesis", "full-stroke", "isometric"])
    ap.add_argument("--chunk", type=int, default=400_000,
                    help="candidates per chunk of cells (memory bound)")
    a = ap.parse_args()
    t0 = time.perf_counter()
    s = load_spec(a.spec, a.criterion)
    n, d, r = cells_of(s)
    per_cell = s["p"].size * (s["angles"].size if s["mode"] == "isometric" else 1)
    step = max(1, a.chunk // per_cell)
    res = Result(s["top"])
    sweep = isometric if s["mode"] == "isometric" else concentric
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for c0 in range(0, n.size, step):
            sl = slice(c0, c0 + step)
            sweep(s, res, (n[sl], d[sl], r[sl]), c0)
        best, nearest, front = res.finish()
    dt = time.perf_counter() - t0
    grid = n.size * s["p"].size
    print(f"criterion {s['criterion']}: grid {grid} candidates, evaluated {res.evaluated}, "
          f"feasible {res.feasible}, miss counts {res.miss_counts.tolist()}, "
          f"Pareto front {front.shape[1]}, {dt:.3f} s ({res.evaluated / dt / 1e6:.2f} M/s)")
    if best is not None:
        extra = (f", stiffness {best['stiffness'] / 1e3:.4f} kN/m, operating length "
                 f"{best['op_len'] * 100:.3f} cm" if "stiffness" in best else
                 f", stroke {best['stroke'] * 100:.3f} cm")
        print(f"best: n = {best['n']:g}, D_o = {best['d_o'] * 100:.3f} cm, "
              f"d = {best['ratio'] * best['d_o'] * 100:.3f} cm, {best['p'] / 1e3:.1f} kPa, "
              f"rest length {best['rest'] * 100:.2f} cm, force {best['force']:.1f} N{extra}, "
              f"score {best['score']:.6e}")
    else:
        print("no feasible design; nearest shortfall "
              f"{nearest[0][0]:.6e}" if nearest is not None else "no candidates")


if __name__ == "__main__":
    main()
