"""The simplest numba kernel doing the engine's default workload: a peer to measure against.

    python -m bench.peer_numba [--cells 8000] [--steps 1000]    # from the repository's root

Same model as ``ModelParameters()`` (``per_cell``, ``per_step`` ring point, harmonic DMT
contacts, unit-variance ξ, deterministic renewal every round(p_t/dt) steps), the same
rebuild criterion (the two largest displacements since the build add up to more than the
skin) and the same skin, on the same droplet. What it leaves out: bit-identity (floating
sums in list order), threads, spatial re-sorting of the cells, counter-keyed draws (one
SplitMix64 stream per cell instead), per-cell renewal phases and instability checks. The
whole time loop is one njit function; the list is a cell-list-built half Verlet list.

    python -m bench.peer_numba --cells 1000 8000 --threads 1 2 --profile

Prints one table: the peer's particle-steps per second (one thread: it has none) beside
the engine's on each ``--threads`` count, steps per rebuild and contacts per cell, with
the load average. Above one thread the engine is timed twice: as it runs by default
(choosing, by measured speed, between its blocks on numba's threads and on the calling
thread; the column says which it chose) and with the blocks on the threads throughout.
One-thread rates are also given by CPU time ("on-CPU"), which other jobs disturb less.
``--profile`` adds the engine's phases on one thread (``bench/profile.py``), in ns per
particle-step. numba's threads are made to sleep while they wait
(:func:`activetissue.model.integrator.quiet_threads`, passive OpenMP).

The engine is also held to its own record: ``bench/engine_record.json`` keeps the engine /
peer ratio (one thread, on-CPU) last recorded at each size, with its commit, date and
load, and the table prints the recorded ratio and the change since; ``--record`` writes
today's. The peer, timed beside the engine in the same run, makes the ratio a figure of
the code rather than of the machine's load.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import subprocess
import time
from pathlib import Path

import numba as nb
import numpy as np

from activetissue.model.integrator import quiet_threads
from activetissue.model.parameters import ModelParameters, xi_scale
from bench._common import droplet, engine_rate
from bench.profile import profile


@nb.njit(cache=True, inline="always")
def _next(state):
    """SplitMix64: advance the state, return a uniform in (0, 1)."""
    state += np.uint64(0x9E3779B97F4A7C15)
    z = state
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return state, (float(z >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@nb.njit(cache=True)
def build_list(pos, cutoff):
    """Half Verlet list (i < j within ``cutoff``) from a cell list; returns offsets, neighbours."""
    n = pos.shape[0]
    lo = pos[0].copy()
    hi = pos[0].copy()
    for i in range(n):
        for c in range(3):
            lo[c] = min(lo[c], pos[i, c])
            hi[c] = max(hi[c], pos[i, c])
    dims = ((hi - lo) / cutoff).astype(np.int64) + 1
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        cx = int((pos[i, 0] - lo[0]) / cutoff)
        cy = int((pos[i, 1] - lo[1]) / cutoff)
        cz = int((pos[i, 2] - lo[2]) / cutoff)
        key[i] = (cx * dims[1] + cy) * dims[2] + cz
    order = np.argsort(key)
    nbin = dims[0] * dims[1] * dims[2]
    start = np.zeros(nbin + 1, dtype=np.int64)
    for i in range(n):
        start[key[i] + 1] += 1
    for b in range(nbin):
        start[b + 1] += start[b]
    c2 = cutoff * cutoff
    counts = np.zeros(n + 1, dtype=np.int64)
    buf = np.empty(n * 64, dtype=np.int64)
    fill = 0
    for i in range(n):
        cx = int((pos[i, 0] - lo[0]) / cutoff)
        cy = int((pos[i, 1] - lo[1]) / cutoff)
        cz = int((pos[i, 2] - lo[2]) / cutoff)
        counts[i] = fill
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                for dz in range(-1, 2):
                    x, y, z = cx + dx, cy + dy, cz + dz
                    if x < 0 or y < 0 or z < 0 or x >= dims[0] or y >= dims[1] or z >= dims[2]:
                        continue
                    b = (x * dims[1] + y) * dims[2] + z
                    for s in range(start[b], start[b + 1]):
                        j = order[s]
                        if j <= i:
                            continue
                        ex = pos[j, 0] - pos[i, 0]
                        ey = pos[j, 1] - pos[i, 1]
                        ez = pos[j, 2] - pos[i, 2]
                        if ex * ex + ey * ey + ez * ez < c2:
                            buf[fill] = j
                            fill += 1
    counts[n] = fill
    return counts, buf[:fill].copy()


@nb.njit(cache=True)
def run(pos, radii, steps, amp, window, adhesion, dt, skin, seed):
    """Advance ``steps`` steps in place; returns (rebuilds, contacts at the end)."""
    n = pos.shape[0]
    cutoff = 2.0 * radii.max() + skin
    offsets, nbrs = build_list(pos, cutoff)
    ref = pos.copy()
    rebuilds = 0
    rng = np.empty(n, dtype=np.uint64)
    for i in range(n):
        rng[i] = np.uint64(seed) * np.uint64(1000003) + np.uint64(i)
    partner = np.full(n, -1, dtype=np.int64)
    xi = np.zeros(n)
    force = np.zeros((n, 3))
    seen = np.zeros(n, dtype=np.int64)
    for t in range(steps):
        force[:] = 0.0
        renew = t % window == 0
        # contacts, and at a renewal each cell's choice among them (reservoir sampling)
        if renew:
            partner[:] = -1
            seen[:] = 0
        for i in range(n):
            xi_, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radii[i]
            fx = fy = fz = 0.0
            for k in range(offsets[i], offsets[i + 1]):
                j = nbrs[k]
                dx = pos[j, 0] - xi_
                dy = pos[j, 1] - yi
                dz = pos[j, 2] - zi
                r2 = dx * dx + dy * dy + dz * dz
                rs = ri + radii[j]
                if r2 >= rs * rs:
                    continue
                r = math.sqrt(r2)
                f = (adhesion - (rs - r)) / r  # on i along d
                fx += f * dx
                fy += f * dy
                fz += f * dz
                force[j, 0] -= f * dx
                force[j, 1] -= f * dy
                force[j, 2] -= f * dz
                if renew:
                    seen[i] += 1
                    rng[i], u = _next(rng[i])
                    if u * seen[i] < 1.0:
                        partner[i] = j
                    seen[j] += 1
                    rng[j], u = _next(rng[j])
                    if u * seen[j] < 1.0:
                        partner[j] = i
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
        if renew:
            for i in range(n):
                rng[i], u1 = _next(rng[i])
                rng[i], u2 = _next(rng[i])
                rng[i], u3 = _next(rng[i])
                g = math.sqrt(-2.0 * math.log(u2)) * math.cos(2.0 * math.pi * u3)
                xi[i] = amp * math.sqrt(-2.0 * math.log(u1) + g * g)
        # pulls: toward a point of the contact ring, a new angle every step
        for i in range(n):
            p = partner[i]
            if p < 0:
                continue
            dx = pos[p, 0] - pos[i, 0]
            dy = pos[p, 1] - pos[i, 1]
            dz = pos[p, 2] - pos[i, 2]
            r2 = dx * dx + dy * dy + dz * dz
            rs = radii[i] + radii[p]
            if r2 >= rs * rs:
                partner[i] = -1
                continue
            r = math.sqrt(r2)
            nx, ny, nz = dx / r, dy / r, dz / r
            a = (r2 + radii[i] ** 2 - radii[p] ** 2) / (2.0 * r)
            rho = math.sqrt(max(radii[i] ** 2 - a * a, 0.0))
            sgn = 1.0 if nz >= 0.0 else -1.0
            aa = -1.0 / (sgn + nz)
            bb = nx * ny * aa
            rng[i], u = _next(rng[i])
            c, s = math.cos(2.0 * math.pi * u), math.sin(2.0 * math.pi * u)
            ex = c * (1.0 + sgn * nx * nx * aa) + s * bb
            ey = c * sgn * bb + s * (sgn + ny * ny * aa)
            ez = -(c * sgn * nx + s * ny)
            qx, qy, qz = a * nx + rho * ex, a * ny + rho * ey, a * nz + rho * ez
            inv = xi[i] / math.sqrt(qx * qx + qy * qy + qz * qz)
            force[i, 0] += qx * inv
            force[i, 1] += qy * inv
            force[i, 2] += qz * inv
            force[p, 0] -= qx * inv
            force[p, 1] -= qy * inv
            force[p, 2] -= qz * inv
        first = 0.0
        second = 0.0
        for i in range(n):
            e2 = 0.0
            for c in range(3):
                pos[i, c] += dt * force[i, c]
                e = pos[i, c] - ref[i, c]
                e2 += e * e
            if e2 > second:
                if e2 > first:
                    second = first
                    first = e2
                else:
                    second = e2
        if math.sqrt(first) + math.sqrt(second) > skin:
            offsets, nbrs = build_list(pos, cutoff)
            ref[:] = pos
            rebuilds += 1
    contacts = 0
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            dz = pos[j, 2] - pos[i, 2]
            if dx * dx + dy * dy + dz * dz < (radii[i] + radii[j]) ** 2:
                contacts += 1
    return rebuilds, contacts


def peer_rate(tissue, steps: int, repeats: int = 3) -> tuple[float, float, float, float]:
    """Best rate of the peer over ``repeats`` runs (particle-steps/s of wall-clock time and
    of the process's CPU time), steps per rebuild, contacts per cell."""
    p = ModelParameters()
    amp = p.active_force * xi_scale(p.xi_normalization)
    window = p.renewal_steps(0.01)
    n = tissue.n_cells
    run(tissue.positions.copy(), tissue.radii, 20, amp, window, p.adhesion, 0.01, p.skin, 1)
    rates, cpu, info = [], [], (0.0, 0.0)
    for rep in range(repeats):
        pos = tissue.positions.copy()
        t0 = time.perf_counter()
        c0 = time.process_time()
        rebuilds, contacts = run(pos, tissue.radii, steps, amp, window, p.adhesion, 0.01,
                                 p.skin, rep + 1)  # fmt: skip
        rates.append(steps * n / (time.perf_counter() - t0))
        cpu.append(steps * n / (time.process_time() - c0))
        info = (steps / max(rebuilds, 1), 2 * contacts / n)
    return max(rates), max(cpu), *info


RECORD = Path(__file__).with_name("engine_record.json")


def _commit() -> str:
    """The repository's commit (short), or "unknown" outside a git checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            check=True,
        )
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[8000])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--threads", type=int, nargs="+", default=[1], help="engine thread counts")
    ap.add_argument("--profile", action="store_true", help="add the engine's phase profile")
    ap.add_argument("--record", action="store_true", help=f"write the ratios to {RECORD.name}")
    args = ap.parse_args()
    record = json.loads(RECORD.read_text()) if RECORD.exists() else {}
    layer = quiet_threads()
    p = ModelParameters()
    window = p.renewal_steps(0.01)
    print(
        f"load average at the start {os.getloadavg()[0]:.2f}; {args.steps} steps per stretch;"
        f" numba's {layer} layer"
    )
    rows, phases = [], []
    for n in args.cells:
        tissue = droplet(n)
        nb.set_num_threads(1)
        peer, peer_cpu, peer_spr, contacts = peer_rate(tissue, args.steps)
        eng = {}
        for t in args.threads:
            eng[t] = engine_rate(tissue, args.steps, t)
            if t > 1:
                eng[-t] = engine_rate(tissue, args.steps, t, adaptive=False)
        nb.set_num_threads(1)
        load = os.getloadavg()[0]
        rows.append((n, load, peer, peer_cpu, peer_spr, contacts, eng))
        if args.profile:
            prof = profile(p, n, args.steps)
            prof["renewal (per step)"] = prof["cell pass, renewal"] / window
            phases.append((n, os.getloadavg()[0], prof))

    def name(t: int) -> str:
        if t == 1:
            return "engine, 1 thread"
        if t > 1:
            return f"engine, {t} threads (its choice)"
        return f"engine, {-t} threads, on the threads throughout"

    cols = [t for t in args.threads for t in ((t, -t) if t > 1 else (t,))]
    head = " | ".join(name(t) for t in cols)
    print(f"\n| cells | load average | peer, 1 thread | {head} | engine / peer (1 thread) | "
          "recorded engine / peer | change | steps per rebuild, engine / peer | "
          "contacts per cell |")  # fmt: skip
    print("|---" * (8 + len(cols)) + "|")
    for n, load, peer, peer_cpu, peer_spr, contacts, eng in rows:

        def cell(t: int, eng: dict = eng) -> str:
            rate, info = eng[t]
            text = f"{rate / 1e6:.2f} M"
            if t == 1:
                text += f" ({info['cpu'] / 1e6:.2f} M on-CPU)"
            elif t > 1:
                text += " (threads)" if info["threaded"] else " (calling thread)"
            return text

        e_cols = " | ".join(cell(t) for t in cols)
        one = eng[args.threads[0]]
        ratio = f"{one[0] / peer:.2f} ({one[1]['cpu'] / peer_cpu:.2f} on-CPU)"
        now = one[1]["cpu"] / peer_cpu
        before = record.get(str(n))
        if before:
            kept = f"{before['engine_per_peer_cpu']:.2f} ({before['commit']}, {before['date']})"
            change = f"{100 * (now / before['engine_per_peer_cpu'] - 1):+.0f} %"
        else:
            kept, change = "—", "—"
        print(f"| {n:,} | {load:.2f} | {peer / 1e6:.2f} M ({peer_cpu / 1e6:.2f} M on-CPU) | "
              f"{e_cols} | {ratio} | {kept} | {change} | "
              f"{one[1]['steps_per_rebuild']:.1f} / {peer_spr:.1f} | {contacts:.1f} |")  # fmt: skip
        if args.record and args.threads[0] == 1:
            record[str(n)] = {
                "engine_per_peer": round(one[0] / peer, 3),
                "engine_per_peer_cpu": round(now, 3),
                "engine_M": round(one[0] / 1e6, 3),
                "peer_M": round(peer / 1e6, 3),
                "load": round(load, 2),
                "date": datetime.date.today().isoformat(),
                "commit": _commit(),
            }
    if args.record:
        tmp = RECORD.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        tmp.replace(RECORD)
        print(f"recorded in {RECORD.name}")
    print("(on-CPU: particle-steps per second of the process's CPU time, which the other jobs")
    print(" of a loaded machine disturb much less than the wall-clock rate)")
    if phases:
        keys = ["run", "run, on-CPU", "cell pass", "renewal (per step)", "pair pass",
                "gather and move", "rebuild (per step)"]  # fmt: skip
        print("\nengine, 1 thread, ns per particle-step (renewal: per renewing cell / window;")
        print("the passes timed by the thread's CPU time)")
        print("| cells | load average | " + " | ".join(keys) + " | sum of phases |")
        print("|---" * (len(keys) + 3) + "|")
        for n, load, prof in phases:
            total = sum(prof[k] for k in keys[2:])
            cols_ = " | ".join(f"{prof[k]:.0f}" for k in keys)
            print(f"| {n:,} | {load:.2f} | {cols_} | {total:.0f} |")


if __name__ == "__main__":
    main()
