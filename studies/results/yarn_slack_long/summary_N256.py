"""Summary of the N = 256 edges records of this run, against the pilot's."""
import json, numpy as np
f = "studies/results/yarn_slack_long/samples/N256_eps1.0_lawsgaussian_m6_n_edges30_partedges_r2_sigma0.0.jsonl"
rows = [json.loads(l) for l in open(f)]
v = {r["sample"]: r["values"] for r in rows if r["kind"] == "sample"}
e = np.array([v[s]["edges_gaussian"] for s in sorted(v)])
m = np.array([v[s]["max_slack"] for s in sorted(v)])
q = e / m
se = lambda x: x.std(ddof=1) / np.sqrt(x.size)
print("samples", sorted(v))
print(f"edges {e.mean():.4f} +- {se(e):.4f}; max slack {m.mean():.3f} +- {se(m):.3f}; edges/max_slack {q.mean():.4f} +- {se(q):.4f}")
print("edges seconds", [round(v[s]["edges_gaussian_seconds"]) for s in sorted(v)])
print("verified", [v[s]["edges_gaussian_n"] for s in sorted(v)])
pilot = {0: 0.6212, 1: 1.0750, 2: 1.1557, 3: 1.3888, 4: 0.6467, 5: 0.9462, 6: 1.4073, 7: 0.9663, 8: 0.7979, 10: 1.5213, 11: 1.1593}
same = [s for s in v if s in pilot]
print("same as pilot to 4 digits:", all(abs(round(v[s]["edges_gaussian"], 4) - pilot[s]) < 1.5e-4 for s in same), len(same))
