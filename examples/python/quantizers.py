"""Three quantizers on 30 days of the paper's scenario: the paper's sequential PWM, sigma-delta,
and a centred pulse written here in Python (examples/custom_quantizer.rs's), inside the same
Rust closed loop. Draws the cumulative Δv and the longitude of each into quantizers.png.

    pip install ./python matplotlib pandas && python examples/python/quantizers.py
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import geokeep


class CentredPulse:
    name = "centred-pulse (Python)"

    def quantize(self, u, ctx):
        s, c = u[0::2], u[1::2]
        on = np.minimum(np.sqrt(s * s + c * c), ctx.f_max) / ctx.f_max * ctx.dt
        mid = ctx.t0 + 0.5 * ctx.dt
        return [(i, mid - on[i] / 2, mid + on[i] / 2, np.arctan2(s[i], c[i]))
                for i in range(4) if on[i] > 0]


runs = {q if isinstance(q, str) else q.name: geokeep.run(scenario="paper", days=30, quantizer=q)
        for q in ("pwm", "sigma-delta", CentredPulse())}
fig, (dv, lon) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
for name, r in runs.items():
    ts, s = r.timeseries, r.summary
    dv.plot(ts["t_s"] / 86400, ts["dv_cum_m_s"],
            label=f"{name}: {s['delta_v_m_s']['total_per_year']:.1f} m/s/yr")
    lon.plot(ts["t_s"] / 86400, ts["lon_deg"], lw=0.8, label=name)
lon.axhline(0.01, color="k", ls=":"), lon.axhline(-0.01, color="k", ls=":")
dv.set_ylabel("cumulative Δv (m/s)"), lon.set_ylabel("longitude (°)"), lon.set_xlabel("day")
dv.legend(), lon.legend(fontsize="small")
fig.savefig("quantizers.png", dpi=120, bbox_inches="tight")
print("\n".join(f"{n}: {r!r}" for n, r in runs.items()))
