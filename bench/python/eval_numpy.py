"""Material.eval on 10^6 float32 pairs, ns per pair (minimum of 7 calls), into a new array and into out=, the models of bench.py; run by eval_ab.sh."""
import time, numpy as np, reflet
rng = np.random.default_rng(1)
def hemi(n):
    v = rng.normal(size=(n, 3)); v[:, 2] = np.abs(v[:, 2])
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)
GOLD=[1.0,0.85,0.57]
for name, kw in [("lambert", dict(type="lambert", reflectance=[0.9, 0.5, 0.2])), ("cook-torrance seed", dict(type="cook-torrance", diffuse=GOLD, specular=GOLD, roughness=0.3, diffuse_sigma=0.3, metalness=0.5, multiscatter=False)), ("conductor gold", dict(type="conductor", metal="gold", roughness=0.3))]:
    m = reflet.Material(**kw)
    wo, wi = hemi(1_000_000), hemi(1_000_000)
    m.eval(wo, wi)
    best = min((lambda t: (m.eval(wo, wi), time.perf_counter() - t)[1])(time.perf_counter()) for _ in range(7))
    print("python", name, f"{best/1e6*1e9:.2f} ns/pair")
    out = np.empty((1_000_000, 3), np.float32)
    best = min((lambda t: (m.eval(wo, wi, out), time.perf_counter() - t)[1])(time.perf_counter()) for _ in range(7))
    print("python out=", name, f"{best/1e6*1e9:.2f} ns/pair")
