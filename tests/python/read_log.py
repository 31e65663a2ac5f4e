"""Load a nsbsim log's /agents into NumPy (the README's snippet; .ci/run runs it).

usage: python read_log.py LOG.mcap
"""
import sys

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

path = sys.argv[1]
t, q, err = [], [], []
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for _, _, _, msg in reader.iter_decoded_messages(topics=["/agents"]):
        t.append(msg.t)
        q.append([[a.q.x, a.q.y] for a in msg.agents])
        err.append([a.position_error for a in msg.agents])
    summary = next(m for _, _, _, m in reader.iter_decoded_messages(topics=["/summary"]))
t, q, err = np.array(t), np.array(q), np.array(err)  # (ticks,), (ticks, agents, 2), (ticks, agents)
print(f"{len(t)} ticks, {q.shape[1]} agents, t = {t[0]:.3f}..{t[-1]:.3f} s")
print(f"final max position error {err[-1].max():.3g} m; summary t_end = {summary.t_end:.3f} s")

# What the test checks: the arrays are whole and the summary ends the run.
assert q.shape == (len(t), len(summary.agents), 2)
assert np.all(np.diff(t) > 0)
assert abs(summary.t_end - t[-1]) <= 0.1
